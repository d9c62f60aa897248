"""The vehicle's own track: position, velocity and heading series, and what they add up to.

Positions come from GLOBAL_POSITION_INT (the autopilot's fused estimate) and, when the log has
none with a fix, from GPS_RAW_INT. Samples without a fix (lat = lon = 0), out of range or not
finite are dropped and counted. Headings are kept in the project's frame (ENU radians,
counter-clockwise from east) and come from ATTITUDE yaw, else GLOBAL_POSITION_INT hdg.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from papf_companion.analysis.angles import wrap_pi_array
from papf_companion.analysis.heartbeats import Span
from papf_companion.analysis.timebase import TimeBase
from papf_companion.analysis.vehicle import enum_name

if TYPE_CHECKING:
    from papf_companion.geodesy import LocalFrame

DEG_E7 = 1e-7
UINT16_UNKNOWN = 65535
MAX_PLAUSIBLE_SPEED_MPS = 200.0
"""A step between two fixes faster than this is a position jump (glitch), not travel."""
MIN_STEP_M = 1.0
"""Distance counts only moves of at least this much from the last counted point: a fix's noise
(decimetres for a fused estimate, metres for a plain GPS) otherwise adds up to metres per
minute on a vehicle standing still."""
MAX_STEP_FLOOR_M = 10.0
NOISE_FLOOR_SIGMAS = 7.0
MAD_TO_SIGMA = 1.4826
"""Median absolute deviation to standard deviation, for normal noise."""
MIN_TURN_DT_S = 0.02
MOVING_SPEED_MPS = 0.2


@dataclass(frozen=True)
class Track:
    """Own-ship positions in vehicle time; velocity NED parts in m/s (NaN when unknown)."""

    source: str
    t_s: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    v_north_mps: np.ndarray
    v_east_mps: np.ndarray
    rejected: int = 0

    @property
    def speed_mps(self) -> np.ndarray:
        return np.hypot(self.v_north_mps, self.v_east_mps)

    def __len__(self) -> int:
        return len(self.t_s)


@dataclass(frozen=True)
class HeadingSeries:
    source: str
    t_s: np.ndarray
    heading_enu_rad: np.ndarray


def compass_deg_to_enu_rad(compass_deg: np.ndarray) -> np.ndarray:
    """Compass degrees (0 = north, clockwise) -> ENU radians in (-pi, pi]."""
    return wrap_pi_array(np.radians(90.0 - np.asarray(compass_deg, dtype=float)))


def enu_rad_to_compass_deg(heading_enu_rad: np.ndarray) -> np.ndarray:
    """ENU radians -> compass degrees in [0, 360)."""
    return np.mod(90.0 - np.degrees(heading_enu_rad), 360.0)


def _valid_lat_lon(lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
    finite = np.isfinite(lat) & np.isfinite(lon)
    in_range = (np.abs(lat) <= 90.0) & (np.abs(lon) <= 180.0)
    no_fix = (lat == 0.0) & (lon == 0.0)
    return finite & in_range & ~no_fix


def _track(source: str, t: np.ndarray, lat: np.ndarray, lon: np.ndarray, vn: np.ndarray,
           ve: np.ndarray, dropped: int = 0) -> Track:
    ok = _valid_lat_lon(lat, lon)
    order = np.argsort(t[ok], kind="stable")
    return Track(source, t[ok][order], lat[ok][order], lon[ok][order], vn[ok][order],
                 ve[ok][order], int((~ok).sum()) + dropped)


def position_track(gpi: Sequence[Any], gps: Sequence[Any], tb: TimeBase) -> Track:
    """The best position series the vehicle sent (both arguments: its own messages only).

    Samples the clock analysis left out (re-sent or with a corrupted boot time) are left out
    here too, and counted as rejected.
    """
    kept = tb.kept(gpi)
    dropped = int((~kept).sum())
    gpi = [m for m, k in zip(gpi, kept.tolist(), strict=True) if k] if dropped else gpi
    if gpi:
        t = tb.at(gpi)
        lat = np.array([m.lat for m in gpi], dtype=float) * DEG_E7
        lon = np.array([m.lon for m in gpi], dtype=float) * DEG_E7
        vn = np.array([m.vx for m in gpi], dtype=float) / 100.0
        ve = np.array([m.vy for m in gpi], dtype=float) / 100.0
        track = _track("GLOBAL_POSITION_INT", t, lat, lon, vn, ve, dropped)
        if len(track):
            return track
    fixed = [m for m in gps if m.fix_type >= 2]
    if fixed:
        t = tb.at(fixed)
        lat = np.array([m.lat for m in fixed], dtype=float) * DEG_E7
        lon = np.array([m.lon for m in fixed], dtype=float) * DEG_E7
        vel = np.array([m.vel for m in fixed], dtype=float)
        cog = np.array([m.cog for m in fixed], dtype=float)
        unknown = (vel == UINT16_UNKNOWN) | (cog == UINT16_UNKNOWN)
        speed = np.where(unknown, np.nan, vel / 100.0)
        course = np.radians(cog / 100.0)
        track = _track("GPS_RAW_INT", t, lat, lon, speed * np.cos(course), speed * np.sin(course))
        if len(track):
            return track
    empty = np.zeros(0)
    rejected = len(gpi) + len(gps)
    return Track("", empty, empty, empty, empty, empty, rejected)


def _kept(msgs: Sequence[Any], tb: TimeBase) -> Sequence[Any]:
    kept = tb.kept(msgs)
    return msgs if kept.all() else [m for m, k in zip(msgs, kept.tolist(), strict=True) if k]


def heading_series(attitude: Sequence[Any], gpi: Sequence[Any], tb: TimeBase) -> HeadingSeries:
    """The vehicle's heading over time from the best source in the log.

    Samples the clock analysis left out are left out here too: a re-sent older heading placed
    at the newer time it arrived would make a turn of hundreds of degrees per second.
    """
    attitude = _kept(attitude, tb)
    gpi = _kept(gpi, tb)
    if attitude:
        yaw = np.array([m.yaw for m in attitude], dtype=float)
        ok = np.isfinite(yaw)
        if ok.any():
            t = tb.at(attitude)[ok]
            return HeadingSeries("ATTITUDE", t, wrap_pi_array(math.pi / 2 - yaw[ok]))
    if gpi:
        hdg = np.array([m.hdg for m in gpi], dtype=float)
        ok = hdg != UINT16_UNKNOWN
        if ok.any():
            return HeadingSeries("GLOBAL_POSITION_INT", tb.at(gpi)[ok],
                                 compass_deg_to_enu_rad(hdg[ok] / 100.0))
    return HeadingSeries("", np.zeros(0), np.zeros(0))


def local_xy(track: Track, frame: LocalFrame) -> np.ndarray:
    """(N, 2) east/north metres about the frame's origin."""
    if not len(track):
        return np.zeros((0, 2))
    x, y = frame.to_local_arrays(track.lat_deg, track.lon_deg)
    return np.column_stack((x, y))


