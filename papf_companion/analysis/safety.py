"""How close the vehicle came to static obstacles and AIS contacts, and how often too close.

No hull sizes are assumed: clearance to an obstacle is the distance from the track to its
polygon (the straight segment between two fixes, so a corner cut between fixes still counts),
and distance to a contact is point to point. A collision is a distance of 0 (on or inside an
outline); a near miss is a separate episode below the near-miss distance without a collision.
Contacts are known only between their reports: positions are interpolated between reports and
carried on at the last reported velocity for at most `EXTRAPOLATE_S` after the last one.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from papf_companion.analysis.defaults import NEAR_MISS_M
from papf_companion.analysis.traffic import Contact

if TYPE_CHECKING:
    from shapely.geometry import Polygon

    from papf_companion.geodesy import LocalFrame

DEFAULT_NEAR_MISS_M = NEAR_MISS_M
EXTRAPOLATE_S = 30.0


def episodes(flag: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) indices of each run of True."""
    f = np.asarray(flag, dtype=bool)
    if not f.any():
        return []
    edges = np.diff(np.concatenate(([0], f.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def _counts(distance_m: np.ndarray, near_miss_m: float) -> tuple[int, int]:
    """(collisions, near misses): episodes at 0 and episodes under near_miss_m without one."""
    hits = distance_m <= 0.0
    collisions = len(episodes(hits))
    near = 0
    for a, b in episodes(distance_m < near_miss_m):
        if not hits[a : b + 1].any():
            near += 1
    return collisions, near


def _latlon(frame: LocalFrame, x: float, y: float) -> dict[str, float]:
    lat, lon = frame.to_geodetic(x, y)
    return {"lat_deg": lat, "lon_deg": lon}


def obstacle_clearances(
    xy_m: np.ndarray, t_s: np.ndarray, names: Sequence[str], polygons: Sequence[Polygon],
    near_miss_m: float, frame: LocalFrame,
) -> list[dict[str, Any]]:
    """Per obstacle: minimum clearance (when, where), collisions and near misses."""
    import shapely  # only logs analysed with obstacles pay for loading it
    from shapely.ops import nearest_points

    if len(xy_m) == 0:
        return [{"name": n, "min_clearance_m": None, "collisions": 0, "near_misses": 0}
                for n in names]
    if len(xy_m) == 1:
        parts = shapely.points(xy_m)
        part_t = t_s
    else:
        parts = shapely.linestrings(np.stack((xy_m[:-1], xy_m[1:]), axis=1))
        part_t = t_s[:-1]
    out = []
    for name, poly in zip(names, polygons, strict=True):
        d = shapely.distance(parts, poly)
        i = int(np.argmin(d))
        near = nearest_points(parts[i], poly)[0]
        collisions, near_misses = _counts(d, near_miss_m)
        out.append({
            "name": name,
            "min_clearance_m": float(d[i]),
            "min_clearance_t_s": float(part_t[i]),
            "at": _latlon(frame, near.x, near.y),
            "collisions": collisions,
            "near_misses": near_misses,
        })
    return out


def contact_xy_at(contact_xy: np.ndarray, contact: Contact, t_s: np.ndarray) -> np.ndarray:
    """Contact positions at t_s (NaN where unknown: before the first report, too long after)."""
    tc = contact.t_s
    out = np.full((len(t_s), 2), np.nan)
    if tc.size == 0:
        return out
    inside = (t_s >= tc[0]) & (t_s <= tc[-1])
    out[inside, 0] = np.interp(t_s[inside], tc, contact_xy[:, 0])
    out[inside, 1] = np.interp(t_s[inside], tc, contact_xy[:, 1])
    after = (t_s > tc[-1]) & (t_s <= tc[-1] + EXTRAPOLATE_S)
    sog, cog = contact.sog_mps[-1], contact.cog_enu_rad[-1]
    if not (np.isfinite(sog) and np.isfinite(cog)):
        sog, cog = 0.0, 0.0
    dt = t_s[after] - tc[-1]
    out[after, 0] = contact_xy[-1, 0] + sog * np.cos(cog) * dt
    out[after, 1] = contact_xy[-1, 1] + sog * np.sin(cog) * dt
    return out


def contact_encounter(
    contact: Contact, xy_m: np.ndarray, t_s: np.ndarray, near_miss_m: float, frame: LocalFrame,
) -> dict[str, Any]:
    """Minimum distance at the contact's reports, and the actual CPA along both tracks."""
    out: dict[str, Any] = {"mmsi": contact.mmsi, "name": contact.name or None,
                           "source": contact.source, "reports": int(contact.t_s.size),
                           "reports_rejected": contact.rejected,
                           "first_t_s": float(contact.t_s[0]) if contact.t_s.size else None,
                           "last_t_s": float(contact.t_s[-1]) if contact.t_s.size else None,
                           "min_distance_m": None, "cpa": None, "collisions": 0,
                           "near_misses": 0}
    if contact.t_s.size == 0 or len(xy_m) == 0:
        return out
    cx, cy = frame.to_local_arrays(contact.lat_deg, contact.lon_deg)
    cxy = np.column_stack((cx, cy))
    covered = (contact.t_s >= t_s[0]) & (contact.t_s <= t_s[-1])
    if covered.any():
        own_x = np.interp(contact.t_s[covered], t_s, xy_m[:, 0])
        own_y = np.interp(contact.t_s[covered], t_s, xy_m[:, 1])
        d = np.hypot(own_x - cxy[covered, 0], own_y - cxy[covered, 1])
        out["min_distance_m"] = float(d.min())
    # Along both tracks: at the own ship's fixes and at the contact's reports.
    times = np.union1d(t_s, contact.t_s[covered])
    own_xy = np.column_stack((np.interp(times, t_s, xy_m[:, 0]),
                              np.interp(times, t_s, xy_m[:, 1])))
    other = contact_xy_at(cxy, contact, times)
    known = np.isfinite(other[:, 0])
    if not known.any():
        return out
    d = np.hypot(own_xy[known, 0] - other[known, 0], own_xy[known, 1] - other[known, 1])
    i = int(np.argmin(d))
    own, them = own_xy[known][i], other[known][i]
    out["cpa"] = {"t_s": float(times[known][i]), "distance_m": float(d[i]),
                  "own": _latlon(frame, *own), "contact": _latlon(frame, *them)}
    out["collisions"], out["near_misses"] = _counts(d, near_miss_m)
    return out
