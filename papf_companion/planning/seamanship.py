"""Seamanship in close quarters: give-way and stand-on manoeuvres as explicit (course, speed).

The potential field steers round shapes; it does not know that a ship will be somewhere else
in a minute, and its predictive term on a moving footprint feeds back on our own velocity
(the footprint moves with the TCPA, the bisector with it: heading chatter). This layer decides
the manoeuvre from the vessels' velocities instead, as a seaman does, and hands the planner
a course to steer (the attraction is turned onto it, so the chart's repulsion still acts) and
a speed to keep below:

* Give way (rules 8, 13-16): a vessel we must keep clear of whose CPA on the goal course is
  below its hull + `cpa_clear_m` within `action_tcpa_s` triggers an action. The action is the
  first (alteration, speed) in a fixed order, at least `min_alteration_rad` to the side the
  decision asks (starboard unless overtaking), that clears every vessel in sight (the vessels
  we stand on for as well), judged on constant velocities from now. Course first, then slower,
  then stopped: speed is an avoidance action when no heading within the limit opens the CPA,
  when the vessels ask for turns to both sides, or when we shadow one (near-zero relative
  speed inside the clear CPA, where the CPA says nothing). The chosen action is held while it
  clears and grows when it no longer does; it eases only when a milder one clears by
  `relax_margin_m` (one substantial action, no sequence of small ones, no chatter). The
  engagement ends when the goal course at cruise speed clears every trigger by
  `resume_extra_m` more, or passes astern of it by half that (a head-on vessel: once past).
* Never to port for a vessel forward of our beam on our starboard side (unless we overtake
  it), nor for a stand-on vessel on our port side when we act alone (rule 17(c)).
* Stand on (rule 17): with a stand-on encounter in force and no vessel to give way to, keep
  the course held when it began and the speed, until the closest approach is past or the
  collision becomes imminent (then the vessel is a trigger, port turns forbidden). Keeping
  pace beside a stand-on vessel whose track the goal course crosses, we act (it would never
  end otherwise).

`clear_away` is the same judgement for a caller about to hold: is a vessel closing, and what
(course, speed) keeps clear of it. Pure: no I/O, no clock; the state crosses steps in
`SeamanshipMemory`.

The per-vessel judgement of a velocity (CPA margins, track crossings, forbidden port turns)
and the candidate actions are in `passing.py`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from papf_companion.planning.colregs import HEAD_ON_SECTOR_RAD
from papf_companion.planning.passing import (
    ABAFT_BEAM_RAD,
    PORT,
    STARBOARD,
    Candidate,
    bearing_of,
    candidate_velocity,
    candidates,
    cpa_margin_m,
    cpa_tcpa_rel,
    port_forbidden,
    required_cpa_m,
    track_crossing_m,
    worst_margin_m,
)
from papf_companion.planning.traffic import SeamanshipParams, Traffic, TrafficContact


@dataclass(frozen=True)
class SeamanshipMemory:
    """The engagement in force: the vessels acted for, the base course and the action index."""

    engaged: tuple[str, ...] = ()
    base_course_enu_rad: float = 0.0
    level: int = 0
    acted: tuple[str, ...] = ()  # vessels given way to in this encounter: no stand-on after
    stand_on_courses: tuple[tuple[str, float], ...] = ()
    """(vessel, the goal course when it was first our stand-on vessel): the course we keep."""


@dataclass(frozen=True)
class Advice:
    """What the planner should do this step. `action` "" means: plan as usual."""

    action: str = ""  # "give_way" | "stand_on" | ""
    course_enu_rad: float | None = None
    speed_cap_mps: float | None = None
    hold_speed: bool = False
    contacts: tuple[str, ...] = ()
    reason: str = ""
    alteration_rad: float = 0.0  # the alteration from the base course (+ = port)


def _gives_way(c: TrafficContact) -> bool:
    return c.role == "give_way" or c.imminent


def _closing_from_starboard(c: TrafficContact, x: float, y: float, heading: float,
                            gx: float, gy: float, p: SeamanshipParams) -> bool:
    """A vessel forward of our starboard beam on a collision course with the goal course at
    cruise speed, whatever its held decision says: when we set off, our own velocity (near
    zero) hides the risk from the encounter classification, and a port turn for another
    vessel then would be a turn across this one's bow (rules 15, 16)."""
    if c.speed_mps < p.slow_contact_mps or c.situation == "overtaking":
        return False
    if not -ABAFT_BEAM_RAD < bearing_of(c, x, y, heading) < 0.0:
        return False
    cpa, tcpa, rel = cpa_tcpa_rel(c.x_m - x, c.y_m - y, c.vx_mps - gx, c.vy_mps - gy)
    return rel >= p.shadow_rel_speed_mps and 0.0 <= tcpa <= p.horizon_s and \
        cpa < required_cpa_m(c, True, p)


