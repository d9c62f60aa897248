"""Closed-loop encounters: the planner steering a unicycle among constant-velocity vessels.

The own ship follows the planner's heading and speed exactly (as in `kinematic.py`: dt 0.2 s,
20 deg/s turn limit, speed from the velocity adjustment); each contact is a 12 x 4 m hull on a
scripted course. Distances are measured here, hull to own-ship position, independently of the
footprints the code under test builds. Also: the planner's handling of the moving sets, and
the regression check that without them it is the static planner (to rounding).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest
import shapely
from shapely import affinity

from papf_companion.planning import (
    Goal,
    ObstacleSet,
    OwnShip,
    PlannerInputs,
    PlannerMemory,
    PlannerParams,
    Status,
    plan,
)
from papf_companion.planning.angles import wrap_pi
from papf_companion.planning.colregs import PassSide, Role, Situation
from papf_companion.planning.encounters import EncounterMemory
from papf_companion.planning.moving import moving_obstacles
from papf_companion.planning.moving_inputs import MovingContact, MovingParams
from papf_companion.reproduction.experiments import load_experiments
from papf_companion.reproduction.kinematic import run_kinematic

L_M, B_M = 12.0, 4.0
PARAMS = PlannerParams()
MOVING = MovingParams()
MARGIN_M = MOVING.safety_margin_m
DT_S = PARAMS.dt_s
NO_STATIC = ObstacleSet([])


@dataclass
class Vessel:
    """A scripted contact: constant course and speed, optionally one turn at a fixed rate."""

    cid: str
    x_m: float
    y_m: float
    course_rad: float
    speed_mps: float
    turn_at_s: float = math.inf
    new_course_rad: float = 0.0
    turn_rate_radps: float = math.radians(3.0)

    def step(self, t_s: float) -> None:
        if t_s >= self.turn_at_s:
            error = wrap_pi(self.new_course_rad - self.course_rad)
            limit = self.turn_rate_radps * DT_S
            self.course_rad += max(-limit, min(limit, error))
        self.x_m += self.speed_mps * math.cos(self.course_rad) * DT_S
        self.y_m += self.speed_mps * math.sin(self.course_rad) * DT_S

    def track(self) -> MovingContact:
        vx = self.speed_mps * math.cos(self.course_rad)
        vy = self.speed_mps * math.sin(self.course_rad)
        return MovingContact(self.cid, self.x_m, self.y_m, vx, vy, L_M, B_M)

    def hull(self) -> shapely.Polygon:
        box = shapely.box(-L_M / 2, -B_M / 2, L_M / 2, B_M / 2)
        turned = affinity.rotate(box, self.course_rad, use_radians=True, origin=(0, 0))
        return affinity.translate(turned, self.x_m, self.y_m)


@dataclass
class Run:
    status: Status
    own_xy_m: np.ndarray  # (steps + 1, 2)
    own_heading_rad: np.ndarray
    contact_xy_m: dict[str, np.ndarray]  # per contact (steps + 1, 2)
    contact_course_rad: dict[str, np.ndarray]
    hull_distance_m: dict[str, np.ndarray]  # per contact, per step
    decisions: dict[str, list[tuple[Situation, Role, PassSide, bool]]] = field(default_factory=dict)

    @property
    def reached(self) -> bool:
        return self.status is Status.REACHED

    def min_hull_distance_m(self) -> float:
        return min(float(d.min()) for d in self.hull_distance_m.values())

    def closest_step(self, cid: str) -> int:
        return int(self.hull_distance_m[cid].argmin())

    def bearing_rad(self, cid: str, k: int) -> float:
        """The contact's bearing from us at step k, relative to our heading (+ = port)."""
        dx, dy = self.contact_xy_m[cid][k] - self.own_xy_m[k]
        return wrap_pi(math.atan2(dy, dx) - self.own_heading_rad[k])

    def sides(self, cid: str) -> set[PassSide]:
        return {side for _, _, side, _ in self.decisions[cid] if side is not PassSide.NONE}

    def situations(self, cid: str) -> set[Situation]:
        return {s for s, _, _, _ in self.decisions[cid] if s is not Situation.SAFE}


