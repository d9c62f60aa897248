"""Commanded against achieved heading and speed: tracking error and response delay.

Commands are the guided targets sent to the vehicle, read with ArduRover's semantics
(docs/analysis.md): SET_ATTITUDE_TARGET's quaternion yaw is the heading and thrust x WP_SPEED
the speed; SET_POSITION_TARGET_* velocity gives the heading atan2(vy, vx) and speed |v| (capped
at WP_SPEED), with a yaw the heading from yaw and the sign of vx the direction. A target holds
until the next one, until GUID_TIMEOUT expires or until the vehicle leaves GUIDED; targets that
arrive outside GUIDED are dropped, as the vehicle drops them. Logs without targets fall back on
NAV_CONTROLLER_OUTPUT's nav_bearing in the navigating modes (heading only).

Headings are ENU radians inside; an error is achieved minus commanded, wrapped, so positive
means the vehicle points counter-clockwise (to port) of the command. Speeds are the velocity
along the heading (negative when reversing).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from papf_companion.analysis.angles import wrap_pi, wrap_pi_array
from papf_companion.analysis.defaults import TARGET_TYPES
from papf_companion.analysis.track import HeadingSeries, Track, compass_deg_to_enu_rad

GUIDED = "GUIDED"
NAVIGATING_MODES = frozenset({"AUTO", "GUIDED", "RTL", "SMART_RTL"})
DEFAULT_GUID_TIMEOUT_S = 3.0
HEADING_STEP_RAD = math.radians(10.0)
SPEED_STEP_MPS = 0.5
HEADING_SAME_RAD = math.radians(1.0)
SPEED_SAME_MPS = 0.05
NAV_BEARING_UNUSED_SHARE = 0.9
ONSET_SHARE = 0.1
"""A response starts when the vehicle has covered 10 % of a step and reaches it within 10 %."""
MAX_LAG_S = 5.0
LAG_STEP_S = 0.05
"""Shifts tried when the command has no steps: 0 to 5 s in 50 ms."""
LAG_BY_STEPS = "step onsets"
LAG_BY_SHIFT = "least-error shift"

# SET_ATTITUDE_TARGET type_mask bits
ATT_IGNORE_YAW_RATE = 4
ATT_IGNORE_THROTTLE = 64
ATT_IGNORE_ATTITUDE = 128
# SET_POSITION_TARGET_* type_mask bits, read in pairs as ArduRover does
POS_IGNORE = 1 | 2
VEL_IGNORE = 8 | 16
ACC_IGNORE = 64 | 128
YAW_IGNORE = 1024
YAW_RATE_IGNORE = 2048
NED_FRAMES = frozenset({0, 1, 3, 5, 6, 7, 10, 11})
"""Frames whose velocity is north/east (global frames, LOCAL_NED, LOCAL_OFFSET_NED)."""


@dataclass(frozen=True)
class Target:
    """One guided target as the vehicle reads it; None where it sets no heading or speed."""

    t_s: float
    kind: str
    heading_enu_rad: float | None
    speed_mps: float | None


@dataclass(frozen=True)
class Hold:
    """A stretch of time with one commanded value."""

    start_t_s: float
    end_t_s: float
    value: float


def param_series(params: Sequence[Any], t_s: np.ndarray, name: str) -> list[tuple[float, float]]:
    """(t_s, value) of every PARAM_VALUE report of `name`, finite values only."""
    out = []
    for msg, t in zip(params, t_s, strict=True):
        if msg.param_id == name and math.isfinite(msg.param_value):
            out.append((float(t), float(msg.param_value)))
    return out


def value_at(series: Sequence[tuple[float, float]], t_s: float) -> float | None:
    """The latest value reported at or before t_s (else the first one reported)."""
    if not series:
        return None
    best = series[0][1]
    for t, v in series:
        if t > t_s:
            break
        best = v
    return best


def quaternion_yaw(w: float, x: float, y: float, z: float) -> float:
    """The yaw (NED, rad) of a MAVLink attitude quaternion, as pymavlink's Quaternion.euler[2]
    gives it (normalised first), without building its matrices per target."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _attitude_target(msg: Any, t: float, wp_speed: float | None) -> Target:
    mask = int(msg.type_mask)
    heading = None
    kind = "attitude"
    if mask & ATT_IGNORE_ATTITUDE:
        kind = "dropped"
    elif not mask & ATT_IGNORE_YAW_RATE:
        kind = "turn_rate"
    else:
        w, x, y, z = (float(v) for v in msg.q)
        if all(math.isfinite(v) for v in (w, x, y, z)) and any((w, x, y, z)):
            heading = wrap_pi(math.pi / 2 - quaternion_yaw(w, x, y, z))
    speed = None
    if not mask & ATT_IGNORE_THROTTLE and wp_speed is not None and math.isfinite(msg.thrust):
        speed = max(-1.0, min(1.0, float(msg.thrust))) * wp_speed
    return Target(t, kind, heading, speed)


