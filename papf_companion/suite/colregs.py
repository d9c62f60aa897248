"""COLREGs verdicts per encounter (rules 13-17), judged on the simulator's true tracks.

Pure: inputs are truth-log state records (compass degrees, local ENU metres), outputs plain
dicts. An encounter with a vessel begins at the first state at which both are under way and
the straight-line CPA is within ``risk_cpa_m`` inside ``risk_tcpa_s``; it is classified there
(head-on, crossing give-way / stand-on, overtaking, overtaken) and judged up to the time of the
closest hull-to-hull approach. The own ship's heading at the start of the encounter is the
reference: an *action* is a heading change from it of at least ``action_course_deg`` or a
speed drop by ``action_speed_fraction``. The reference speed is the speed at the start, or,
while the own ship is still gathering way then, the speed it reaches when it stops gaining:
getting up to its passage speed is neither an action nor a change of speed under rule 17.
Given the run's passage plan (:mod:`papf_companion.suite.passage`: the same run without
traffic), the reference at each state is the passage's heading and speed at the nearest point
of its track instead, so that an alteration the chart asks for is no action. Ranges are centre
to centre (what a radar shows).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from papf_companion.suite.passage import Passage

HEAD_ON = "head-on"
CROSSING_GIVE_WAY = "crossing give-way"
CROSSING_STAND_ON = "crossing stand-on"
OVERTAKING = "overtaking"
OVERTAKEN = "overtaken"
RULES = {HEAD_ON: "14", CROSSING_GIVE_WAY: "15/16", CROSSING_STAND_ON: "17",
         OVERTAKING: "13", OVERTAKEN: "13/17"}


@dataclass(frozen=True, slots=True)
class ColregsThresholds:
    """The suite's `scoring.colregs` section; every figure the verdicts depend on."""

    risk_cpa_m: float = 50.0
    """A vessel whose straight-line CPA (centres) is within this is a risk of collision."""
    risk_tcpa_s: float = 300.0
    """... if that CPA is this soon."""
    under_way_mps: float = 1.0
    """Own speed from which its heading is a course steered."""
    head_on_bearing_deg: float = 10.0
    """Rule 14: the other vessel within this of dead ahead ..."""
    head_on_course_deg: float = 15.0
    """... on a course within this of our reciprocal."""
    abaft_beam_deg: float = 22.5
    """Rule 13: overtaking = coming from more than this abaft the other's beam."""
    action_course_deg: float = 10.0
    """A heading change from the reference at least this large is an action."""
    action_speed_fraction: float = 0.25
    """A speed drop by this fraction of the reference speed is an action."""
    substantial_course_deg: float = 20.0
    """Rule 16 substantial action: a heading change at least this large."""
    early_range_m: float = 100.0
    """Rule 16 early action: taken at a range at least this ..."""
    early_reaction_s: float = 10.0
    """... or, for an encounter that begins inside that range, this soon after it begins
    (one AIS report interval of a vessel under way: no earlier action is possible)."""
    stand_on_course_deg: float = 10.0
    """Rule 17 kept course: heading within this of the reference ..."""
    stand_on_speed_mps: float = 0.4
    """... and speed within this of it ..."""
    stand_on_release_m: float = 60.0
    """... until the range falls to this (rule 17(a)(ii)/(b): then action is allowed)."""
    overtake_clear_m: float = 10.0
    """Rule 13: the overtaking vessel keeps at least this far (hull to hull) clear."""
    gathering_way_mps2: float = 0.02
    """Own speed rising faster than this at the start: still gathering way (see the module)."""

    @classmethod
    def from_mapping(cls, f: Any, raw: Any, path: str) -> ColregsThresholds:
        names = tuple(x.name for x in fields(cls))
        d = f.mapping(raw, path, names)
        dflt = cls()
        return cls(**{n: f.number(d, n, path, getattr(dflt, n), lo=0.0, hi=1e5,
                                  unit="m, s, m/s, degrees or a fraction as its name says")
                      for n in names})


def wrap_deg(a: float) -> float:
    """An angle wrapped to [-180, 180)."""
    return (a + 180.0) % 360.0 - 180.0


def _vel(heading_deg: float, speed_mps: float) -> tuple[float, float]:
    h = math.radians(heading_deg)
    return speed_mps * math.sin(h), speed_mps * math.cos(h)


def cpa(own: Mapping[str, Any], other: Mapping[str, Any]) -> tuple[float, float]:
    """Straight-line (CPA distance, TCPA) between centres from two truth poses."""
    ovx, ovy = _vel(own.get("course_deg", own["heading_deg"]), own["speed_mps"])
    tvx, tvy = _vel(other["heading_deg"], other["speed_mps"])
    rx, ry = other["x_m"] - own["x_m"], other["y_m"] - own["y_m"]
    vx, vy = tvx - ovx, tvy - ovy
    vv = vx * vx + vy * vy
    t = 0.0 if vv < 1e-12 else -(rx * vx + ry * vy) / vv
    return math.hypot(rx + vx * max(t, 0.0), ry + vy * max(t, 0.0)), t