def _turn_sign(c: TrafficContact, x: float, y: float, heading: float,
               goal_course: float) -> int:
    """The side to alter to for a trigger. A vessel we overtake nearly dead ahead on the goal
    course is passed on our port side (alter to starboard) whatever side of our bow our yaw
    of the moment put it on (the held decision's side)."""
    if c.situation == "overtaking" and abs(bearing_of(c, x, y, goal_course)) <= \
            HEAD_ON_SECTOR_RAD:
        return STARBOARD
    if c.pass_side == "starboard":
        return PORT
    if c.pass_side in ("port", "astern"):
        return STARBOARD
    return STARBOARD if bearing_of(c, x, y, heading) >= 0.0 else PORT  # away from it


def _is_trigger(c: TrafficContact, x: float, y: float, gx: float, gy: float, engaged: bool,
                own_v: tuple[float, float], p: SeamanshipParams) -> bool:
    """Must we act for this vessel? A give-way vessel whose CPA on the goal course at cruise
    speed would be too close within `action_tcpa_s`, or any vessel we shadow now (near-zero
    relative speed inside the clear CPA). An engaged vessel stays a trigger until the goal
    course clears it by `resume_extra_m` more (and we no longer shadow it)."""
    if c.speed_mps < p.slow_contact_mps:
        return False  # charted like an island: the field steers round it
    required = required_cpa_m(c, True, p)
    px, py = c.x_m - x, c.y_m - y
    range_m = math.hypot(px, py)
    _, _, rel_now = cpa_tcpa_rel(px, py, c.vx_mps - own_v[0], c.vy_mps - own_v[1])
    if engaged:
        shadowing = rel_now < 2.0 * p.shadow_rel_speed_mps and range_m < required
        if shadowing:
            return True
        if c.situation == "head_on":  # rule 8(d): held until it is finally past
            _, tcpa_goal, _ = cpa_tcpa_rel(px, py, c.vx_mps - gx, c.vy_mps - gy)
            return 0.0 < tcpa_goal < math.inf and range_m > required - p.cpa_clear_m
        if cpa_margin_m(c, x, y, gx, gy, required + p.resume_extra_m, p) >= 0.0:
            return False  # the goal course clears it by the resume margin
        # ... or it passes at the clear CPA, astern of the vessel: resume and pass astern.
        past = track_crossing_m(c, x, y, gx, gy, p)
        astern = past is not None and past >= required and c.situation != "head_on"
        band = required + 0.5 * p.resume_extra_m  # half the resume margin: still a hysteresis
        return not (astern and cpa_margin_m(c, x, y, gx, gy, band, p) >= 0.0)
    if rel_now < p.shadow_rel_speed_mps and range_m < required:
        return True  # shadowing: the CPA says nothing, the range is what we will keep
    if (c.role == "stand_on" and rel_now < 2.0 * p.shadow_rel_speed_mps
            and range_m < required + p.resume_extra_m
            and cpa_margin_m(c, x, y, gx, gy, required, p) < 0.0):
        return True  # keeping pace beside a vessel whose track the goal course crosses: it
        # never draws clear, so standing on would never end (rule 17(a)(ii): we act)
    if not _gives_way(c):
        return False
    cpa, tcpa, rel = cpa_tcpa_rel(px, py, c.vx_mps - gx, c.vy_mps - gy)
    if rel < p.shadow_rel_speed_mps:
        return range_m < required
    return 0.0 <= tcpa <= p.action_tcpa_s and cpa < required


