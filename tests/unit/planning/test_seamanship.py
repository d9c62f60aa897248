"""Seamanship in close quarters, in the kinematic seaway (tests/unit/planning/seaway.py).

Each situation of the field reports is rebuilt with the service's speeds (2 m/s) and a hull
that follows the commands with a 1.5-2 s lag, the planner fed as the service feeds it. Each
runs twice where it matters: with the paper's moving-obstacle prediction
(`MovingParams(seamanship=False)`), which shows the fault, and with the seamanship layer,
which must meet the targets: the goal reached, no vessel closer than the safety margin, at
most 5 heading reversals of more than 15 degrees.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from unit.planning.seaway import EAST, NORTH, SOUTH, WEST, Ship, reversals, sail

from papf_companion.planning import Goal, ObstacleSet, OwnShip, Status
from papf_companion.planning.moving_inputs import MovingParams
from papf_companion.planning.seamanship import (
    SeamanshipMemory,
    advise,
    clear_away,
    closing_vessels,
)
from papf_companion.planning.traffic import Traffic, TrafficContact

PAPER = MovingParams(seamanship=False)
SEAMANSHIP = MovingParams()
MARGIN_M = SEAMANSHIP.safety_margin_m
MAX_REVERSALS = 5


def random_field(seed: int) -> list[Ship]:
    """Three vessels, each on a collision course with our straight track (own 2 m/s north)."""
    rng = np.random.default_rng(seed)
    ships = []
    for i in range(3):
        t_s = rng.uniform(80, 300)
        course = rng.uniform(-math.pi, math.pi)
        speed = rng.uniform(1.0, 3.5)
        x0 = -speed * math.cos(course) * t_s + rng.uniform(-15, 15)
        y0 = 2.0 * t_s - speed * math.sin(course) * t_s
        ships.append(Ship(f"s{i}", x0, y0, course, speed, rng.uniform(10, 40),
                          rng.uniform(4, 10)))
    return ships


SEEDS = range(12)


@pytest.fixture(scope="module")
def fields_run() -> dict[str, list]:
    out: dict[str, list] = {"paper": [], "seamanship": []}
    for seed in SEEDS:
        for name, params in (("paper", PAPER), ("seamanship", SEAMANSHIP)):
            out[name].append(sail(OwnShip(0, 0, NORTH, 2.0), Goal(0, 800), random_field(seed),
                                  params, lag_s=2.0))
    return out


def test_random_three_ship_fields_meet_the_targets(fields_run: dict[str, list]) -> None:
    for seed, v in zip(SEEDS, fields_run["seamanship"], strict=True):
        assert v.reached, seed
        assert v.min_distance_m() >= MARGIN_M, seed
        assert reversals(v.heading_rad) <= MAX_REVERSALS, seed


def test_the_paper_prediction_chatters_in_the_same_fields(fields_run: dict[str, list]) -> None:
    """The fault the layer removes: the test above fails on the paper's moving prediction."""
    counts = [reversals(v.heading_rad) for v in fields_run["paper"]]
    assert max(counts) > MAX_REVERSALS
    sea = [reversals(v.heading_rad) for v in fields_run["seamanship"]]
    assert sum(sea) < sum(counts) / 2


def stand_on_not_kept_clear() -> tuple[OwnShip, Goal, list[Ship]]:
    """From the port beam at our speed on a collision course; it never gives way."""
    return OwnShip(0, 0, NORTH, 2.0), Goal(0, 700), [Ship("port", -300, 300, EAST, 2.0)]


