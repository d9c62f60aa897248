"""Moving obstacles: CPA/TCPA, footprints, the predicted keep-out shapes, hysteresis, priority."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import affinity

from papf_companion.planning import OwnShip
from papf_companion.planning.colregs import PassSide, Role, Situation
from papf_companion.planning.encounters import EncounterMemory, cpa_tcpa
from papf_companion.planning.footprints import footprint_corners
from papf_companion.planning.moving import moving_obstacles
from papf_companion.planning.moving_inputs import MovingContact, MovingParams

L_M, B_M = 12.0, 4.0
PARAMS = MovingParams(seamanship=False)  # the predicted footprints: the paper's prediction
M = PARAMS.safety_margin_m
EAST = OwnShip(0.0, 0.0, 0.0, 2.0)  # heading east at 2 m/s
EAST_V = (2.0, 0.0)


def hull(x_m: float, y_m: float, heading_rad: float) -> shapely.Polygon:
    """The L x B hull built independently of the code under test."""
    box = shapely.box(-L_M / 2, -B_M / 2, L_M / 2, B_M / 2)
    return affinity.translate(affinity.rotate(box, heading_rad, use_radians=True), x_m, y_m)


def contact(cid: str, x: float, y: float, vx: float, vy: float, **kw) -> MovingContact:
    return MovingContact(cid, x, y, vx, vy, L_M, B_M, **kw)


def picture(contacts, own=EAST, velocity=EAST_V, params=PARAMS, memory=None):
    return moving_obstacles(own, velocity, contacts, params, memory)


# --- CPA / TCPA --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("p", "v", "cpa", "tcpa"),
    [
        ((100.0, 0.0), (-5.0, 0.0), 0.0, 20.0),  # head-on
        ((100.0, 50.0), (-5.0, 0.0), 50.0, 20.0),  # passes 50 m off
        ((-100.0, 0.0), (-5.0, 0.0), 0.0, -20.0),  # already past: TCPA < 0
        ((30.0, 40.0), (0.0, 0.0), 50.0, math.inf),  # no relative motion
    ],
)
def test_cpa_tcpa_cases(p, v, cpa, tcpa) -> None:
    got_cpa, got_tcpa = cpa_tcpa(*p, *v)
    assert got_cpa == pytest.approx(cpa, abs=1e-9)
    assert got_tcpa == pytest.approx(tcpa)


coord = st.floats(-2000.0, 2000.0)
speed = st.floats(-15.0, 15.0).filter(lambda s: abs(s) > 0.05)


@settings(max_examples=60, deadline=None)
@given(coord, coord, speed, speed)
def test_cpa_is_the_minimum_distance_over_time(px, py, vx, vy) -> None:
    """Against a brute-force search over a fine time grid round the closed form."""
    cpa, tcpa = cpa_tcpa(px, py, vx, vy)
    t = np.linspace(tcpa - 50.0, tcpa + 50.0, 20001)
    dist = np.hypot(px + vx * t, py + vy * t)
    assert cpa <= dist.min() + 1e-9
    assert cpa == pytest.approx(dist.min(), abs=1e-3 * max(1.0, math.hypot(vx, vy)))


# --- footprints --------------------------------------------------------------------------


@pytest.mark.parametrize("heading_deg", [0.0, 30.0, 90.0, 200.0])
def test_footprint_holds_the_hull_grown_by_the_margin(heading_deg: float) -> None:
    h = math.radians(heading_deg)
    fp = shapely.Polygon(footprint_corners(10.0, -5.0, h, L_M, B_M, M))
    assert fp.is_valid and shapely.is_ccw(fp.exterior)
    assert fp.area == pytest.approx((L_M + 2 * M) * (B_M + 2 * M))
    assert fp.contains(hull(10.0, -5.0, h).buffer(M - 1e-6))


def test_footprint_of_unknown_orientation_covers_any_orientation() -> None:
    fp = shapely.Polygon(footprint_corners(0.0, 0.0, None, L_M, B_M, M))
    for heading_deg in range(0, 180, 15):
        assert fp.contains(hull(0.0, 0.0, math.radians(heading_deg)).buffer(M - 1e-6))


def test_current_footprint_follows_heading_else_course() -> None:
    pic, _ = picture(
        [
            contact("course", 200.0, 200.0, 0.0, 3.0),  # heading north by its course
            contact("heading", -200.0, 200.0, 0.0, 3.0, heading_enu_rad=0.0),  # crabbing
        ]
    )
    north = pic.current.polygons[0]
    east = pic.current.polygons[1]
    # Built from rotated corners there, by GEOS's mitred buffer here: the same outline up to
    # rounding (~1e-13 m at 200 m; 1e-9 m is far below any wrong size or orientation).
    north_hull = hull(200.0, 200.0, math.pi / 2).buffer(M, join_style="mitre")
    east_hull = hull(-200.0, 200.0, 0.0).buffer(M, join_style="mitre")
    assert shapely.hausdorff_distance(north, north_hull) < 1e-9
    assert shapely.hausdorff_distance(east, east_hull) < 1e-9
    assert pic.current.names == ("course", "heading")


# --- predicted positions and keep-out shapes ----------------------------------------------


def test_predicted_footprint_sits_at_the_position_at_tcpa() -> None:
    """Crossing from starboard; TCPA found by brute force, not by the code's formula."""
    own = OwnShip(0.0, 0.0, math.pi / 2, 2.0)  # north
    c = contact("x", 150.0, 100.0, -4.0, 0.0)
    params = replace(PARAMS, keep_out_m=0.0)
    pic, _ = picture([c], own, (0.0, 2.0), params)
    (enc,) = pic.encounters
    t = np.linspace(0.0, 100.0, 200001)
    dist = np.hypot(150.0 - 4.0 * t, 100.0 - 2.0 * t)
    t_cpa = float(t[dist.argmin()])
    assert enc.tcpa_s == pytest.approx(t_cpa, abs=1e-3)
    assert enc.cpa_m == pytest.approx(float(dist.min()), abs=1e-6)
    assert enc.situation is Situation.CROSSING_GIVE_WAY and enc.active
    centre = pic.predicted.polygons[0].centroid
    assert (centre.x, centre.y) == pytest.approx((150.0 - 4.0 * t_cpa, 100.0), abs=1e-2)
    expected = hull(150.0 - 4.0 * enc.tcpa_s, 100.0, math.pi).buffer(M, join_style="mitre")
    assert pic.predicted.polygons[0].symmetric_difference(expected).area < 1e-6


