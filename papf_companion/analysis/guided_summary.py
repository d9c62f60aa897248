"""The summary's `guided` section: what the vehicle was told to do against what it did.

The command is the guided targets a companion sent when there are any (a position target's
heading is the autopilot's bearing to it); without them, the autopilot's own bearing to its
waypoint in the modes that navigate. Each becomes holds (stretches of one command) that
`guided.compare` measures the achieved heading and speed against.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from papf_companion.analysis import guided as gd
from papf_companion.analysis.heartbeats import Span
from papf_companion.analysis.problems import Problems
from papf_companion.analysis.timebase import TimeBase
from papf_companion.analysis.tlog_scan import TlogScan
from papf_companion.analysis.track import HeadingSeries, Track
from papf_companion.analysis.vehicle import Vehicle, from_vehicle, to_vehicle

GUIDED_TARGETS = "guided targets"
WAYPOINT_BEARING = "waypoint bearing"
"""Without guided targets, the autopilot's own bearing to its waypoint is the command."""


def _time_by_mode(hold_list: Sequence[gd.Hold], modes: Sequence[Span]) -> dict[str, float]:
    """Commanded seconds by the mode in force when each stretch began."""
    out: dict[str, float] = {}
    for h in hold_list:
        mode = next((s.label for s in modes if s.start_t_s <= h.start_t_s <= s.end_t_s), "")
        out[mode or "unknown"] = out.get(mode or "unknown", 0.0) + h.end_t_s - h.start_t_s
    return out


def guided_section(scan: TlogScan, tb: TimeBase, vehicle: Vehicle | None, modes: list[Span],
                   armed: list[Span], heading: HeadingSeries, track: Track, fwd: np.ndarray,
                   problems: Problems
                   ) -> tuple[dict[str, Any] | None, list[gd.Hold], list[gd.Hold]]:
    """The section (None when nothing was commanded) and the heading and speed holds."""
    params = from_vehicle(vehicle, scan.of("PARAM_VALUE"))
    pt = tb.at(params)
    wp = gd.param_series(params, pt, "WP_SPEED")
    guid = gd.param_series(params, pt, "GUID_TIMEOUT")
    timeout = guid[-1][1] if guid and guid[-1][1] > 0 else gd.DEFAULT_GUID_TIMEOUT_S
    msgs = {name: to_vehicle(vehicle, scan.of(name)) for name in gd.TARGET_TYPES}
    times = {name: tb.at(m) for name, m in msgs.items()}
    targets = gd.read_targets(msgs, times, lambda t: gd.value_at(wp, t))

    def until(names: frozenset[str], need_armed: bool) -> Callable[[float], float | None]:
        """When the mode in force at t (one of `names`, armed if asked) ends; None if none."""

        def f(t: float) -> float | None:
            for s in modes:
                if s.start_t_s <= t <= s.end_t_s and s.label in names:
                    if not need_armed:
                        return s.end_t_s
                    for a in armed:
                        if a.start_t_s <= t <= a.end_t_s:
                            return min(s.end_t_s, a.end_t_s)
                    return None
            return None
        return f

    ht, hv = heading.t_s, heading.heading_enu_rad
    if targets:
        in_guided = until(frozenset({gd.GUIDED}), need_armed=False)
        h_holds = gd.holds(targets, lambda tg: tg.heading_enu_rad, timeout, in_guided,
                           gd.HEADING_SAME_RAD, angular=True)
        s_holds = gd.holds(targets, lambda tg: tg.speed_mps, timeout, in_guided,
                           gd.SPEED_SAME_MPS, angular=False)
        kinds = Counter(tg.kind for tg in targets)
        outside = sum(1 for tg in targets if in_guided(tg.t_s) is None)
        nco = from_vehicle(vehicle, scan.of("NAV_CONTROLLER_OUTPUT"))
        source = "targets"
        if kinds.get("position") and nco:
            # A position target is a "go to": the autopilot steers for it, and its bearing to
            # the point (NAV_CONTROLLER_OUTPUT) is the heading command while it is in force.
            nav_field = gd.nav_heading_field(nco)
            going = gd.position_spans(targets, in_guided)
            nav = gd.clip_holds(gd.nav_holds(nco, tb.at(nco), in_guided, nav_field), going)
            if nav:
                h_holds = sorted([*h_holds, *nav], key=lambda h: h.start_t_s)
                source = f"targets; NAV_CONTROLLER_OUTPUT.{nav_field} for position targets"
        if msgs["SET_ATTITUDE_TARGET"] and not wp:
            problems.add("wp_speed_unknown", "SET_ATTITUDE_TARGET thrust is a share of WP_SPEED "
                         "and the log has no PARAM_VALUE for it: commanded speed unknown", None)
        doc: dict[str, Any] = {
            "command": GUIDED_TARGETS,
            "source": source,
            "targets_by_type": {k: len(v) for k, v in msgs.items() if v},
            "targets_by_kind": dict(kinds),
            "targets_outside_guided": outside,
            "wp_speed_mps": wp[-1][1] if wp else None,
            "guid_timeout_s": timeout,
            "guid_timeout_source": "PARAM_VALUE" if guid else "default",
        }
    else:
        nco = from_vehicle(vehicle, scan.of("NAV_CONTROLLER_OUTPUT"))
        if not nco:
            return None, [], []
        nav_field = gd.nav_heading_field(nco)
        h_holds = gd.nav_holds(nco, tb.at(nco), until(gd.NAVIGATING_MODES, need_armed=True),
                               nav_field)
        s_holds = []
        if not h_holds:
            return None, [], []
        doc = {"command": WAYPOINT_BEARING,
               "source": f"NAV_CONTROLLER_OUTPUT.{nav_field}", "targets_by_type": {},
               "targets_by_kind": {}, "targets_outside_guided": 0, "wp_speed_mps": None,
               "guid_timeout_s": None, "guid_timeout_source": None}
    doc["commanded_in_modes_s"] = _time_by_mode(h_holds or s_holds, modes)
    doc["heading"] = gd.compare(h_holds, ht, hv, True, gd.HEADING_STEP_RAD, 180.0 / math.pi,
                                "deg")
    doc["speed"] = gd.compare(s_holds, track.t_s, fwd, False, gd.SPEED_STEP_MPS, 1.0, "mps")
    return doc, h_holds, s_holds