def _stats(values: np.ndarray) -> dict[str, float] | None:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return None
    return {"mean": float(v.mean()), "median": float(np.median(v)),
            "p95": float(np.percentile(v, 95)), "max": float(v.max())}


def _within(t_s: np.ndarray, spans: Sequence[Span]) -> np.ndarray:
    inside = np.zeros(len(t_s), dtype=bool)
    for s in spans:
        inside |= (t_s >= s.start_t_s) & (t_s <= s.end_t_s)
    return inside


def position_noise_m(xy_m: np.ndarray) -> float:
    """The white noise on the positions, per axis, from their second differences.

    Three consecutive fixes of a vehicle that moves smoothly lie nearly on a line, so
    x[i+1] - 2 x[i] + x[i-1] is mostly noise, with six times its variance; a median keeps
    turns and glitches out of it. About 0 for an autopilot's fused estimate.
    """
    if len(xy_m) < 3:
        return 0.0
    d2 = xy_m[2:] - 2.0 * xy_m[1:-1] + xy_m[:-2]
    d2 = d2[np.isfinite(d2).all(axis=1)]
    if d2.size == 0:
        return 0.0
    mad = np.median(np.abs(d2 - np.median(d2, axis=0)), axis=0)
    return float(np.mean(MAD_TO_SIGMA * mad) / math.sqrt(6.0))


def noise_floor(gps: Sequence[Any], xy_m: np.ndarray | None = None) -> float:
    """How far a fix must move from the last counted one to count as travel.

    At least 1 m; at least the GPS's median reported horizontal accuracy
    (GPS_RAW_INT.h_acc, mm, MAVLink 2; 0 when not reported); and at least 7 times the
    positions' white noise, so that two noisy fixes of a standing vehicle are this far apart
    less than once in 10^5 (the distance between them is Rayleigh distributed) and a straight
    run comes out at most 2 % long. At most 10 m.
    """
    acc = np.array([getattr(m, "h_acc", 0) for m in gps], dtype=float) / 1000.0
    acc = acc[np.isfinite(acc) & (acc > 0.0)]
    reported = float(np.median(acc)) if acc.size else 0.0
    white = NOISE_FLOOR_SIGMAS * position_noise_m(xy_m) if xy_m is not None else 0.0
    return min(max(MIN_STEP_M, reported, white), MAX_STEP_FLOOR_M)


def path_length(xy_m: np.ndarray, t_s: np.ndarray, floor_m: float) -> tuple[float, float, int]:
    """(distance over moves of >= floor_m, distance over every fix, position jumps).

    Moves are measured from the last counted point, so noise about a standing point adds
    nothing while a straight run loses at most the last metre. A step faster than 200 m/s is
    a position jump: not counted, and the track picks up from where the jump landed.
    """
    step = np.hypot(*np.diff(xy_m, axis=0).T)
    dt = np.diff(t_s)
    jump = (step > MAX_PLAUSIBLE_SPEED_MPS * np.maximum(dt, 0.0)) & (step > 1.0)
    raw = float(step[~jump].sum())
    total, jumps = 0.0, int(jump.sum())
    x0, y0 = float(xy_m[0, 0]), float(xy_m[0, 1])
    xs, ys = xy_m[:, 0].tolist(), xy_m[:, 1].tolist()
    for i, is_jump in enumerate(jump.tolist(), start=1):
        if is_jump:
            x0, y0 = xs[i], ys[i]
            continue
        d = math.hypot(xs[i] - x0, ys[i] - y0)
        if d >= floor_m:
            total += d
            x0, y0 = xs[i], ys[i]
    return total, raw, jumps