def simulate(own: OwnShip, goal: Goal, vessels: list[Vessel], max_steps: int = 2000,
             moving: MovingParams = MOVING) -> Run:
    memory: EncounterMemory | None = None
    planner_memory = PlannerMemory()
    xy, headings = [(own.x_m, own.y_m)], [own.heading_enu_rad]
    cxy = {v.cid: [(v.x_m, v.y_m)] for v in vessels}
    ccourse = {v.cid: [v.course_rad] for v in vessels}
    dist: dict[str, list[float]] = {v.cid: [] for v in vessels}
    decisions: dict[str, list] = {v.cid: [] for v in vessels}
    status = Status.OK
    for k in range(max_steps):
        t_s = k * DT_S
        for v in vessels:
            dist[v.cid].append(v.hull().distance(shapely.Point(own.x_m, own.y_m)))
        velocity = (
            own.speed_mps * math.cos(own.heading_enu_rad),
            own.speed_mps * math.sin(own.heading_enu_rad),
        )
        picture, memory = moving_obstacles(
            own, velocity, [v.track() for v in vessels], moving, memory
        )
        for e in picture.encounters:
            decisions[e.contact_id].append((e.situation, e.role, e.pass_side, e.active))
        inputs = PlannerInputs(own, goal, NO_STATIC, picture.current, picture.predicted,
                               picture.traffic)
        out, planner_memory = plan(inputs, PARAMS, planner_memory)
        status = out.status
        if status is not Status.OK:
            break
        step_m = out.speed_mps * DT_S
        own = OwnShip(
            own.x_m + step_m * math.cos(out.heading_enu_rad),
            own.y_m + step_m * math.sin(out.heading_enu_rad),
            out.heading_enu_rad,
            out.speed_mps,
        )
        for v in vessels:
            v.step(t_s)
            cxy[v.cid].append((v.x_m, v.y_m))
            ccourse[v.cid].append(v.course_rad)
        xy.append((own.x_m, own.y_m))
        headings.append(own.heading_enu_rad)
    return Run(
        status,
        np.array(xy),
        np.unwrap(np.array(headings)),
        {c: np.array(p) for c, p in cxy.items()},
        {c: np.array(h) for c, h in ccourse.items()},
        {c: np.array(d) for c, d in dist.items()},
        decisions,
    )


EAST = 0.0
NORTH = math.pi / 2
WEST = math.pi


# --- head-on ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def head_on() -> Run:
    return simulate(OwnShip(0, 0, EAST, 2.0), Goal(600, 0), [Vessel("a", 500, 0, WEST, 3.0)])


def test_head_on_alters_to_starboard_and_passes_port_to_port(head_on: Run) -> None:
    assert head_on.reached
    assert head_on.situations("a") == {Situation.HEAD_ON}
    assert head_on.sides("a") == {PassSide.PORT}
    heading_deg = np.degrees(head_on.own_heading_rad)
    assert heading_deg.min() < -10.0  # a substantial alteration to starboard
    # No turn to port of the original course until the contact is well out on our port side.
    first_port = int(np.flatnonzero(heading_deg > 0.5)[0])
    assert head_on.bearing_rad("a", first_port) > math.radians(45.0)
    assert head_on.bearing_rad("a", head_on.closest_step("a")) > math.radians(45.0)  # port side
    assert head_on.min_hull_distance_m() >= MARGIN_M


# --- crossing from starboard: we give way -------------------------------------------------------


@pytest.fixture(scope="module")
def give_way() -> Run:
    # Own north; the contact comes from the east heading west, on a collision course.
    return simulate(OwnShip(0, 0, NORTH, 2.0), Goal(0, 500), [Vessel("a", 250, 230, WEST, 3.0)])


