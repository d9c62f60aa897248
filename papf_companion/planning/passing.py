"""How a velocity would pass the vessels: the judgement under the seamanship layer.

For a velocity of ours (a candidate action), each vessel's CPA margin on constant velocities
from now (shadowing: the range), where we would cross a crossing vessel's track (never ahead
of its bow), and the port turns the rules forbid; and the candidate actions in the fixed
order of preference (course first, then slower, then stopped). `seamanship.py` chooses among
them. Pure: no I/O, no clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from papf_companion.planning.angles import wrap_pi
from papf_companion.planning.traffic import SeamanshipParams, TrafficContact

ABAFT_BEAM_RAD = math.radians(112.5)
STARBOARD, PORT = -1, 1


@dataclass(frozen=True)
class Candidate:
    side: int  # STARBOARD, PORT or 0 (the base course)
    alteration_rad: float
    speed_mps: float


def cpa_tcpa_rel(px: float, py: float, vx: float, vy: float) -> tuple[float, float, float]:
    """(CPA, TCPA, |v|) of a relative position and velocity; TCPA inf without motion."""
    v2 = vx * vx + vy * vy
    if v2 < 1e-12:
        return math.hypot(px, py), math.inf, 0.0
    t = -(px * vx + py * vy) / v2
    return math.hypot(px + vx * t, py + vy * t), t, math.sqrt(v2)


def cpa_margin_m(c: TrafficContact, x: float, y: float, ux: float, uy: float, required_m: float,
                 p: SeamanshipParams) -> float:
    """How far the closest approach stays outside `required_m` (inf: no approach ahead)."""
    px, py = c.x_m - x, c.y_m - y
    cpa, tcpa, rel = cpa_tcpa_rel(px, py, c.vx_mps - ux, c.vy_mps - uy)
    if rel < p.shadow_rel_speed_mps:  # shadowing: the range is what we will have
        return math.hypot(px, py) - required_m
    if tcpa <= 0.0 or tcpa > p.horizon_s:
        return math.inf
    return cpa - required_m


def track_crossing_m(c: TrafficContact, x: float, y: float, ux: float, uy: float,
                     p: SeamanshipParams) -> float | None:
    """How far the vessel has gone past the point where we cross its track on velocity u,
    along its track (> 0: we cross astern of it, < 0: ahead of its bow), or None when we do
    not cross it within the horizon (parallel, moving away, or a vessel without a course)."""
    speed = c.speed_mps
    if speed < p.slow_contact_mps:
        return None
    tx, ty = c.vx_mps / speed, c.vy_mps / speed
    dx, dy = x - c.x_m, y - c.y_m
    side = -ty * dx + tx * dy  # our offset across its track
    rate = -ty * ux + tx * uy  # how fast that offset changes (its own motion is along it)
    if abs(rate) < 1e-9 or side * rate >= 0.0:
        return None
    t = -side / rate
    if t > p.horizon_s:
        return None
    return tx * (c.vx_mps - ux) * t + ty * (c.vy_mps - uy) * t - (tx * dx + ty * dy)


def required_cpa_m(c: TrafficContact, trigger: bool, p: SeamanshipParams) -> float:
    return c.half_diagonal_m + (p.cpa_clear_m if trigger else p.safety_margin_m)


def bearing_of(c: TrafficContact, x: float, y: float, heading: float) -> float:
    return wrap_pi(math.atan2(c.y_m - y, c.x_m - x) - heading)


def port_forbidden(c: TrafficContact, x: float, y: float, heading: float) -> bool:
    """A turn to port would break the rules for this vessel (one we have an encounter with)."""
    if c.situation == "safe":
        return False
    brg = bearing_of(c, x, y, heading)
    if c.situation != "overtaking" and -ABAFT_BEAM_RAD < brg < 0.0:
        return True  # forward of the beam on our starboard side (rules 15, 16)
    return c.role == "stand_on" and brg > 0.0  # rule 17(c), acting alone


def candidates(side: int, both: bool, p: SeamanshipParams, cruise: float,
               v_min: float) -> list[Candidate]:
    """The actions in order of preference: course first, then slower, then stopped."""
    steps = max(0, round((p.max_alteration_rad - p.min_alteration_rad)
                         / p.alteration_step_rad))
    alts = [p.min_alteration_rad + i * p.alteration_step_rad for i in range(steps + 1)]
    sides = [side, -side] if both else [side]
    out: list[Candidate] = []
    for s in sides:
        for a in alts:
            out += [Candidate(s, a, cruise), Candidate(s, a, v_min)]
    out += [Candidate(0, 0.0, v_min), Candidate(0, 0.0, 0.5 * v_min)]
    for s in sides:
        for a in alts:
            out.append(Candidate(s, a, 0.5 * v_min))
    # Before stopping dead: turn away further, up to the reciprocal (run clear, not wait
    # in a crossing vessel's path).
    wide = [alts[-1] + (i + 1) * p.alteration_step_rad
            for i in range(max(0, round((math.pi - alts[-1]) / p.alteration_step_rad)))]
    for s in sides:
        for a in wide:
            out += [Candidate(s, a, cruise), Candidate(s, a, v_min)]
    out += [Candidate(0, 0.0, 0.0)]
    return out


def candidate_velocity(c: Candidate, base: float) -> tuple[float, float, float]:
    course = wrap_pi(base + c.side * c.alteration_rad)
    return course, c.speed_mps * math.cos(course), c.speed_mps * math.sin(course)


def trigger_margin_m(c: TrafficContact, x: float, y: float, ux: float, uy: float,
                     required_m: float, p: SeamanshipParams) -> float:
    """The margin to a vessel we act for: its CPA margin, and for a crossing vessel never
    across its bow (rule 15: avoid crossing ahead; the stand-on vessel acting alone too).
    Keeping pace with it (relative speed below twice `shadow_rel_speed_mps`: on nearly its
    course at nearly its speed) does not clear it: the range holds but the encounter never
    ends, since it never draws ahead for us to pass astern (the field reports' 300 s beside
    a ship), so that action counts as short by the range still to open."""
    px, py = c.x_m - x, c.y_m - y
    _, _, rel = cpa_tcpa_rel(px, py, c.vx_mps - ux, c.vy_mps - uy)
    if rel < 2.0 * p.shadow_rel_speed_mps:
        return math.hypot(px, py) - (required_m + p.resume_extra_m)
    margin = cpa_margin_m(c, x, y, ux, uy, required_m, p)
    if c.situation.startswith("crossing"):
        past = track_crossing_m(c, x, y, ux, uy, p)
        if past is not None and past < required_m:
            margin = min(margin, past - required_m)
    return margin


def worst_margin_m(contacts: tuple[TrafficContact, ...], triggers: set[str], x: float, y: float,
                   ux: float, uy: float, p: SeamanshipParams) -> float:
    worst = math.inf
    for c in contacts:
        if c.contact_id in triggers:
            m = trigger_margin_m(c, x, y, ux, uy, required_cpa_m(c, True, p), p)
        else:
            m = cpa_margin_m(c, x, y, ux, uy, required_cpa_m(c, False, p), p)
        worst = min(worst, m)
    return worst