def test_head_on_keep_out_extends_on_our_port_side() -> None:
    """Port to port: the region left of the meeting point is closed, so we go right."""
    pic, _ = picture([contact("h", 300.0, 0.0, -4.0, 0.0)])
    (enc,) = pic.encounters
    assert (enc.situation, enc.role, enc.pass_side) == (
        Situation.HEAD_ON,
        Role.GIVE_WAY,
        PassSide.PORT,
    )
    x_meet = 300.0 - 4.0 * enc.tcpa_s
    minx, miny, maxx, maxy = pic.predicted.polygons[0].bounds
    assert (minx, maxx) == pytest.approx((x_meet - L_M / 2 - M, x_meet + L_M / 2 + M))
    assert miny == pytest.approx(-(B_M / 2 + M))
    assert maxy == pytest.approx(B_M / 2 + M + PARAMS.keep_out_m)


def test_give_way_crossing_keep_out_extends_ahead_of_its_bow() -> None:
    """We must not cross ahead of it: the keep-out runs along its course from the bow."""
    own = OwnShip(0.0, 0.0, math.pi / 2, 2.0)
    pic, _ = picture([contact("x", 150.0, 100.0, -4.0, 0.0)], own, (0.0, 2.0))
    (enc,) = pic.encounters
    assert enc.pass_side is PassSide.ASTERN
    x_tcpa = 150.0 - 4.0 * enc.tcpa_s
    minx, miny, maxx, maxy = pic.predicted.polygons[0].bounds
    assert maxx == pytest.approx(x_tcpa + L_M / 2 + M)  # nothing added astern of it
    assert minx == pytest.approx(x_tcpa - L_M / 2 - M - PARAMS.keep_out_m)
    assert (miny, maxy) == pytest.approx((100.0 - B_M / 2 - M, 100.0 + B_M / 2 + M))


def test_keep_out_direction_is_held_while_we_turn() -> None:
    """Our own alteration must not swing the extension round: it is fixed at the decision."""
    c0 = contact("h", 300.0, 0.0, -4.0, 0.0)
    pic0, memory = picture([c0])
    turned = OwnShip(0.0, 0.0, math.radians(-40.0), 2.0)
    v = (2.0 * math.cos(-0.698), 2.0 * math.sin(-0.698))
    pic1, _ = picture([c0], turned, v, memory=memory)
    for pic in (pic0, pic1):
        poly = pic.predicted.polygons[0]
        extra = poly.difference(shapely.box(*poly.bounds[:2], poly.bounds[2], B_M / 2 + M))
        assert extra.area > 0.9 * PARAMS.keep_out_m * (L_M + 2 * M)  # a strip north of it
        assert extra.centroid.y > B_M / 2 + M + 0.4 * PARAMS.keep_out_m