def test_crossing_from_starboard_passes_astern(give_way: Run) -> None:
    assert give_way.reached
    assert give_way.situations("a") == {Situation.CROSSING_GIVE_WAY}
    assert give_way.sides("a") == {PassSide.ASTERN}
    # Where we cross its track (y = 230), the contact is already past: we go behind it.
    y = give_way.own_xy_m[:, 1]
    k = int(np.flatnonzero((y[:-1] < 230.0) & (y[1:] >= 230.0))[0])
    crossing_x = give_way.own_xy_m[k, 0]
    contact_x = give_way.contact_xy_m["a"][k, 0]
    assert contact_x < crossing_x - L_M / 2  # its stern is west of where we cross
    assert np.degrees(give_way.own_heading_rad).min() < 80.0  # we turned to starboard
    assert give_way.min_hull_distance_m() >= MARGIN_M


# --- crossing from port: we stand on ------------------------------------------------------------


@pytest.fixture(scope="module")
def stand_on() -> Run:
    # From the west heading east, on a collision course with us (we reach (0, 280) at about
    # 80.6 s, accelerating to 3.5 m/s); it gives way by turning 30 deg to starboard.
    vessel = Vessel("a", -242, 280, EAST, 3.0, turn_at_s=10.0, new_course_rad=math.radians(-30))
    return simulate(OwnShip(0, 0, NORTH, 2.0), Goal(0, 500), [vessel])


def test_crossing_from_port_stands_on(stand_on: Run) -> None:
    assert stand_on.reached
    assert stand_on.situations("a") == {Situation.CROSSING_STAND_ON}
    assert {r for _, r, _, _ in stand_on.decisions["a"]} <= {Role.STAND_ON, Role.NONE}
    assert not any(active for *_, active in stand_on.decisions["a"])
    deviation = np.degrees(stand_on.own_heading_rad - NORTH)
    assert np.abs(deviation).max() < 3.0  # course kept
    assert stand_on.min_hull_distance_m() >= MARGIN_M


@pytest.mark.parametrize("seamanship", [False, True])
def test_stand_on_without_give_way_acts_when_imminent(seamanship: bool) -> None:
    """The same contact not giving way: rule 17(b), and a turn to starboard (17(c)).

    The paper's field lets it pass down our port side; the seamanship layer slows as well
    and lets it cross ahead, passing astern of it (never across its bow)."""
    moving = MovingParams(seamanship=seamanship)
    run = simulate(OwnShip(0, 0, NORTH, 2.0), Goal(0, 500), [Vessel("a", -242, 280, EAST, 3.0)],
                   moving=moving)
    assert run.reached
    decisions = run.decisions["a"]
    first_active = next(i for i, (*_, active) in enumerate(decisions) if active)
    assert first_active > 0  # it stood on first ...
    tcpa_then = 80.6 - first_active * DT_S
    assert tcpa_then <= MOVING.imminent_tcpa_s + 1.0  # ... until collision became imminent
    assert run.sides("a") == {PassSide.PORT}
    deviation_deg = np.degrees(run.own_heading_rad) - 90.0
    assert np.abs(deviation_deg[:first_active]).max() < 0.5  # course kept while standing on
    first_turn = int(np.flatnonzero(np.abs(deviation_deg) > 1.0)[0])
    assert deviation_deg[first_turn] < 0.0  # the action is a turn to starboard (rule 17(c))
    assert deviation_deg.min() < -15.0
    closest = run.closest_step("a")
    if seamanship:
        on_port = [k for k in range(closest) if run.bearing_rad("a", k) > 0.0]
        assert deviation_deg[on_port].max() < 1.0  # no port turn while it is on our port side
        # It crossed ahead: we were still south of its track (y 280) when it passed.
        assert run.own_xy_m[closest][1] < 280.0 - MARGIN_M
    else:
        assert run.bearing_rad("a", closest) > 0.0  # it passes on our port side
    assert run.min_hull_distance_m() >= MARGIN_M


# --- overtaken: we stand on; overtaking: we keep clear ------------------------------------------


def test_being_overtaken_stands_on() -> None:
    run = simulate(OwnShip(0, 0, EAST, 2.0), Goal(600, 0), [Vessel("a", -150, 40, EAST, 5.5)])
    assert run.reached
    assert run.situations("a") == {Situation.OVERTAKEN}
    assert not any(active for *_, active in run.decisions["a"])
    assert np.abs(np.degrees(run.own_heading_rad)).max() < 3.0
    assert run.min_hull_distance_m() >= MARGIN_M