def test_stand_on_vessel_acts_without_stalling_in_front_of_the_ship() -> None:
    own, goal, ships = stand_on_not_kept_clear()
    paper = sail(own, goal, ships, PAPER, lag_s=1.5)
    assert paper.status is Status.STALLED  # run alongside, then stopped in front of it
    own, goal, ships = stand_on_not_kept_clear()
    v = sail(own, goal, ships, SEAMANSHIP, lag_s=1.5)
    assert v.reached
    assert v.min_distance_m() >= MARGIN_M
    assert reversals(v.heading_rad) <= MAX_REVERSALS
    # Rule 17(c): no turn to port while the vessel is on our port side before it passed.
    closest = int(v.hull_distance_m["port"].argmin())
    heading_deg = np.degrees(v.heading_rad - NORTH)
    on_port = [k for k in range(closest) if v.bearing_rad("port", k) > 0.0]
    assert heading_deg[on_port].max() < 1.0


def test_shadowing_is_an_encounter_slow_and_pass_astern() -> None:
    """Alongside a vessel at the same course and speed, the goal across its track."""
    def setup() -> tuple[OwnShip, Goal, list[Ship]]:
        return OwnShip(0, 0, NORTH, 2.0), Goal(-400, 900), [Ship("beam", -33, 0, NORTH, 2.0,
                                                                  20, 6)]
    straight_m = math.hypot(400, 900)
    paper = sail(*setup(), PAPER, lag_s=1.5)
    v = sail(*setup(), SEAMANSHIP, lag_s=1.5)
    paper_path = float(np.sum(np.hypot(*np.diff(paper.xy_m, axis=0).T)))
    path = float(np.sum(np.hypot(*np.diff(v.xy_m, axis=0).T)))
    assert paper_path > 1.25 * straight_m  # ran alongside before it broke away
    assert v.reached
    assert path < 1.10 * straight_m
    assert v.speed_mps.min() < 1.0  # it slowed to let the vessel draw ahead
    assert v.min_distance_m() >= MARGIN_M
    # We crossed its track astern of it: when our x passed the vessel's, it was ahead.
    k = int(np.flatnonzero(v.xy_m[:, 0] < v.ship_xy_m["beam"][: len(v.xy_m), 0])[0])
    assert v.ship_xy_m["beam"][k, 1] > v.xy_m[k, 1] + MARGIN_M


def test_head_on_action_is_early_and_substantial() -> None:
    own, goal = OwnShip(0, 0, NORTH, 2.0), Goal(0, 900)
    paper = sail(own, goal, [Ship("h", 0, 800, SOUTH, 3.0)], PAPER, lag_s=1.5)
    v = sail(own, goal, [Ship("h", 0, 800, SOUTH, 3.0)], SEAMANSHIP, lag_s=1.5)

    def first_alteration_range_m(run) -> float:  # type: ignore[no-untyped-def]
        k = int(np.flatnonzero(np.abs(np.degrees(run.heading_rad - NORTH)) > 5.0)[0])
        return float(np.hypot(*(run.ship_xy_m["h"][k] - run.xy_m[k])))

    assert first_alteration_range_m(v) > 600.0  # TCPA over 120 s at 5 m/s closing
    assert first_alteration_range_m(v) > first_alteration_range_m(paper) + 150.0
    alteration_deg = np.degrees(v.heading_rad - NORTH)
    assert alteration_deg.min() <= -25.0  # substantial, to starboard
    # Back to port only once it is well out on our port side (past 45 deg on the bow).
    ahead = [k for k in range(int(v.hull_distance_m["h"].argmin()))
             if abs(v.bearing_rad("h", k)) < math.radians(45.0)]
    assert alteration_deg[ahead].max() < 1.0
    assert v.min_distance_m() >= MARGIN_M and v.reached


def test_three_ship_crossing_two_slow_on_the_beam_one_from_the_starboard_bow() -> None:
    ships = [Ship("slow_a", -60, 120, EAST, 0.6, 30, 8), Ship("slow_b", 70, 150, WEST, 0.6, 30, 8),
             Ship("fast_bow", 250, 450, math.radians(200), 2.5, 40, 10)]
    v = sail(OwnShip(0, 0, NORTH, 2.0), Goal(0, 900), ships, SEAMANSHIP, lag_s=1.5)
    assert v.reached
    assert v.min_distance_m() >= MARGIN_M
    assert reversals(v.heading_rad) <= MAX_REVERSALS