def advise(x_m: float, y_m: float, heading_enu_rad: float, speed_mps: float,
           goal_xy_m: tuple[float, float], traffic: Traffic, cruise_speed_mps: float,
           min_speed_mps: float, memory: SeamanshipMemory | None
           ) -> tuple[Advice, SeamanshipMemory]:
    """The manoeuvre for this step (see the module docstring) and the state to carry on."""
    p = traffic.params
    memory = memory or SeamanshipMemory()
    if not p.enabled or not traffic.contacts:
        return Advice(), SeamanshipMemory()
    goal_course = math.atan2(goal_xy_m[1] - y_m, goal_xy_m[0] - x_m)
    known = dict(memory.stand_on_courses)
    courses = tuple(sorted((c.contact_id, known.get(c.contact_id, goal_course))
                           for c in traffic.contacts if c.role == "stand_on"))
    gx, gy = cruise_speed_mps * math.cos(goal_course), cruise_speed_mps * math.sin(goal_course)
    own_v = (speed_mps * math.cos(heading_enu_rad), speed_mps * math.sin(heading_enu_rad))
    held = set(memory.engaged)
    triggers = [c for c in traffic.contacts
                if _is_trigger(c, x_m, y_m, gx, gy, c.contact_id in held, own_v, p)]
    present = {c.contact_id for c in traffic.contacts}
    acted = tuple(i for i in memory.acted if i in present)
    if not triggers:
        advice = _stand_on(x_m, y_m, heading_enu_rad, speed_mps, traffic, set(acted),
                           (gx, gy), dict(courses))
        return advice, SeamanshipMemory(acted=acted, stand_on_courses=courses)

    ids = {c.contact_id for c in triggers}
    fresh = not (held & ids)
    base = goal_course if fresh else memory.base_course_enu_rad
    signs = [_turn_sign(c, x_m, y_m, heading_enu_rad, goal_course) for c in triggers]
    side = STARBOARD if STARBOARD in signs else PORT
    port_ok = not any(port_forbidden(c, x_m, y_m, heading_enu_rad)
                      or _closing_from_starboard(c, x_m, y_m, heading_enu_rad, gx, gy, p)
                      for c in traffic.contacts)
    if side == PORT and not port_ok:
        side = STARBOARD
    both = port_ok and len(set(signs)) > 1
    options = candidates(side, both, p, cruise_speed_mps, min_speed_mps)
    margins = []
    for cand in options:
        _, ux, uy = candidate_velocity(cand, base)
        margins.append(worst_margin_m(traffic.contacts, ids, x_m, y_m, ux, uy, p))
    index, cleared = _choose(margins, None if fresh else min(memory.level, len(options) - 1),
                             p.relax_margin_m)
    chosen = index if cleared else None
    cand = options[index]
    course, _, _ = candidate_velocity(cand, base)
    names = ", ".join(sorted(ids))
    side_word = {STARBOARD: "starboard", PORT: "port", 0: "the course"}[cand.side]
    verdict = "clears" if chosen is not None else "best available, does not clear"
    reason = (f"giving way to {names}: {math.degrees(cand.alteration_rad):.0f} deg to "
              f"{side_word} at {cand.speed_mps:.1f} m/s ({verdict})")
    advice = Advice("give_way", course, cand.speed_mps, False, tuple(sorted(ids)), reason,
                    cand.side * cand.alteration_rad)
    acted = tuple(sorted(set(acted) | ids))
    return advice, SeamanshipMemory(tuple(sorted(ids)), base, index, acted, courses)


def _choose(margins: list[float], held: int | None, relax_m: float) -> tuple[int, bool]:
    """(index, clears) of the action: the first that clears; while one is held, it is kept
    as long as it clears, unless a milder one clears by `relax_m` (hysteresis: the action
    eases only when it clearly can, so it does not swing from cycle to cycle)."""
    feasible = [i for i, m in enumerate(margins) if m >= 0.0]
    if held is not None:
        for i in range(held):
            if margins[i] >= relax_m:
                return i, True
        if margins[held] >= 0.0:
            return held, True
        later = [i for i in feasible if i > held]
        if later:
            return later[0], True
    if feasible:
        return feasible[0], True
    return max(range(len(margins)), key=lambda i: (margins[i], -i)), False