def test_overtaking_a_slower_vessel_passes_it_with_clearance() -> None:
    run = simulate(OwnShip(0, 0, EAST, 2.0), Goal(600, 0), [Vessel("a", 120, 2, EAST, 0.8)])
    assert run.reached
    assert run.situations("a") == {Situation.OVERTAKING}
    assert len(run.sides("a")) == 1
    assert run.min_hull_distance_m() >= MARGIN_M
    # It is actually passed: at the end it is astern of us.
    assert run.contact_xy_m["a"][-1, 0] < run.own_xy_m[-1, 0] - 50.0


# --- three vessels ----------------------------------------------------------------------------


@pytest.mark.parametrize("seamanship", [False, True])
def test_three_vessels_no_collision_no_side_flips(seamanship: bool) -> None:
    """Head-on, crossing from starboard, and a fast overtaker that does not keep clear.

    With the seamanship layer the early alteration for the head-on vessel already opens the
    crossing vessel's CPA, so that one may never become an encounter at all."""
    vessels = [
        Vessel("head_on", 520, 5, WEST, 3.0),
        Vessel("starboard", 260, -260, NORTH, 3.0),
        Vessel("overtaker", -100, -30, EAST, 6.0),
    ]
    moving = MovingParams(seamanship=seamanship)
    run = simulate(OwnShip(0, 0, EAST, 2.0), Goal(700, 0), vessels, moving=moving)
    assert run.reached
    assert run.min_hull_distance_m() >= MARGIN_M
    for v in vessels:
        if v.cid != "starboard" or not seamanship:
            assert len(run.situations(v.cid)) == 1, v.cid
        assert len(run.situations(v.cid)) <= 1, v.cid
        assert len(run.sides(v.cid)) <= 1, v.cid  # chosen once, never flipped
    assert run.situations("head_on") == {Situation.HEAD_ON}
    assert run.situations("starboard") <= {Situation.CROSSING_GIVE_WAY}
    assert run.situations("overtaker") == {Situation.OVERTAKEN}
    assert run.sides("overtaker") == {PassSide.STARBOARD}  # imminent: away from its side


# --- the planner's moving sets ------------------------------------------------------------------

FOOTPRINT = shapely.box(-21.0, -17.0, 21.0, 17.0)  # a 12 x 4 hull at the origin, 15 m margin
FAR_GOAL = Goal(500.0, 0.0)


def step(own: OwnShip, goal: Goal = FAR_GOAL, static=NO_STATIC, moving=None, predicted=None, **kw):
    out, _ = plan(PlannerInputs(own, goal, static, moving, predicted), PlannerParams(**kw))
    return out


def test_inside_a_moving_footprint_steers_out_instead_of_holding() -> None:
    own = OwnShip(0.0, -12.0, 0.0, 2.0)  # 5 m inside the south side
    out = step(own, moving=ObstacleSet([FOOTPRINT], ["ais:1"]))
    assert out.status is Status.OK and out.speed_mps > 0.0
    assert out.inside_moving == "ais:1" and "ais:1" in out.reason
    assert out.min_moving_clearance_m == 0.0 and out.nearest_moving == "ais:1"
    fx, fy = out.forces.moving_repulsive_1
    assert fy < 0.0 and abs(fx) < 1e-9  # out through the nearest (south) side
    assert math.hypot(fx, fy) > 50.0 * math.hypot(*out.forces.attractive)  # strongly
    assert math.degrees(out.heading_desired_enu_rad) == pytest.approx(-90.0, abs=2.0)
    # The same outline as a static obstacle holds the boat: the two are treated differently.
    held = step(own, static=ObstacleSet([FOOTPRINT], ["rock"]))
    assert held.status is Status.INSIDE_OBSTACLE


def test_a_goal_inside_a_moving_footprint_is_still_planned_for() -> None:
    out = step(OwnShip(-200.0, 0.0, 0.0, 2.0), Goal(0.0, 0.0), moving=ObstacleSet([FOOTPRINT]))
    assert out.status is Status.OK