# --- the decision itself ------------------------------------------------------------------------
def contact(cid: str, x: float, y: float, vx: float, vy: float, **kw: object) -> TrafficContact:
    return TrafficContact(cid, x, y, vx, vy, 6.3, **kw)  # type: ignore[arg-type]


def test_give_way_to_starboard_never_turns_port() -> None:
    # From the starboard bow, crossing: we give way, astern of it.
    c = contact("a", 300, 300, -2.0, 0.0, situation="crossing_give_way", role="give_way",
                pass_side="astern")
    advice, memory = advise(0, 0, NORTH, 2.0, (0, 800), Traffic((c,)), 2.0, 0.8, None)
    assert advice.action == "give_way"
    assert advice.alteration_rad <= -math.radians(30.0) or advice.speed_cap_mps < 2.0
    assert advice.alteration_rad <= 0.0
    assert memory.engaged == ("a",)


def test_speed_when_vessels_close_from_both_sides() -> None:
    """Two give-way vessels forward of both beams: no turn clears both, so slow down."""
    a = contact("a", 120, 120, -2.0, 0.0, situation="crossing_give_way", role="give_way",
                pass_side="astern")
    b = contact("b", -120, 120, 2.0, 0.0, situation="crossing_stand_on", role="stand_on",
                pass_side="port", imminent=True)
    advice, _ = advise(0, 0, NORTH, 2.0, (0, 800), Traffic((a, b)), 2.0, 0.8, None)
    assert advice.action == "give_way"
    assert advice.speed_cap_mps is not None and advice.speed_cap_mps < 2.0


def test_the_action_is_held_not_eased_step_by_step() -> None:
    c = contact("a", 300, 300, -2.0, 0.0, situation="crossing_give_way", role="give_way",
                pass_side="astern")
    first, memory = advise(0, 0, NORTH, 2.0, (0, 800), Traffic((c,)), 2.0, 0.8, None)
    again, _ = advise(0, 2, NORTH, 2.0, (0, 800), Traffic((c,)), 2.0, 0.8, memory)
    assert again.alteration_rad == first.alteration_rad
    assert again.speed_cap_mps == first.speed_cap_mps


def test_no_traffic_no_advice() -> None:
    advice, memory = advise(0, 0, NORTH, 2.0, (0, 800), Traffic(()), 2.0, 0.8, None)
    assert advice.action == "" and memory == SeamanshipMemory()


def test_clear_away_before_holding() -> None:
    """A vessel bearing down on a boat about to stop: the caller must not hold yet."""
    closing = contact("bow", 0, 120, 0.0, -3.0, situation="head_on", role="give_way",
                      pass_side="port")
    traffic = Traffic((closing,))
    assert closing_vessels(0, 0, NORTH, 0.0, traffic) == ("bow",)
    action = clear_away(0, 0, NORTH, 0.0, traffic, 2.0, 0.8)
    assert action is not None and action.contacts == ("bow",)
    assert action.speed_mps > 0.0  # keeps moving, out of its way
    assert "bow" in action.reason
    # Once it is past and opening, holding is safe.
    past = contact("bow", 0, -120, 0.0, -3.0)
    assert clear_away(0, 0, NORTH, 0.0, Traffic((past,)), 2.0, 0.8) is None


