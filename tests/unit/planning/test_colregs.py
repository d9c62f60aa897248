"""COLREGs rules 13-17: classification, roles and passing sides, boundaries included."""

from __future__ import annotations

import math

import pytest

from papf_companion.planning.colregs import (
    ABAFT_BEAM_RAD,
    HEAD_ON_SECTOR_RAD,
    PassSide,
    Role,
    Situation,
    bearing_rel,
    classify,
    pass_side,
    role_of,
    side_of,
)

DEG = math.radians
EPS = 1e-9


@pytest.mark.parametrize(
    ("heading_deg", "to_xy", "expected_deg"),
    [
        (0.0, (100.0, 0.0), 0.0),  # dead ahead
        (0.0, (0.0, 100.0), 90.0),  # port beam (north of an east-going ship)
        (0.0, (0.0, -100.0), -90.0),  # starboard beam
        (90.0, (100.0, 0.0), -90.0),  # heading north, contact east: starboard
        (0.0, (-100.0, 0.0), 180.0),  # dead astern is +pi, not -pi
        (350.0, (100.0, 17.6327), 20.0),  # across the wrap
    ],
)
def test_relative_bearing_is_positive_to_port(heading_deg, to_xy, expected_deg) -> None:
    got = bearing_rel(0.0, 0.0, DEG(heading_deg), *to_xy)
    assert got == pytest.approx(DEG(expected_deg), abs=1e-4)


@pytest.mark.parametrize(
    ("bearing_deg", "aspect_deg", "situation"),
    [
        (0.0, 0.0, Situation.HEAD_ON),
        (5.0, -5.0, Situation.HEAD_ON),
        (-10.0, 10.0, Situation.HEAD_ON),  # the sector boundary is inclusive
        (10.0, 10.0, Situation.HEAD_ON),
        (-30.0, 60.0, Situation.CROSSING_GIVE_WAY),  # on our starboard bow
        (-112.5, 30.0, Situation.CROSSING_GIVE_WAY),  # exactly 22.5 abaft: not "more than"
        (45.0, -60.0, Situation.CROSSING_STAND_ON),  # on our port bow
        (112.5, 0.0, Situation.CROSSING_STAND_ON),
        (0.0, 45.0, Situation.CROSSING_GIVE_WAY),  # dead ahead but crossing: in doubt, give way
        (0.0, 180.0, Situation.OVERTAKING),  # we are dead astern of it
        (20.0, -113.0, Situation.OVERTAKING),
        (180.0, 0.0, Situation.OVERTAKEN),  # it is dead astern of us, heading for us
        (-120.0, 30.0, Situation.OVERTAKEN),
        (150.0, 150.0, Situation.OVERTAKING),  # each abaft the other's beam: keep clear
    ],
)
def test_classification(bearing_deg, aspect_deg, situation) -> None:
    assert classify(DEG(bearing_deg), DEG(aspect_deg), contact_underway=True) is situation


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_head_on_sector_boundary(sign: float) -> None:
    edge = HEAD_ON_SECTOR_RAD
    assert classify(sign * edge, 0.0, True) is Situation.HEAD_ON
    outside = classify(sign * (edge + EPS), 0.0, True)
    assert outside is (Situation.CROSSING_STAND_ON if sign > 0 else Situation.CROSSING_GIVE_WAY)
    assert classify(0.0, sign * (edge + EPS), True) is Situation.CROSSING_GIVE_WAY


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_abaft_the_beam_boundary(sign: float) -> None:
    """22.5 deg abaft the beam: overtaking only when *more* than that."""
    assert math.isclose(ABAFT_BEAM_RAD, DEG(112.5))
    assert classify(0.0, sign * ABAFT_BEAM_RAD, True) is not Situation.OVERTAKING
    assert classify(0.0, sign * (ABAFT_BEAM_RAD + EPS), True) is Situation.OVERTAKING
    assert classify(sign * ABAFT_BEAM_RAD, 0.0, True) is not Situation.OVERTAKEN
    assert classify(sign * (ABAFT_BEAM_RAD + EPS), 0.0, True) is Situation.OVERTAKEN


def test_a_contact_not_underway_is_kept_clear_of() -> None:
    for bearing_deg in (-90.0, 0.0, 45.0, 180.0):
        assert classify(DEG(bearing_deg), 0.0, contact_underway=False) is Situation.OVERTAKING


@pytest.mark.parametrize(
    ("situation", "role"),
    [
        (Situation.HEAD_ON, Role.GIVE_WAY),
        (Situation.CROSSING_GIVE_WAY, Role.GIVE_WAY),
        (Situation.OVERTAKING, Role.GIVE_WAY),
        (Situation.CROSSING_STAND_ON, Role.STAND_ON),
        (Situation.OVERTAKEN, Role.STAND_ON),
        (Situation.SAFE, Role.NONE),
    ],
)
def test_roles(situation: Situation, role: Role) -> None:
    assert role_of(situation) is role


@pytest.mark.parametrize(
    ("situation", "bearing_deg", "imminent", "side"),
    [
        (Situation.HEAD_ON, 3.0, False, PassSide.PORT),  # port to port
        (Situation.HEAD_ON, -3.0, False, PassSide.PORT),  # even when it is a little to starboard
        (Situation.CROSSING_GIVE_WAY, -40.0, False, PassSide.ASTERN),
        (Situation.OVERTAKING, 5.0, False, PassSide.PORT),  # it is on our port bow: keep it there
        (Situation.OVERTAKING, -5.0, False, PassSide.PORT),  # nearly dead ahead: starboard
        (Situation.OVERTAKING, -15.0, False, PassSide.STARBOARD),  # on our starboard bow
        (Situation.OVERTAKING, 0.0, False, PassSide.PORT),  # dead ahead: alter to starboard
        (Situation.CROSSING_STAND_ON, 40.0, False, PassSide.NONE),  # stand on
        (Situation.OVERTAKEN, 170.0, False, PassSide.NONE),
        (Situation.CROSSING_STAND_ON, 40.0, True, PassSide.PORT),  # 17(c): not to port
        (Situation.OVERTAKEN, -150.0, True, PassSide.STARBOARD),  # turn away from it
        (Situation.OVERTAKEN, 180.0, True, PassSide.PORT),
        (Situation.SAFE, 40.0, True, PassSide.NONE),
    ],
)
def test_pass_sides(situation, bearing_deg, imminent, side) -> None:
    assert pass_side(situation, DEG(bearing_deg), imminent) is side


def test_side_of_ties_turn_to_starboard() -> None:
    assert side_of(0.0) is PassSide.PORT and side_of(math.pi) is PassSide.PORT
    assert side_of(-EPS) is PassSide.STARBOARD and side_of(EPS) is PassSide.PORT