def travel_summary(
    track: Track, xy_m: np.ndarray, heading: HeadingSeries, armed: Sequence[Span] = (),
    noise_floor_m: float = MIN_STEP_M,
) -> dict[str, Any]:
    """Distance, speed statistics, turn rates and position jumps.

    The turn rate is taken while armed when the log has armed time: a disarmed vehicle's
    heading jumps as the attitude estimate aligns, which is no turn.
    """
    out: dict[str, Any] = {"position_source": track.source or None, "positions": len(track),
                           "positions_rejected": track.rejected}
    out["distance_noise_floor_m"] = noise_floor_m
    if len(track) >= 2:
        distance, raw, jumps = path_length(xy_m, track.t_s, noise_floor_m)
        out["distance_m"] = distance
        out["distance_every_fix_m"] = raw
        out["position_jumps"] = jumps
        out["duration_s"] = float(track.t_s[-1] - track.t_s[0])
    else:
        out["distance_m"] = 0.0 if len(track) else None
        out["distance_every_fix_m"] = out["distance_m"]
        out["position_jumps"] = 0
        out["duration_s"] = 0.0 if len(track) else None
    speed = track.speed_mps
    stats = _stats(speed)
    if stats is not None:
        moving = speed[np.isfinite(speed) & (speed >= MOVING_SPEED_MPS)]
        stats = {f"{k}_mps": v for k, v in stats.items()}
        stats["moving_share"] = float(moving.size / np.isfinite(speed).sum())
        stats["moving_mean_mps"] = float(moving.mean()) if moving.size else 0.0
    out["speed"] = stats
    out["heading_source"] = heading.source or None
    out["turn_rate"] = None
    if len(heading.t_s) >= 2:
        dt = np.diff(heading.t_s)
        dh = wrap_pi_array(np.diff(heading.heading_enu_rad))
        ok = dt >= MIN_TURN_DT_S
        if armed:
            ok &= _within(heading.t_s[1:], armed) & _within(heading.t_s[:-1], armed)
        if ok.any():
            rate = np.degrees(np.abs(dh[ok]) / dt[ok])
            i = int(np.argmax(rate))
            out["turn_rate"] = {"while_armed": bool(armed), "max_deg_per_s": float(rate[i]),
                                "max_t_s": float(heading.t_s[1:][ok][i]),
                                "p95_deg_per_s": float(np.percentile(rate, 95))}
    return out


def gps_quality(gps: Sequence[Any], tb: TimeBase) -> dict[str, Any] | None:
    """Fix type over time (spans), satellites and horizontal dilution from GPS_RAW_INT."""
    if not gps:
        return None
    t = tb.at(gps)
    spans: list[Span] = []
    for m, ti in zip(gps, t, strict=True):
        name = enum_name("GPS_FIX_TYPE", int(m.fix_type), "GPS_FIX_TYPE_")
        if spans and spans[-1].label == name:
            continue
        if spans:
            prev = spans[-1]
            spans[-1] = Span(prev.label, prev.start_t_s, float(ti), prev.custom_mode)
        spans.append(Span(name, float(ti), float(ti), int(m.fix_type)))
    spans[-1] = Span(spans[-1].label, spans[-1].start_t_s, float(t[-1]), spans[-1].custom_mode)
    fix = np.array([m.fix_type for m in gps])
    sats = np.array([m.satellites_visible for m in gps], dtype=float)
    sats[sats == 255] = np.nan
    eph = np.array([m.eph for m in gps], dtype=float)
    eph[eph == UINT16_UNKNOWN] = np.nan
    first_3d = np.flatnonzero(fix >= 3)
    total = float(t[-1] - t[0])
    share: dict[str, float] = {}
    if total > 0:
        for s in spans:
            share[s.label] = share.get(s.label, 0.0) + s.duration_s / total
    return {
        "samples": len(gps),
        "fix_spans": [{"fix": s.label, "fix_type": s.custom_mode, "start_t_s": s.start_t_s,
                       "end_t_s": s.end_t_s, "duration_s": s.duration_s} for s in spans],
        "time_share_by_fix": share,
        "first_3d_fix_t_s": float(t[first_3d[0]]) if first_3d.size else None,
        "satellites": _minmax(sats),
        "hdop": _minmax(eph / 100.0),
    }


def _minmax(values: np.ndarray) -> dict[str, float] | None:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return None
    return {"min": float(v.min()), "median": float(np.median(v)), "max": float(v.max())}