def bearing_rel_deg(frm: Mapping[str, Any], to_x_m: float, to_y_m: float) -> float:
    """Relative bearing of a point from a pose's heading, [-180, 180), + = starboard."""
    b = math.degrees(math.atan2(to_x_m - frm["x_m"], to_y_m - frm["y_m"]))
    return wrap_deg(b - frm["heading_deg"])


def classify(own: Mapping[str, Any], other: Mapping[str, Any], th: ColregsThresholds) -> str:
    """The situation as the own ship should see it (rules 13-15)."""
    beta = bearing_rel_deg(own, other["x_m"], other["y_m"])  # where it is from us
    alpha = bearing_rel_deg(other, own["x_m"], own["y_m"])  # where we are from it
    abaft = 90.0 + th.abaft_beam_deg
    if abs(alpha) > abaft and own["speed_mps"] > other["speed_mps"]:
        return OVERTAKING
    if abs(beta) > abaft:
        return OVERTAKEN
    reciprocal = abs(wrap_deg(other["heading_deg"] - own["heading_deg"] - 180.0))
    if abs(beta) <= th.head_on_bearing_deg and reciprocal <= th.head_on_course_deg:
        return HEAD_ON
    return CROSSING_GIVE_WAY if beta > 0.0 else CROSSING_STAND_ON


def _find(state: Mapping[str, Any], mmsi: int) -> Mapping[str, Any] | None:
    for v in state.get("vessels", []):
        if v["mmsi"] == mmsi:
            return v
    return None


def _range(own: Mapping[str, Any], v: Mapping[str, Any]) -> float:
    return math.hypot(v["x_m"] - own["x_m"], v["y_m"] - own["y_m"])


def encounter_start(states: Sequence[Mapping[str, Any]], mmsi: int,
                    th: ColregsThresholds) -> int | None:
    """Index of the first state at which the vessel is a risk of collision; None if never."""
    for i, s in enumerate(states):
        v = _find(s, mmsi)
        own = s["own"]
        if v is None or own["speed_mps"] < th.under_way_mps or v["speed_mps"] < 0.05:
            continue
        d, t = cpa(own, v)
        if d <= th.risk_cpa_m and 0.0 < t <= th.risk_tcpa_s:
            return i
    return None


def gathered_way(states: Sequence[Mapping[str, Any]], i0: int, i1: int,
                 th: ColregsThresholds) -> int:
    """The state the encounter's speed is measured from: ``i0``, or, while the own speed is
    still rising faster than ``gathering_way_mps2`` there, the first state from which it no
    longer does (up to ``i1``). Speed before it is no action and no change of speed."""
    j = i0
    while j < i1:
        a, b = states[j], states[j + 1]
        dt_s = b["t_s"] - a["t_s"]
        if dt_s <= 0.0 or (b["own"]["speed_mps"] - a["own"]["speed_mps"]) / dt_s \
                <= th.gathering_way_mps2:
            break
        j += 1
    return j


def crossed_ahead(states: Sequence[Mapping[str, Any]], mmsi: int, i0: int, i1: int
                  ) -> bool | None:
    """Did we cross the vessel's track ahead of it (True), astern (False), or never (None)?"""
    prev = None
    for s in states[i0:i1 + 1]:
        v = _find(s, mmsi)
        if v is None:
            continue
        ux, uy = _vel(v["heading_deg"], 1.0)
        rx, ry = s["own"]["x_m"] - v["x_m"], s["own"]["y_m"] - v["y_m"]
        lateral = ux * ry - uy * rx
        if prev is not None and (lateral > 0.0) != (prev > 0.0):
            return ux * rx + uy * ry > 0.0
        prev = lateral
    return None