def _stand_on(x: float, y: float, heading: float, speed: float, traffic: Traffic,
              acted: set[str], goal_v: tuple[float, float], kept: dict[str, float]
              ) -> Advice:
    """Rule 17(a): keep course and speed while a vessel that must give way to us approaches
    (not one we have already manoeuvred for: that encounter is ours to finish).

    The course kept (`kept`) is the attraction's: the goal course when the vessel first
    became ours to stand on for, with the chart's field acting on it as before, so the boat
    keeps to the passage it was making. (Holding our heading of that moment instead counted
    the field's deflection twice, the heading already has it and the field adds it again:
    near an island that turned a boat standing on 10 deg off its passage.)"""
    p = traffic.params
    own_vx, own_vy = speed * math.cos(heading), speed * math.sin(heading)
    for c in traffic.contacts:
        if (c.role != "stand_on" or c.imminent or c.speed_mps < p.slow_contact_mps
                or c.contact_id in acted):
            continue
        cpa, tcpa, rel = cpa_tcpa_rel(c.x_m - x, c.y_m - y, c.vx_mps - own_vx,
                                   c.vy_mps - own_vy)
        if rel < p.shadow_rel_speed_mps or not 0.0 <= tcpa <= p.horizon_s:
            continue
        required = required_cpa_m(c, True, p)
        if cpa >= required and cpa_margin_m(c, x, y, goal_v[0], goal_v[1], required, p) >= 0.0:
            continue  # clear on our course and on the goal's: no risk of collision (rule 17
            # applies only with one), so the goal course is free to take
        course = kept.get(c.contact_id, math.atan2(goal_v[1], goal_v[0]))
        return Advice("stand_on", course, None, True, (c.contact_id,),
                      f"standing on for {c.contact_id}: course and speed kept")
    return Advice()


@dataclass(frozen=True)
class ClearAway:
    """A manoeuvre that keeps clear of closing vessels, for a caller that is about to hold."""

    course_enu_rad: float
    speed_mps: float
    contacts: tuple[str, ...]
    reason: str


def closing_vessels(x_m: float, y_m: float, heading_enu_rad: float, speed_mps: float,
                    traffic: Traffic) -> tuple[str, ...]:
    """The vessels that would come within their hull + clear CPA of us if we stopped or held
    our course and speed (the two things a holding boat does): ids sorted."""
    p = traffic.params
    vx, vy = speed_mps * math.cos(heading_enu_rad), speed_mps * math.sin(heading_enu_rad)
    out = []
    for c in traffic.contacts:
        need = required_cpa_m(c, True, p)
        worst = min(cpa_margin_m(c, x_m, y_m, 0.0, 0.0, need, p),
                    cpa_margin_m(c, x_m, y_m, vx, vy, need, p))
        moving_or_near = (c.speed_mps >= p.slow_contact_mps
                          or math.hypot(c.x_m - x_m, c.y_m - y_m) < need)
        if worst < 0.0 and moving_or_near:
            out.append(c.contact_id)
    return tuple(sorted(out))


def clear_away(x_m: float, y_m: float, heading_enu_rad: float, speed_mps: float,
               traffic: Traffic, cruise_speed_mps: float, min_speed_mps: float,
               base_course_enu_rad: float | None = None,
               exclude: Callable[[float, float], bool] | None = None) -> ClearAway | None:
    """None when no vessel is closing (holding is safe); else the (course, speed) with the
    largest worst-case margin to every vessel, port turns excluded where the rules forbid
    them, preferring to keep moving. Judged on constant velocities from now.

    The alterations are taken from `base_course_enu_rad` (default: the heading; a caller
    asking every cycle passes the course it started from, so the turn does not run on), and
    `exclude(course, speed)` drops the ones a caller knows are blocked (the chart)."""
    closing = closing_vessels(x_m, y_m, heading_enu_rad, speed_mps, traffic)
    if not closing:
        return None
    p = traffic.params
    port_ok = not any(port_forbidden(c, x_m, y_m, heading_enu_rad) for c in traffic.contacts)
    options = candidates(STARBOARD, port_ok, p, cruise_speed_mps, min_speed_mps)
    options = [Candidate(0, 0.0, cruise_speed_mps), *options]
    base = heading_enu_rad if base_course_enu_rad is None else base_course_enu_rad
    best, best_margin = Candidate(0, 0.0, 0.0), -math.inf
    for cand in options:
        course, ux, uy = candidate_velocity(cand, base)
        if exclude is not None and cand.speed_mps > 0.0 and exclude(course, cand.speed_mps):
            continue
        worst = worst_margin_m(traffic.contacts, set(closing), x_m, y_m, ux, uy, p)
        if worst > best_margin + 1e-9:
            best, best_margin = cand, worst
    course, _, _ = candidate_velocity(best, base)
    names = ", ".join(closing)
    return ClearAway(course, best.speed_mps, closing,
                     f"keeping clear of closing vessel(s) {names} before holding")