def test_huge_slow_hulls_leave_a_way_through() -> None:
    """Issue field: eight hulls up to 512 x 44 m within 600 m, slow or not moving."""
    rng = np.random.default_rng(7)
    ships: list[Ship] = []
    while len(ships) < 8:
        x, y = rng.uniform(-350, 350), rng.uniform(150, 700)
        length = float(rng.choice([512, 400, 300, 250, 180, 120]))
        if all(math.hypot(x - s.x_m, y - s.y_m) > (length + s.length_m) / 2 + 40 for s in ships):
            ships.append(Ship(f"h{len(ships)}", x, y, rng.uniform(-math.pi, math.pi),
                              float(rng.choice([0.0, 0.1, 0.3])), length, min(44.0, length / 7)))
    paper = sail(OwnShip(0, 0, NORTH, 2.0), Goal(0, 1500), [Ship(**vars(s)) for s in ships],
                 PAPER, max_steps=6000)
    v = sail(OwnShip(0, 0, NORTH, 2.0), Goal(0, 1500), ships, SEAMANSHIP, max_steps=6000)
    assert v.reached or (v.status is Status.STALLED and "no way through" in v.reasons[-1])
    assert v.min_distance_m() >= MARGIN_M
    assert paper.status is Status.STALLED or v.reached


def test_a_closed_field_is_reported_by_name() -> None:
    """A wall of stopped hulls across the way: the stall names them."""
    ships = [Ship(f"w{i}", -600 + 200 * i, 400, EAST, 0.0, 220, 40) for i in range(7)]
    v = sail(OwnShip(0, 0, NORTH, 2.0), Goal(0, 900), ships, SEAMANSHIP, max_steps=3000)
    assert v.status is Status.STALLED
    assert "no way through" in v.reasons[-1] and "vessel w3" in v.reasons[-1]


@pytest.mark.parametrize("course", [WEST])
def test_seamanship_off_is_the_paper_prediction(course: float) -> None:
    """Switching it off gives the planner the predicted footprints exactly as before."""
    from papf_companion.planning.moving import moving_obstacles
    from papf_companion.planning.moving_inputs import MovingContact

    c = MovingContact("x", 150.0, 100.0, 3.0 * math.cos(course), 3.0 * math.sin(course), 12, 4)
    own = OwnShip(0.0, 0.0, NORTH, 2.0)
    off, _ = moving_obstacles(own, (0.0, 2.0), [c], PAPER, None)
    on, _ = moving_obstacles(own, (0.0, 2.0), [c], SEAMANSHIP, None)
    assert off.traffic is not None and not off.traffic.params.enabled
    assert len(off.predicted) == 1
    assert on.traffic is not None and len(on.predicted) == 0  # a moving vessel: the layer acts


def test_standing_on_near_an_island_keeps_the_passage_it_was_making() -> None:
    """A ship from port that becomes a risk (TCPA inside the 300 s horizon) while an island
    ahead is deflecting us to starboard: standing on keeps the course and speed of the passage,
    i.e. what the boat does with no ship at all, with the island's field acting as before. Held
    on our heading of that moment, the island's deflection was counted twice: 4-6 deg more to
    starboard for the whole time we stood on."""
    island = ObstacleSet([shapely.Point(-16.6, 162.3).buffer(21.6)], ["island"])

    def voyage(ships: list[Ship]):
        return sail(OwnShip(0, 0, NORTH, 2.0), Goal(0, 1000), ships, SEAMANSHIP,
                    static=island, lag_s=1.5, max_steps=3000)

    passage = voyage([])
    v = voyage([Ship("port", -510.0, 680.0, EAST, 1.5)])
    assert v.reached and v.min_distance_m() >= MARGIN_M
    stood = [k for k, r in enumerate(v.reasons) if r.startswith("standing on for port")]
    assert len(stood) > 500 and stood[0] > 300  # from 76 s on, beside the island
    worst_deg = 0.0
    for k in stood:
        j = int(((passage.xy_m - v.xy_m[k]) ** 2).sum(axis=1).argmin())
        off = math.degrees(math.remainder(v.heading_rad[k] - passage.heading_rad[j], 2 * math.pi))
        worst_deg = max(worst_deg, abs(off))
    assert worst_deg < 2.0, f"{worst_deg:.1f} deg off the passage while standing on"