def test_moving_footprints_get_the_static_repulsive_field_only() -> None:
    """The same outline gives the same eq-2 force whether static or moving, no predictive."""
    own = OwnShip(0.0, -35.0, 0.3, 2.0)  # 18 m from the outline: within d_rep = 25 m
    as_moving = step(own, moving=ObstacleSet([FOOTPRINT]), angle_limit=False)
    as_static = step(own, static=ObstacleSet([FOOTPRINT]), angle_limit=False, predictive=False)
    assert as_moving.forces.moving_repulsive_1 == as_static.forces.repulsive_1
    assert as_moving.forces.moving_repulsive_2 == as_static.forces.repulsive_2
    assert as_moving.forces.moving_repulsive_1[1] < 0.0  # away from it
    assert as_moving.forces.moving_predictive_1 == (0.0, 0.0)
    assert as_moving.forces.predictive_1 == (0.0, 0.0)
    assert as_moving.heading_enu_rad == pytest.approx(as_static.heading_enu_rad, abs=1e-12)
    beyond = step(OwnShip(0.0, -60.0, 0.3, 2.0), moving=ObstacleSet([FOOTPRINT]))
    assert beyond.forces.moving_repulsive_1 == (0.0, 0.0)
    assert beyond.min_moving_clearance_m == pytest.approx(43.0)


def test_predicted_footprints_get_the_predictive_field_only() -> None:
    """Beyond d_rep a static outline has only its predictive field: the same as predicted."""
    ahead = affinity.translate(FOOTPRINT, 120.0, 5.0)
    own = OwnShip(0.0, 0.0, 0.0, 2.0)
    as_predicted = step(own, predicted=ObstacleSet([ahead]))
    as_static = step(own, static=ObstacleSet([ahead]))
    assert as_predicted.forces.moving_predictive_1 == as_static.forces.predictive_1
    assert as_predicted.forces.moving_predictive_2 == as_static.forces.predictive_2
    assert as_predicted.forces.moving_predictive_2 != (0.0, 0.0)
    assert as_predicted.forces.moving_repulsive_1 == (0.0, 0.0)
    assert as_predicted.heading_enu_rad == as_static.heading_enu_rad
    assert as_predicted.forces.total == pytest.approx(as_static.forces.total)
    tapf = step(own, predicted=ObstacleSet([ahead]), predictive=False)
    assert tapf.forces.moving_predictive_2 == (0.0, 0.0)  # the variant switch holds for both


def test_a_predicted_footprint_round_the_vehicle_pushes_from_its_centroid() -> None:
    """Keep-out strip to the north (our port side): the push is south, at the peak K_prd."""
    shaped = shapely.box(-21.0, -17.0, 21.0, 117.0)
    own = OwnShip(0.0, -10.0, 0.0, 2.0)
    out = step(own, predicted=ObstacleSet([shaped]))
    fx, fy = out.forces.moving_predictive_1
    assert math.hypot(fx, fy) == pytest.approx(PARAMS.k_prd)
    assert math.atan2(fy, fx) == pytest.approx(-math.pi / 2)  # centroid (0, 50) -> (0, -10)
    assert out.forces.moving_predictive_2 == (0.0, 0.0)


def test_stand_on_contacts_keep_only_the_repulsive_safety_field() -> None:
    """A crossing contact on our port side, close but not imminent: repulsion only."""
    own = OwnShip(0.0, 0.0, NORTH, 2.0)
    contacts = [MovingContact("port", -38.0, 10.0, 1.0, 0.0, L_M, B_M)]  # CPA 29.5 m
    picture, _ = moving_obstacles(own, (0.0, 2.0), contacts, MOVING, None)
    assert picture.encounters[0].role is Role.STAND_ON
    assert not picture.encounters[0].imminent and len(picture.predicted) == 0
    out = step(own, Goal(0, 500), moving=picture.current, predicted=picture.predicted)
    assert out.forces.moving_predictive_1 == (0.0, 0.0)
    assert out.forces.moving_predictive_2 == (0.0, 0.0)
    assert out.forces.moving_repulsive_1 != (0.0, 0.0)
    grown = shapely.box(-38.0 - 21.0, 10.0 - 17.0, -38.0 + 21.0, 10.0 + 17.0)
    assert out.min_moving_clearance_m == pytest.approx(grown.distance(shapely.Point(0.0, 0.0)))