def _position_target(msg: Any, t: float, wp_speed: float | None) -> Target:
    mask = int(msg.type_mask)
    if (mask & ACC_IGNORE) == 0:
        return Target(t, "dropped", None, None)  # "set ACC_IGNORE in mask"
    if (mask & POS_IGNORE) == 0:
        return Target(t, "position", None, None)
    if mask & VEL_IGNORE:
        return Target(t, "dropped", None, None)
    vx, vy = float(msg.vx), float(msg.vy)
    if not (math.isfinite(vx) and math.isfinite(vy)):
        return Target(t, "dropped", None, None)
    speed = math.hypot(vx, vy)
    if wp_speed is not None:
        speed = min(speed, wp_speed)
    ned = int(msg.coordinate_frame) in NED_FRAMES
    if not mask & YAW_IGNORE:
        yaw = float(msg.yaw)
        heading = wrap_pi(math.pi / 2 - yaw) if math.isfinite(yaw) else None
        return Target(t, "velocity_yaw", heading, math.copysign(speed, vx) if vx else speed)
    if not mask & YAW_RATE_IGNORE:
        return Target(t, "turn_rate", None, speed)
    heading = wrap_pi(math.atan2(vx, vy)) if ned and speed > 0 else None
    return Target(t, "velocity", heading, speed)


def read_targets(
    msgs_by_type: dict[str, Sequence[Any]],
    t_by_type: dict[str, np.ndarray],
    wp_speed: Callable[[float], float | None],
) -> list[Target]:
    """All guided targets in time order, read as the vehicle reads them."""
    out: list[Target] = []
    for name in TARGET_TYPES:
        for msg, t in zip(msgs_by_type.get(name, ()), t_by_type.get(name, ()), strict=True):
            read = _attitude_target if name == "SET_ATTITUDE_TARGET" else _position_target
            out.append(read(msg, float(t), wp_speed(float(t))))
    out.sort(key=lambda tg: tg.t_s)
    return out


def holds(
    targets: Sequence[Target],
    value: Callable[[Target], float | None],
    timeout_s: float,
    guided_until: Callable[[float], float | None],
    same: float,
    angular: bool,
) -> list[Hold]:
    """Stretches of one commanded value (contiguous targets with the same value merged)."""
    out: list[Hold] = []
    for i, tg in enumerate(targets):
        v = value(tg)
        until = guided_until(tg.t_s)
        if v is None or until is None:
            continue
        end = min(tg.t_s + timeout_s, until)
        if i + 1 < len(targets):
            end = min(end, targets[i + 1].t_s)
        if end <= tg.t_s:
            continue
        if out:
            prev = out[-1]
            diff = wrap_pi(v - prev.value) if angular else v - prev.value
            if tg.t_s - prev.end_t_s <= 1e-6 and abs(diff) <= same:
                out[-1] = Hold(prev.start_t_s, end, prev.value)
                continue
        out.append(Hold(tg.t_s, end, v))
    return out


def _interp(t: np.ndarray, ts: np.ndarray, vs: np.ndarray, angular: bool) -> np.ndarray:
    if angular:
        c = np.interp(t, ts, np.cos(vs))
        s = np.interp(t, ts, np.sin(vs))
        return np.arctan2(s, c)
    return np.interp(t, ts, vs)


