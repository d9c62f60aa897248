"""The track figure: own track by mode over obstacles and AIS contacts, with its direction.

Planned here (`track_plan`: what is drawn where, in local metres, with everything the
drawing needs, so a plan can be handed to the drawing process) and then drawn from the plan
alone (`track_drawing.draw_track`, matplotlib); the legend lists only what is drawn.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from papf_companion.analysis.figures import (
    NO_MODE,
    NO_MODE_COLOUR,
    TIMEOUT,
    LegendEntry,
    clock_title,
    mode_colours,
    mode_runs,
    save_png,
)
from papf_companion.analysis.heartbeats import mode_at
from papf_companion.analysis.summary import Analysis
from papf_companion.analysis.track_drawing import (
    CONTACT_VIEW_M,
    MAP_ASPECT,
    TRACK_SIZE_PX,
    ContactLine,
    TrackPlan,
    draw_track,
)

__all__ = ["ARROWS", "CONTACT_VIEW_M", "MAP_ASPECT", "SHORT_SHARE", "TRACK_SIZE_PX",
           "ContactLine", "TrackPlan", "draw_track", "plot_track", "track_plan"]

SHORT_SHARE = 0.01
"""A mode whose stretch of track spans less than this share of the map is listed "(short)"."""
ARROWS = 10
"""Direction arrows along the track, evenly by distance."""


def _bounds(a: Analysis) -> tuple[float, float, float, float]:
    pts = [a.xy_m]
    for poly in a.obstacles:
        pts.append(np.asarray(poly.exterior.coords))
    if a.frame is not None:
        for _c, _cxy, doc in a.contacts:
            cpa = doc.get("cpa")
            if cpa and cpa["distance_m"] <= CONTACT_VIEW_M:
                pts.append(np.array([a.frame.to_local(**cpa["contact"])]))
    allp = np.vstack([p for p in pts if len(p)])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = max(20.0, 0.08 * float(max(hi - lo)))
    lo, hi = lo - pad, hi + pad
    width, height = hi - lo
    centre = (lo + hi) / 2.0
    if width < MAP_ASPECT * height:
        width = MAP_ASPECT * height
    else:
        height = width / MAP_ASPECT
    return (centre[0] - width / 2, centre[1] - height / 2, centre[0] + width / 2,
            centre[1] + height / 2)


def _arrows(xy: np.ndarray, labels: np.ndarray) -> list[tuple[float, float, float, str]]:
    """ARROWS points evenly along the path, each pointing the way the track goes there."""
    if len(xy) < 2:
        return []
    step = np.hypot(*np.diff(xy, axis=0).T)
    along = np.r_[0.0, np.cumsum(step)]
    total = float(along[-1])
    if total < 1.0:
        return []
    out = []
    for k in range(ARROWS):
        d = total * (k + 0.5) / ARROWS
        i = int(np.clip(np.searchsorted(along, d), 1, len(xy) - 1))
        # The direction over a stretch around the point, not one noisy fix to the next.
        j0 = int(np.searchsorted(along, d - total / (4 * ARROWS)))
        j1 = int(np.searchsorted(along, d + total / (4 * ARROWS)))
        j0, j1 = max(0, min(j0, i - 1)), min(len(xy) - 1, max(j1, i))
        dx, dy = xy[j1] - xy[j0]
        if math.hypot(dx, dy) == 0.0:
            continue
        share = (d - along[i - 1]) / max(along[i] - along[i - 1], 1e-9)
        x, y = xy[i - 1] + share * (xy[i] - xy[i - 1])
        out.append((float(x), float(y), math.atan2(dy, dx), str(labels[i])))
    return out


def _contact_line(a: Analysis, contact: Any, cxy: np.ndarray, doc: dict[str, Any]
                  ) -> ContactLine:
    heading = None
    if len(cxy) >= 2:
        d = cxy[-1] - cxy[-2]
        heading = math.atan2(float(d[1]), float(d[0]))
    line = ContactLine(str(contact.name or contact.mmsi), np.asarray(cxy, float), heading)
    cpa = doc.get("cpa")
    if cpa and cpa["distance_m"] <= CONTACT_VIEW_M and a.frame is not None:
        own = a.frame.to_local(cpa["own"]["lat_deg"], cpa["own"]["lon_deg"])
        oth = a.frame.to_local(cpa["contact"]["lat_deg"], cpa["contact"]["lon_deg"])
        line.cpa = ((float(own[0]), float(own[1])), (float(oth[0]), float(oth[1])))
        line.cpa_m = float(cpa["distance_m"])
    return line


def track_plan(a: Analysis, title: str | None = None) -> TrackPlan:
    """What the track figure shows; the legend lists only what is drawn."""
    colours = mode_colours(a.modes)
    plan = TrackPlan(title or clock_title(a, "track"), None, colours=colours)
    if a.track is None or not len(a.track) or not len(a.xy_m):
        return plan
    plan.bounds = _bounds(a)
    labels = mode_at(a.modes, a.track.t_s)
    labels[labels == ""] = NO_MODE
    for s, e, label in mode_runs(labels):
        plan.segments.append((a.xy_m[max(s - 1, 0) : e + 1], label))
    plan.arrows = _arrows(a.xy_m, labels)
    plan.start = (float(a.xy_m[0, 0]), float(a.xy_m[0, 1]))
    plan.end = (float(a.xy_m[-1, 0]), float(a.xy_m[-1, 1]))
    view = plan.bounds[2] - plan.bounds[0]
    extent: dict[str, float] = {}
    for seg, label in plan.segments:
        size = float(np.hypot(*(seg.max(axis=0) - seg.min(axis=0))))
        extent[label] = max(extent.get(label, 0.0), size)
    plan.legend = [LegendEntry(m if e >= SHORT_SHARE * view else f"{m} (short)",
                               colours[m], "thick") for m, e in extent.items()]
    plan.legend += [LegendEntry("start", "#1a9850", "O"), LegendEntry("end", "#000000", "s"),
                    LegendEntry("direction", NO_MODE_COLOUR, ">")]
    if a.obstacles:
        plan.legend.append(LegendEntry("obstacle", "#c8a165", "patch", 0.8))
    if a.contacts:
        plan.legend.append(LegendEntry("AIS contact (last report >)", "#555555", "dash"))
    if any((doc.get("cpa") or {}).get("distance_m", math.inf) <= CONTACT_VIEW_M
           for _c, _xy, doc in a.contacts):
        plan.legend.append(LegendEntry("CPA", TIMEOUT, "dash"))
    plan.obstacles = [(np.asarray(poly.exterior.coords), name,
                       (poly.representative_point().x, poly.representative_point().y))
                      for poly, name in zip(a.obstacles, a.obstacle_names, strict=True)]
    plan.contacts = [_contact_line(a, c, cxy, doc) for c, cxy, doc in a.contacts]
    plan.far_contacts = sum(1 for _c, _xy, doc in a.contacts
                            if doc.get("cpa") and doc["cpa"]["distance_m"] > CONTACT_VIEW_M)
    return plan


def plot_track(a: Analysis, title: str | None, path: str | Path) -> None:
    """Write the track figure as a PNG."""
    save_png(draw_track(track_plan(a, title)), path)