def test_force_total_includes_the_moving_terms() -> None:
    out = step(
        OwnShip(0.0, -35.0, 0.3, 2.0),
        moving=ObstacleSet([FOOTPRINT]),
        predicted=ObstacleSet([affinity.translate(FOOTPRINT, 120.0, 5.0)]),
    )
    f = out.forces
    terms = [
        f.attractive,
        f.repulsive_1,
        f.repulsive_2,
        f.predictive_1,
        f.predictive_2,
        f.moving_repulsive_1,
        f.moving_repulsive_2,
        f.moving_predictive_1,
        f.moving_predictive_2,
    ]
    assert f.total == pytest.approx((sum(t[0] for t in terms), sum(t[1] for t in terms)))
    assert math.atan2(f.total[1], f.total[0]) == pytest.approx(out.heading_desired_enu_rad)


# --- regression: without moving sets the planner is the static one, to rounding --------------


@pytest.mark.parametrize(
    ("own", "goal"),
    [(OwnShip(0, 0, 0.0, 2.0), Goal(400, 0)), (OwnShip(150, -30, 0.5, 3.0), Goal(400, 10))],
)
def test_empty_moving_sets_change_nothing(own: OwnShip, goal: Goal) -> None:
    island = ObstacleSet([shapely.Point(200, 5).buffer(40.0)], ["island"])
    bare, _ = plan(PlannerInputs(own, goal, island), PARAMS)
    empty, _ = plan(PlannerInputs(own, goal, island, ObstacleSet([]), ObstacleSet([])), PARAMS)
    assert bare == empty


# Recorded from the static planner before moving obstacles existed (steps, path length,
# final x, y and heading).
STATIC_RUN_TOLERANCE = 1e-7
"""Metres and radians. A run is ~600 steps of coordinates up to ~400 m, so each operation's
rounding is ~1e-13 m; numpy, shapely/GEOS and libm builds differ in that rounding (1.1e-13 m
seen between numpy 2.4 / shapely 2.2 and the recording), and ~600 such steps add up to ~1e-10 m
unless the closed loop amplifies them. 1e-7 leaves a thousandfold margin for that, while any
change to what the planner computes moves the end point by millimetres or more. The step count
is compared exactly."""
STATIC_RUNS = {
    ("table1", "tapf"): (
        1067,
        426.79999999999916,
        395.4838641354847,
        -1.2431619470221382,
        0.268618286429434,
    ),
    ("table1", "papf"): (
        592,
        411.7000000000001,
        395.2853562299902,
        -0.7221903249387046,
        0.19581594872131536,
    ),
    ("crescent", "tapf"): (
        986,
        394.4,
        214.60502898569985,
        -0.24911404206438653,
        -2.304581863178008,
    ),
    ("crescent", "papf"): (612, 426.0, 395.7835871438945, -1.0283437495355052, 0.30881101913524134),
}


@pytest.mark.parametrize(("scenario", "variant"), sorted(STATIC_RUNS))
def test_static_runs_are_unchanged(scenario: str, variant: str) -> None:
    sc = getattr(load_experiments(), scenario)
    run = run_kinematic(
        sc.start, sc.goals[0], sc.obstacles, sc.params.with_variant(variant), sc.max_steps
    )
    steps, *floats = STATIC_RUNS[(scenario, variant)]
    assert run.metrics.steps == steps
    got = [
        run.metrics.path_length_m,
        float(run.xy_m[-1, 0]),
        float(run.xy_m[-1, 1]),
        float(run.heading_enu_rad[-1]),
    ]
    assert got == pytest.approx(floats, rel=0.0, abs=STATIC_RUN_TOLERANCE)