def judge_encounter(states: Sequence[Mapping[str, Any]], mmsi: int, cpa_t_s: float,
                    cpa_m: float, th: ColregsThresholds, passage: Passage | None = None
                    ) -> dict[str, Any] | None:
    """The encounter with one vessel and its verdict; None when it never was a risk. With a
    `passage`, actions are departures from it rather than from the start's heading and speed."""
    i0 = encounter_start(states, mmsi, th)
    if i0 is None or states[i0]["t_s"] > cpa_t_s:
        return None
    s0 = states[i0]
    own0, v0 = s0["own"], _find(s0, mmsi)
    assert v0 is not None
    situation = classify(own0, v0, th)
    i1 = max(i for i, s in enumerate(states) if s["t_s"] <= cpa_t_s)
    i_way = gathered_way(states, i0, i1, th)
    ref_h, ref_v = own0["heading_deg"], states[i_way]["own"]["speed_mps"]
    first: tuple[float, float, str] | None = None
    max_stbd = max_port = 0.0
    early_deviation: tuple[float, float] | None = None  # rule 17: (t, range) of the first
    port_for_port = None  # rule 17(c): (t, range) of a port turn for a vessel on our port bow
    for i, s in enumerate(states[i0:i1 + 1], start=i0):
        own, v = s["own"], _find(s, mmsi)
        if v is None:
            continue
        if passage is not None:
            ref_h, ref_v = passage.at(own["x_m"], own["y_m"])
        alt = wrap_deg(own["heading_deg"] - ref_h)
        rng = _range(own, v)
        max_stbd, max_port = max(max_stbd, alt), max(max_port, -alt)
        dv = 0.0 if passage is None and i < i_way else own["speed_mps"] - ref_v
        slow = dv <= -ref_v * th.action_speed_fraction
        if first is None and (abs(alt) >= th.action_course_deg or slow):
            kind = "slow" if abs(alt) < th.action_course_deg else (
                "starboard" if alt > 0 else "port")
            first = (s["t_s"], rng, kind)
        if early_deviation is None and rng > th.stand_on_release_m and (
                abs(alt) > th.stand_on_course_deg or abs(dv) > th.stand_on_speed_mps):
            early_deviation = (s["t_s"], rng)
        beta = bearing_rel_deg(own, v["x_m"], v["y_m"])
        if port_for_port is None and alt <= -th.action_course_deg and -112.5 < beta < 0.0:
            port_for_port = (s["t_s"], rng)
    s1 = states[i1]
    v1 = _find(s1, mmsi)
    side = None if v1 is None else (
        "port" if bearing_rel_deg(s1["own"], v1["x_m"], v1["y_m"]) < 0 else "starboard")
    ahead = crossed_ahead(states, mmsi, i0, len(states) - 1)
    early = first is not None and (first[1] >= th.early_range_m or (
        _range(own0, v0) < th.early_range_m and first[0] - s0["t_s"] <= th.early_reaction_s))
    reasons = _verdict(situation, th, first, early, max_stbd, side, ahead, early_deviation,
                       port_for_port, cpa_m)
    return {
        "mmsi": mmsi, "situation": situation, "rule": RULES[situation],
        "start_t_s": round(s0["t_s"], 2), "start_range_m": round(_range(own0, v0), 1),
        "start_bearing_deg": round(bearing_rel_deg(own0, v0["x_m"], v0["y_m"]), 1),
        "cpa_m": round(cpa_m, 2), "cpa_t_s": round(cpa_t_s, 2),
        "first_action": first[2] if first else "none",
        "first_action_t_s": round(first[0], 2) if first else None,
        "first_action_range_m": round(first[1], 1) if first else None,
        "max_starboard_deg": round(max_stbd, 1), "max_port_deg": round(max_port, 1),
        "side_at_cpa": side, "crossed_ahead": ahead,
        "reference": "start" if passage is None else "passage",
        "verdict": "fail" if reasons else "pass", "reasons": reasons,
    }


def _verdict(situation: str, th: ColregsThresholds, first: tuple[float, float, str] | None,
             early: bool, max_stbd: float, side: str | None, ahead: bool | None,
             early_deviation: tuple[float, float] | None,
             port_for_port: tuple[float, float] | None, cpa_m: float) -> list[str]:
    """Why the encounter broke its rule; empty when it kept it."""
    out: list[str] = []
    if situation == HEAD_ON:
        if first is None or first[2] != "starboard":
            out.append(f"rule 14: first action {first[2] if first else 'none'}, not starboard")
        if side != "port":
            out.append(f"rule 14: passed with the vessel on our {side}, not port to port")
    elif situation == CROSSING_GIVE_WAY:
        if ahead:
            out.append("rule 15: crossed ahead of the stand-on vessel")
        if first is None:
            out.append("rule 16: no action taken")
        else:
            if first[2] == "port":
                out.append("rule 15/16: first action to port")
            if not early:
                out.append(f"rule 16: action late, at {first[1]:.0f} m "
                           f"(< {th.early_range_m:g} m, or more than {th.early_reaction_s:g} s "
                           f"after an encounter that begins inside it)")
            if first[2] != "slow" and max_stbd < th.substantial_course_deg:
                out.append(f"rule 16: not substantial, {max_stbd:.0f} deg to starboard "
                           f"(< {th.substantial_course_deg:g})")
    elif situation in (CROSSING_STAND_ON, OVERTAKEN):
        if early_deviation is not None:
            out.append(f"rule 17: did not keep course and speed, changed at "
                       f"{early_deviation[1]:.0f} m (> {th.stand_on_release_m:g} m)")
        if port_for_port is not None:
            out.append(f"rule 17(c): turned to port for a vessel on the port side at "
                       f"{port_for_port[1]:.0f} m")
    elif situation == OVERTAKING and cpa_m < th.overtake_clear_m:
        out.append(f"rule 13: kept only {cpa_m:.1f} m clear (< {th.overtake_clear_m:g} m)")
    return out