def test_stand_on_and_safe_contacts_have_no_predicted_footprint() -> None:
    own = OwnShip(0.0, 0.0, math.pi / 2, 2.0)
    contacts = [
        contact("port", -400.0, 200.0, 4.0, 0.0),  # crossing from port: stand on
        contact("far", 5000.0, 0.0, -4.0, 0.0),  # TCPA beyond the horizon
        contact("wide", 300.0, 300.0, -4.0, 0.0),  # CPA well over the threshold
    ]
    pic, _ = picture(contacts, own, (0.0, 2.0))
    by_id = {e.contact_id: e for e in pic.encounters}
    assert by_id["port"].situation is Situation.CROSSING_STAND_ON
    assert by_id["port"].role is Role.STAND_ON and by_id["port"].pass_side is PassSide.NONE
    assert by_id["far"].situation is Situation.SAFE and by_id["wide"].situation is Situation.SAFE
    assert not any(e.active for e in pic.encounters)
    assert len(pic.predicted) == 0
    assert pic.current.names == ("port", "far", "wide")  # the safety field keeps them all


def test_stand_on_acts_when_collision_becomes_imminent() -> None:
    own = OwnShip(0.0, 0.0, math.pi / 2, 2.0)
    v = (0.0, 2.0)

    def at(t_s: float) -> MovingContact:  # meets us at (0, 200) at t = 100 s
        return contact("port", -400.0 + 4.0 * t_s, 200.0, 4.0, 0.0)

    pic, memory = picture([at(0.0)], own, v)
    assert pic.encounters[0].situation is Situation.CROSSING_STAND_ON
    assert not pic.encounters[0].active and not pic.encounters[0].imminent
    t = 100.0 - 0.9 * PARAMS.imminent_tcpa_s
    moved = OwnShip(0.0, 2.0 * t, math.pi / 2, 2.0)
    pic, memory = picture([at(t)], moved, v, memory=memory)
    (enc,) = pic.encounters
    assert enc.imminent and enc.active and enc.role is Role.STAND_ON
    assert enc.pass_side is PassSide.PORT  # rule 17(c): turn to starboard, not to port
    assert pic.predicted.names == ("port",)


# --- hysteresis -----------------------------------------------------------------------------


def _head_on_edge(bearing_deg: float) -> MovingContact:
    """A reciprocal-course contact at the given bearing, 400 m off, closing."""
    b = math.radians(bearing_deg)
    return contact("j", 400.0 * math.cos(b), 400.0 * math.sin(b), -4.0, 0.0)


def test_bearing_jitter_across_the_head_on_boundary_keeps_the_decision() -> None:
    """Bearing 9.8/10.2 deg alternating: without memory the situation flips every cycle."""
    own = OwnShip(0.0, 0.0, 0.0, 2.0)
    params = replace(PARAMS, cpa_threshold_m=80.0)
    memory: EncounterMemory | None = None
    kept, fresh = set(), set()
    for k in range(20):
        c = _head_on_edge(9.8 if k % 2 == 0 else 10.2)
        pic, memory = picture([c], own, EAST_V, params, memory)
        kept.add((pic.encounters[0].situation, pic.encounters[0].pass_side))
        alone, _ = picture([c], own, EAST_V, params, None)
        fresh.add(alone.encounters[0].situation)
    assert kept == {(Situation.HEAD_ON, PassSide.PORT)}
    assert fresh == {Situation.HEAD_ON, Situation.CROSSING_STAND_ON}  # the test can fail


def test_overtaking_side_does_not_flip_when_the_bearing_crosses_dead_ahead() -> None:
    own = OwnShip(0.0, 0.0, 0.0, 3.0)
    memory: EncounterMemory | None = None
    sides, fresh = set(), set()
    for k in range(20):  # off the bow by 11 deg, either side (dead ahead is always PORT)
        y = 30.0 if k % 2 == 0 else -30.0
        c = contact("slow", 150.0, y, 0.5, 0.0)
        pic, memory = picture([c], own, (3.0, 0.0), PARAMS, memory)
        sides.add(pic.encounters[0].pass_side)
        fresh.add(picture([c], own, (3.0, 0.0))[0].encounters[0].pass_side)
    assert sides == {PassSide.PORT}
    assert fresh == {PassSide.PORT, PassSide.STARBOARD}


