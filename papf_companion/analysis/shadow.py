"""Shadow mode: what the service would have commanded against what the boat did.

In shadow mode (``guidance.mode: shadow``, ``papf-companion run --shadow``) the service plans
every cycle and logs a ``plan`` event (heading in local ENU degrees, speed, encounters), but
sends no target, mode change or arm command: a person drives in MANUAL, or the autopilot runs
AUTO. This module lines the plans up with the vehicle's own track from the tlog
(GLOBAL_POSITION_INT: ``hdg`` and ``vx``/``vy``, on the vehicle's time_boot_ms, the clock the
events' ``t_s`` is kept on) and reports:

- the heading difference over time (service minus boat, wrapped to [-180, 180) degrees,
  positive = the service would have steered further to starboard) and the speed difference;
- per encounter the service held as active: when the service's heading first departed from the
  boat's by at least ``divergence_deg`` (it would have turned away), when the boat's own
  heading first moved that far from where it pointed as the encounter began, and the lead
  (positive: the service would have turned away that many seconds sooner; None: the boat never
  turned within the log).
"""

from __future__ import annotations

import bisect
import itertools
import json
import math
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from papf_companion.analysis.errors import LogError

DIVERGENCE_DEG = 15.0
"""A heading difference this large is a turn, not steering noise."""
MAX_MATCH_S = 1.0
"""A plan is compared with the boat's state at most this far from it in time."""
UNDER_WAY_MPS = 0.5
"""Below this ground speed the boat's heading says nothing about its course."""


@dataclass(frozen=True, slots=True)
class BoatSample:
    t_s: float
    heading_deg: float
    """Course over ground, compass degrees (0 north, clockwise)."""
    speed_mps: float


@dataclass(frozen=True, slots=True)
class ShadowSample:
    t_s: float
    service_heading_deg: float
    boat_heading_deg: float
    heading_diff_deg: float
    service_speed_mps: float
    boat_speed_mps: float
    speed_diff_mps: float


@dataclass(frozen=True, slots=True)
class TurnAway:
    contact: str
    active_from_s: float
    service_turn_s: float | None
    boat_turn_s: float | None

    @property
    def lead_s(self) -> float | None:
        if self.service_turn_s is None or self.boat_turn_s is None:
            return None
        return self.boat_turn_s - self.service_turn_s


@dataclass
class ShadowComparison:
    samples: list[ShadowSample] = field(default_factory=list)
    turns: list[TurnAway] = field(default_factory=list)
    plans: int = 0
    sent: dict[str, dict[str, int]] = field(default_factory=dict)
    """Per source "sysid:compid" other than the autopilot: guided targets and commands
    (COMMAND_LONG/INT but telemetry requests, SET_MODE) in the tlog. A shadow run's companion
    has none."""

    def summary(self) -> dict[str, Any]:
        heading = [abs(s.heading_diff_deg) for s in self.samples]
        speed = [s.speed_diff_mps for s in self.samples]
        return {
            "plans": self.plans,
            "compared": len(self.samples),
            "sent": self.sent,
            "heading_diff_deg": _stats(heading),
            "speed_diff_mps": _stats(speed),
            "time_diverged_s": round(sum(_durations(self.samples, DIVERGENCE_DEG)), 1),
            "turn_aways": [{"contact": t.contact, "active_from_s": t.active_from_s,
                            "service_turn_s": t.service_turn_s, "boat_turn_s": t.boat_turn_s,
                            "lead_s": None if t.lead_s is None else round(t.lead_s, 1)}
                           for t in self.turns],
        }


def _stats(values: Sequence[float]) -> dict[str, float | None]:
    if not values:
        return {"median": None, "p95": None, "max_abs": None}
    ordered = sorted(values)
    p95 = ordered[min(len(ordered) - 1, math.ceil(0.95 * len(ordered)) - 1)]
    return {"median": round(statistics.median(ordered), 3), "p95": round(p95, 3),
            "max_abs": round(max(abs(v) for v in ordered), 3)}


def _durations(samples: Sequence[ShadowSample], limit_deg: float) -> Iterable[float]:
    for a, b in itertools.pairwise(samples):
        if abs(a.heading_diff_deg) >= limit_deg:
            yield min(b.t_s - a.t_s, MAX_MATCH_S)


def wrap_deg(angle_deg: float) -> float:
    return (angle_deg + 180.0) % 360.0 - 180.0


def enu_to_compass_deg(heading_enu_deg: float) -> float:
    return (90.0 - heading_enu_deg) % 360.0


TARGETS = frozenset({"SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_LOCAL_NED",
                     "SET_POSITION_TARGET_GLOBAL_INT"})
COMMANDS = frozenset({"COMMAND_LONG", "COMMAND_INT", "SET_MODE"})
TELEMETRY_REQUESTS = frozenset({511, 512, 519, 520})
"""SET_MESSAGE_INTERVAL, REQUEST_MESSAGE, REQUEST_PROTOCOL_VERSION, REQUEST_AUTOPILOT_
CAPABILITIES: a shadow run asks for its telemetry like any ground station; these move
nothing, so they are not counted as commands."""