def _error_stats(err: np.ndarray, scale: float, unit: str) -> dict[str, float] | None:
    if err.size == 0:
        return None
    e = err * scale
    a = np.abs(e)
    return {f"mean_{unit}": float(e.mean()), f"mean_abs_{unit}": float(a.mean()),
            f"rms_{unit}": float(np.sqrt(np.mean(e * e))),
            f"p95_abs_{unit}": float(np.percentile(a, 95)), f"max_abs_{unit}": float(a.max())}


def _med_max(values: list[float]) -> dict[str, float] | None:
    if not values:
        return None
    return {"median": float(np.median(values)), "max": float(np.max(values))}


def _command_at(hold_list: Sequence[Hold], t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mask of t_s inside a hold, the commanded value there)."""
    inside = np.zeros(len(t_s), dtype=bool)
    value = np.zeros(len(t_s))
    for h in hold_list:
        m = (t_s >= h.start_t_s) & (t_s < h.end_t_s)
        inside |= m
        value[m] = h.value
    return inside, value


def best_shift(
    hold_list: Sequence[Hold], t_ach: np.ndarray, v_ach: np.ndarray, angular: bool,
    min_change: float,
) -> float | None:
    """The delay (0 to 5 s) by which the achieved series best follows the command.

    For commands that change smoothly (a planner's stream of small corrections) there is no
    step to time, but the achieved series still trails the command: the shift of it that
    minimises the mean squared tracking error is the lag. None when the command changes by
    less than `min_change` in all (nothing to line up) or the best shift is the longest tried
    (the lag, if any, is longer).
    """
    change = 0.0
    for a, b in itertools.pairwise(hold_list):
        diff = wrap_pi(b.value - a.value) if angular else b.value - a.value
        change += abs(diff)
    if change < min_change or t_ach.size < 2:
        return None
    inside, cmd = _command_at(hold_list, t_ach)
    inside &= t_ach + MAX_LAG_S <= t_ach[-1]
    if inside.sum() < 2:
        return None
    t, c = t_ach[inside], cmd[inside]
    shifts = np.arange(0.0, MAX_LAG_S + LAG_STEP_S / 2, LAG_STEP_S)
    cost = np.empty(len(shifts))
    for k, shift in enumerate(shifts):
        err = _interp(t + shift, t_ach, v_ach, angular) - c
        if angular:
            err = wrap_pi_array(err)
        cost[k] = float(np.mean(err * err))
    k = int(np.argmin(cost))
    if k == len(shifts) - 1:
        return None
    if k > 0:  # a parabola through the three costs around the minimum
        a, b, c2 = cost[k - 1], cost[k], cost[k + 1]
        curve = a - 2.0 * b + c2
        if curve > 0.0:
            return float(shifts[k] + 0.5 * LAG_STEP_S * (a - c2) / curve)
    return float(shifts[k])


def compare(
    hold_list: Sequence[Hold], t_ach: np.ndarray, v_ach: np.ndarray, angular: bool,
    step_min: float, scale: float, unit: str,
) -> dict[str, Any] | None:
    """Error statistics over the commanded stretches, the response to each step and the lag.

    The lag is the median step delay when the command has steps, else `best_shift`; the
    summary names the method.
    """
    if not hold_list or t_ach.size < 2:
        return None
    errors = []
    delays: list[float] = []
    reaches: list[float] = []
    steps = unreached = 0
    prev: Hold | None = None
    for h in hold_list:
        inside = (t_ach >= h.start_t_s) & (t_ach < h.end_t_s)
        err = v_ach[inside] - h.value
        errors.append(wrap_pi_array(err) if angular else err)
        before, prev = prev, h
        if not (t_ach[0] <= h.start_t_s <= t_ach[-1]):
            continue
        if before is not None and h.start_t_s - before.end_t_s <= 1e-6:
            change = wrap_pi(h.value - before.value) if angular else h.value - before.value
            if abs(change) < step_min:
                continue  # the command drifts; only a jump in it is a step to respond to
        start = float(_interp(np.array([h.start_t_s]), t_ach, v_ach, angular)[0])
        step = wrap_pi(h.value - start) if angular else h.value - start
        if abs(step) < step_min:
            continue
        steps += 1
        after = (t_ach > h.start_t_s) & (t_ach <= h.end_t_s)
        tt, vv = t_ach[after], v_ach[after]
        moved = wrap_pi_array(vv - start) if angular else vv - start
        left = wrap_pi_array(h.value - vv) if angular else h.value - vv
        onset = np.flatnonzero(moved * math.copysign(1.0, step) >= ONSET_SHARE * abs(step))
        near = np.flatnonzero(np.abs(left) <= ONSET_SHARE * abs(step))
        if onset.size:
            delays.append(float(tt[onset[0]] - h.start_t_s))
        if near.size:
            reaches.append(float(tt[near[0]] - h.start_t_s))
        else:
            unreached += 1
    all_err = np.concatenate(errors) if errors else np.zeros(0)
    lag: float | None = float(np.median(delays)) if delays else None
    method = LAG_BY_STEPS if delays else None
    if lag is None:
        lag = best_shift(hold_list, t_ach, v_ach, angular, step_min)
        method = LAG_BY_SHIFT if lag is not None else None
    return {
        "samples": int(all_err.size),
        "commanded_s": float(sum(h.end_t_s - h.start_t_s for h in hold_list)),
        "error": _error_stats(all_err, scale, unit),
        "response": {"steps": steps, "responded": len(delays), "reached": len(reaches),
                     "unreached": unreached, "delay_s": _med_max(delays),
                     "reach_s": _med_max(reaches), "lag_s": lag, "lag_method": method},
    }


def forward_speed(track: Track, heading: HeadingSeries) -> np.ndarray:
    """Velocity along the heading at each track sample (negative when going astern)."""
    if not len(track) or heading.t_s.size == 0:
        return track.speed_mps
    h = _interp(track.t_s, heading.t_s, heading.heading_enu_rad, angular=True)
    return track.v_east_mps * np.cos(h) + track.v_north_mps * np.sin(h)


def position_spans(
    targets: Sequence[Target], guided_until: Callable[[float], float | None],
) -> list[tuple[float, float]]:
    """When a position target is in force: from it to the next target or the end of GUIDED.

    ArduRover drives to a position target until it gets there or gets another target; no
    GUID_TIMEOUT applies.
    """
    out: list[tuple[float, float]] = []
    for i, tg in enumerate(targets):
        until = guided_until(tg.t_s)
        if tg.kind != "position" or until is None:
            continue
        end = min(until, targets[i + 1].t_s) if i + 1 < len(targets) else until
        if out and abs(out[-1][1] - tg.t_s) <= 1e-6:
            out[-1] = (out[-1][0], end)
        elif end > tg.t_s:
            out.append((tg.t_s, end))
    return out


def clip_holds(hold_list: Sequence[Hold], spans: Sequence[tuple[float, float]]) -> list[Hold]:
    """The parts of each hold inside the spans."""
    out: list[Hold] = []
    for h in hold_list:
        for lo, hi in spans:
            start, end = max(h.start_t_s, lo), min(h.end_t_s, hi)
            if end > start:
                out.append(Hold(start, end, h.value))
    return out


def nav_heading_field(nco: Sequence[Any]) -> str:
    """nav_bearing, unless it is almost always 0 (ArduRover leaves it so): then target_bearing."""
    zero = sum(1 for m in nco if m.nav_bearing == 0)
    return "target_bearing" if nco and zero >= NAV_BEARING_UNUSED_SHARE * len(nco) else \
        "nav_bearing"


def nav_holds(
    nco: Sequence[Any], t_s: np.ndarray, navigating: Callable[[float], float | None],
    field: str = "nav_bearing",
) -> list[Hold]:
    """NAV_CONTROLLER_OUTPUT's bearing as a heading command while the vehicle navigates."""
    out: list[Hold] = []
    values = compass_deg_to_enu_rad(np.array([float(getattr(m, field)) for m in nco]))
    for i, (t, value) in enumerate(zip(t_s.tolist(), values.tolist(), strict=True)):
        until = navigating(t)
        if until is None:
            continue
        end = min(until, float(t_s[i + 1])) if i + 1 < len(t_s) else until
        if end <= t:
            continue
        if out and abs(out[-1].end_t_s - t) <= 1e-6 and abs(wrap_pi(value - out[-1].value)) \
                <= HEADING_SAME_RAD:
            out[-1] = Hold(out[-1].start_t_s, end, out[-1].value)
        else:
            out.append(Hold(float(t), end, value))
    return out