def test_decision_holds_while_our_manoeuvre_opens_the_cpa() -> None:
    """Giving way makes the CPA large; the encounter (and its predictive term) must stay."""
    pic, memory = picture([contact("h", 300.0, 0.0, -4.0, 0.0)])
    assert pic.encounters[0].active
    swerved = OwnShip(0.0, -70.0, 0.0, 2.0)  # now far off its track
    pic, memory = picture([contact("h", 280.0, 0.0, -4.0, 0.0)], swerved, EAST_V, memory=memory)
    (enc,) = pic.encounters
    assert enc.cpa_m > PARAMS.cpa_threshold_m
    assert enc.situation is Situation.HEAD_ON and enc.active
    fresh, _ = picture([contact("h", 280.0, 0.0, -4.0, 0.0)], swerved, EAST_V)
    assert fresh.encounters[0].situation is Situation.SAFE


def test_release_after_the_cpa_once_the_range_opens() -> None:
    _, memory = picture([contact("h", 300.0, 0.0, -4.0, 0.0)])
    assert memory.get("h") is not None
    # Just past the CPA (TCPA < 0) but not yet opened by release_opening_m: still held.
    own = OwnShip(100.0, -30.0, 0.0, 2.0)
    pic, memory = picture([contact("h", 98.0, 0.0, -4.0, 0.0)], own, EAST_V, memory=memory)
    enc = pic.encounters[0]
    assert enc.tcpa_s < 0.0 and enc.range_m - enc.cpa_m < PARAMS.release_opening_m
    assert enc.situation is Situation.HEAD_ON and not enc.active  # past CPA: no prediction
    assert memory.get("h") is not None
    own = OwnShip(130.0, -30.0, 0.0, 2.0)
    pic, memory = picture([contact("h", 40.0, 0.0, -4.0, 0.0)], own, EAST_V, memory=memory)
    assert pic.encounters[0].situation is Situation.SAFE and memory.get("h") is None


def test_a_contact_that_disappears_is_forgotten() -> None:
    _, memory = picture([contact("h", 300.0, 0.0, -4.0, 0.0)])
    pic, memory = picture([], memory=memory)
    assert memory.decisions == () and pic.encounters == ()
    assert len(pic.current) == 0 and len(pic.predicted) == 0


# --- priority --------------------------------------------------------------------------------


def test_priority_by_tcpa_keeps_the_most_urgent() -> None:
    """Five head-on contacts at different ranges (all give-way); two slots."""
    params = replace(PARAMS, max_contacts=2, cpa_threshold_m=200.0)
    ranges = [900.0, 300.0, 700.0, 200.0, 500.0]
    contacts = [contact(f"c{i}", r, 30.0 * (i - 2), -4.0, 0.0) for i, r in enumerate(ranges)]
    pic, _ = picture(contacts, params=params)
    assert all(e.role is Role.GIVE_WAY for e in pic.encounters)
    active = {e.contact_id for e in pic.encounters if e.active}
    assert active == {"c3", "c1"}  # the two smallest TCPAs
    assert set(pic.predicted.names) == active
    assert len(pic.current) == 5


# --- validation --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("safety_margin_m", -1.0),
        ("horizon_s", 0.0),
        ("cpa_threshold_m", math.nan),
        ("max_contacts", 0),
        ("max_contacts", 2.5),
        ("imminent_tcpa_s", 400.0),  # beyond the horizon
        ("imminent_cpa_m", 100.0),  # beyond the CPA threshold
        ("release_opening_m", -5.0),
        ("keep_out_m", math.inf),
    ],
)
def test_bad_parameters_name_the_field(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        MovingParams(**{field: value})


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"x_m": math.nan}, "x_m"),
        ({"vy_mps": math.inf}, "vy_mps"),
        ({"length_m": 0.0}, "length_m"),
        ({"beam_m": -2.0}, "beam_m"),
        ({"heading_enu_rad": math.nan}, "heading_enu_rad"),
    ],
)
def test_bad_contacts_name_the_field(kw: dict, field: str) -> None:
    base = {"x_m": 0.0, "y_m": 0.0, "vx_mps": 1.0, "vy_mps": 0.0, "length_m": 12.0}
    with pytest.raises(ValueError, match=field) as err:
        MovingContact("ais:123", **{**base, "beam_m": 4.0, **kw})
    assert "ais:123" in str(err.value)


def test_bad_own_velocity_and_duplicate_ids_are_errors() -> None:
    with pytest.raises(ValueError, match=r"own_velocity_xy_mps\[1\]"):
        picture([], velocity=(1.0, math.nan))
    with pytest.raises(ValueError, match="'a' appears twice"):
        picture([contact("a", 100, 0, 0, 0), contact("a", 200, 0, 0, 0)])