def read_tlog(path: str | Path) -> tuple[list[BoatSample], dict[str, dict[str, int]]]:
    """The vehicle's GLOBAL_POSITION_INT (course from vx/vy, else hdg) in time order, and
    the targets and commands each other source sent."""
    from pymavlink import mavutil

    p = Path(path)
    if not p.is_file():
        raise LogError(f"{p}: no such tlog")
    log = mavutil.mavlink_connection(str(p))
    out: list[BoatSample] = []
    sent: dict[str, dict[str, int]] = {}
    wanted = ["GLOBAL_POSITION_INT", *TARGETS, *COMMANDS]
    try:
        while (m := log.recv_match(type=wanted)) is not None:
            kind = m.get_type()
            if kind != "GLOBAL_POSITION_INT":
                if kind.startswith("COMMAND_") and m.command in TELEMETRY_REQUESTS:
                    continue
                if m.get_srcComponent() != 1:
                    counts = sent.setdefault(f"{m.get_srcSystem()}:{m.get_srcComponent()}",
                                             {"targets": 0, "commands": 0})
                    counts["targets" if kind in TARGETS else "commands"] += 1
                continue
            if m.get_srcComponent() != 1:  # the autopilot's own, not a forwarded one
                continue
            vn, ve = m.vx / 100.0, m.vy / 100.0
            speed = math.hypot(vn, ve)
            if speed >= UNDER_WAY_MPS:
                heading = math.degrees(math.atan2(ve, vn)) % 360.0
            elif m.hdg != 65535:
                heading = m.hdg / 100.0
            else:
                continue
            out.append(BoatSample(m.time_boot_ms / 1000.0, heading, speed))
    finally:
        log.close()
    out.sort(key=lambda s: s.t_s)
    return out, sent


def plans_from_events(path: str | Path) -> list[dict[str, Any]]:
    """The `plan` events of events.jsonl (lines that are not JSON objects are skipped)."""
    p = Path(path)
    try:
        lines = p.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise LogError(f"{p}: cannot read the event log ({exc.strerror or exc})") from None
    plans = []
    for line in lines:
        try:
            ev = json.loads(line)
        except json.JSONDecodeError:
            continue
        if not isinstance(ev, dict):
            continue
        if ev.get("event") == "plan" and isinstance(ev.get("t_s"), int | float):
            plans.append(ev)
    return plans


def compare(plans: Sequence[dict[str, Any]], track: Sequence[BoatSample],
            divergence_deg: float = DIVERGENCE_DEG) -> ShadowComparison:
    """Line up each plan with the nearest boat sample (within MAX_MATCH_S)."""
    out = ShadowComparison(plans=len(plans))
    times = [s.t_s for s in track]
    matched: list[tuple[dict[str, Any], ShadowSample]] = []
    for plan in plans:
        boat = _nearest(track, times, float(plan["t_s"]))
        heading, speed = plan.get("heading_deg"), plan.get("speed_mps")
        if boat is None or not isinstance(heading, int | float) or \
                not isinstance(speed, int | float) or plan.get("status") != "ok":
            continue
        service = enu_to_compass_deg(float(heading))
        sample = ShadowSample(float(plan["t_s"]), round(service, 2), round(boat.heading_deg, 2),
                              round(wrap_deg(service - boat.heading_deg), 2), float(speed),
                              round(boat.speed_mps, 3), round(float(speed) - boat.speed_mps, 3))
        out.samples.append(sample)
        matched.append((plan, sample))
    out.turns = _turn_aways(matched, track, divergence_deg)
    return out


def _nearest(track: Sequence[BoatSample], times: Sequence[float], t_s: float
             ) -> BoatSample | None:
    i = bisect.bisect_left(times, t_s)
    best = min((track[j] for j in (i - 1, i) if 0 <= j < len(track)),
               key=lambda s: abs(s.t_s - t_s), default=None)
    return best if best is not None and abs(best.t_s - t_s) <= MAX_MATCH_S else None


def _turn_aways(matched: Sequence[tuple[dict[str, Any], ShadowSample]],
                track: Sequence[BoatSample], divergence_deg: float) -> list[TurnAway]:
    first_active: dict[str, tuple[float, float]] = {}
    service_turn: dict[str, float] = {}
    for plan, sample in matched:
        for enc in plan.get("encounters") or []:
            if not isinstance(enc, dict) or not enc.get("active"):
                continue
            cid = str(enc.get("id"))
            first_active.setdefault(cid, (sample.t_s, sample.boat_heading_deg))
            if cid not in service_turn and abs(sample.heading_diff_deg) >= divergence_deg:
                service_turn[cid] = sample.t_s
    turns = []
    for cid, (t0, boat_heading0) in first_active.items():
        boat_turn = next((s.t_s for s in track if s.t_s >= t0 and
                          abs(wrap_deg(s.heading_deg - boat_heading0)) >= divergence_deg), None)
        turns.append(TurnAway(cid, t0, service_turn.get(cid), boat_turn))
    return turns


def shadow_report(tlog: str | Path, events: str | Path,
                  divergence_deg: float = DIVERGENCE_DEG) -> dict[str, Any]:
    """The `shadow` section of `analyze`'s summary.json for a tlog and its event log."""
    track, sent = read_tlog(tlog)
    result = compare(plans_from_events(events), track, divergence_deg)
    result.sent = sent
    return result.summary()


def shadow_line(report: dict[str, Any]) -> str:
    """One line for `analyze`'s console summary."""
    heading = report["heading_diff_deg"]
    leads = [t["lead_s"] for t in report["turn_aways"] if t["lead_s"] is not None]
    lead = f", would have turned away {max(leads):.1f} s sooner at most" if leads else ""
    if heading["median"] is None:
        return f"shadow: {report['plans']} plans, none matched to the boat's track"
    return (f"shadow: {report['compared']} of {report['plans']} plans compared; heading "
            f"difference median {heading['median']:.1f} deg, p95 {heading['p95']:.1f} deg, "
            f"{report['time_diverged_s']:.0f} s beyond {DIVERGENCE_DEG:g} deg{lead}")
