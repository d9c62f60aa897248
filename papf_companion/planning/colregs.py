"""COLREGs rules 13-17 as pure functions of two angles: relative bearing and aspect.

Both angles are ENU differences wrapped to (-pi, pi], positive counter-clockwise, so a positive
angle is to port and a negative one to starboard:

* `bearing_rel_rad`: the bearing of the contact from our ship, relative to our heading (where
  the contact is as seen from our bridge: 0 dead ahead, +pi/2 port beam, pi dead astern);
* `aspect_rel_rad`: our bearing from the contact, relative to the contact's heading (where we
  are as seen from its bridge).

The thresholds are the rules' own words turned into angles, with the boundaries stated: a
vessel is "more than 22.5 degrees abaft the beam" when |angle| > 112.5 degrees (strictly), and
"ahead or nearly ahead" (rule 14) is within `HEAD_ON_SECTOR_RAD` inclusive.
"""

from __future__ import annotations

import math
from enum import StrEnum

from papf_companion.planning.angles import wrap_pi

# Rule 13(b): more than 22.5 deg abaft the beam, i.e. |relative angle| > 90 + 22.5 deg.
ABAFT_BEAM_RAD = math.radians(112.5)
# Rule 14: each vessel sees the other ahead or nearly ahead; within this on both bows (so the
# courses are reciprocal within twice this). In doubt a vessel assumes head-on (rule 14(c)),
# hence a generous sector rather than the 1-3 deg of the sidelights' overlap.
HEAD_ON_SECTOR_RAD = math.radians(10.0)
# Below this speed a contact has no course to keep: it is treated as a vessel we come up with
# (we keep clear, either side), whatever its reported heading.
UNDERWAY_SPEED_MPS = 0.2


class Situation(StrEnum):
    """The encounter type of rules 13-15 from our point of view, or safe (no risk)."""

    HEAD_ON = "head_on"  # rule 14: both alter to starboard
    CROSSING_GIVE_WAY = "crossing_give_way"  # rule 15: contact on our starboard side
    CROSSING_STAND_ON = "crossing_stand_on"  # rule 15/17: contact on our port side
    OVERTAKING = "overtaking"  # rule 13: we come up from abaft its beam and keep clear
    OVERTAKEN = "overtaken"  # rule 13/17: it comes up from abaft our beam; we stand on
    SAFE = "safe"  # no risk of collision within the horizon


class Role(StrEnum):
    GIVE_WAY = "give_way"  # rule 16: take early and substantial action to keep clear
    STAND_ON = "stand_on"  # rule 17: keep course and speed (until collision is imminent)
    NONE = "none"  # no encounter


class PassSide(StrEnum):
    """How the contact is to be passed, stated from our side.

    PORT: the contact passes down our port side (we keep to its right as we meet it, altering
    to starboard). STARBOARD: it passes down our starboard side. ASTERN: we cross its track
    astern of it (it crosses ahead of us). NONE: we take no avoiding action (stand on, or safe).
    """

    PORT = "port"
    STARBOARD = "starboard"
    ASTERN = "astern"
    NONE = "none"


def bearing_rel(
    from_x_m: float, from_y_m: float, heading_enu_rad: float, to_x_m: float, to_y_m: float
) -> float:
    """Bearing of (to) from (from), relative to the heading there, in (-pi, pi] (+ = port)."""
    return wrap_pi(math.atan2(to_y_m - from_y_m, to_x_m - from_x_m) - heading_enu_rad)


def classify(bearing_rel_rad: float, aspect_rel_rad: float, contact_underway: bool) -> Situation:
    """Rules 13-15 for a contact with a risk of collision (the caller has checked CPA/TCPA).

    Precedence: we overtake (rule 13 prevails over 14-15 and the overtaking vessel keeps
    clear), then it overtakes us, then head-on, then crossing. When each is abaft the other's
    beam and still closing, we take the keep-clear reading (overtaking). A contact that is not
    underway keeps no course: we come up with it, so we keep clear (overtaking).
    A crossing contact dead ahead (bearing 0 but not head-on) is given way to: in doubt,
    keep clear.
    """
    if not contact_underway or abs(aspect_rel_rad) > ABAFT_BEAM_RAD:
        return Situation.OVERTAKING
    if abs(bearing_rel_rad) > ABAFT_BEAM_RAD:
        return Situation.OVERTAKEN
    if abs(bearing_rel_rad) <= HEAD_ON_SECTOR_RAD and abs(aspect_rel_rad) <= HEAD_ON_SECTOR_RAD:
        return Situation.HEAD_ON
    if bearing_rel_rad > 0.0:
        return Situation.CROSSING_STAND_ON
    return Situation.CROSSING_GIVE_WAY


def role_of(situation: Situation) -> Role:
    """Rules 13-17: who keeps clear. In a head-on situation both vessels do."""
    if situation in (Situation.HEAD_ON, Situation.CROSSING_GIVE_WAY, Situation.OVERTAKING):
        return Role.GIVE_WAY
    if situation in (Situation.CROSSING_STAND_ON, Situation.OVERTAKEN):
        return Role.STAND_ON
    return Role.NONE


def side_of(bearing_rel_rad: float) -> PassSide:
    """The side of our hull the contact is on now: PORT for 0 (dead ahead) and pi (astern).

    Passing it on that side means turning away from it; at the ties the turn is to
    starboard, as seamanship prefers.
    """
    return PassSide.STARBOARD if bearing_rel_rad < 0.0 else PassSide.PORT


def pass_side(situation: Situation, bearing_rel_rad: float, imminent: bool = False) -> PassSide:
    """How we pass the contact.

    Head-on: port to port (rule 14). Crossing, giving way: astern of it (rule 15: avoid
    crossing ahead). Overtaking: on whichever side it is on now (rule 13 allows either; we
    turn away from it), but one within `HEAD_ON_SECTOR_RAD` of dead ahead on our port side
    (we alter to starboard): there the side it is on is a degree of our own yaw, and a turn
    to port would be across the bows of whatever crosses from starboard. Standing on: NONE,
    unless collision is imminent (rule 17(b)); then we turn away from it, which for a
    crossing contact on our port side is to starboard, as rule 17(c) asks. Safe: NONE.
    """
    if situation is Situation.SAFE:
        return PassSide.NONE
    if situation is Situation.HEAD_ON:
        return PassSide.PORT
    if situation is Situation.CROSSING_GIVE_WAY:
        return PassSide.ASTERN
    if situation is Situation.OVERTAKING and abs(bearing_rel_rad) <= HEAD_ON_SECTOR_RAD:
        return PassSide.PORT
    if situation is Situation.OVERTAKING or imminent:
        return side_of(bearing_rel_rad)
    return PassSide.NONE
