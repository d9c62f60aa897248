"""Encounters with the moving contacts: closest approach, COLREGs decision, hysteresis.

Each cycle every contact gets its CPA / TCPA, range and relative bearing (`ContactRow`), and
its decision is released (past the CPA and opening), kept, made (CPA below the threshold
within the horizon: situation, role and side from `colregs.py`) or escalated (a stand-on
encounter whose collision has become imminent, rule 17(b): CPA below `imminent_cpa_m` within
`imminent_tcpa_s`, with the seamanship layer once the range is also down to
`imminent_range_m` or within `imminent_short_tcpa_s`). The decisions are carried
between cycles in `EncounterMemory` by the caller. Pure: no I/O, no clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from papf_companion.planning.colregs import (
    UNDERWAY_SPEED_MPS,
    PassSide,
    Role,
    Situation,
    bearing_rel,
    classify,
    pass_side,
    role_of,
)
from papf_companion.planning.moving_inputs import MovingContact, MovingParams
from papf_companion.planning.step_types import OwnShip

# Below this relative speed the range does not change: no closest approach to predict.
MIN_RELATIVE_SPEED_MPS = 1e-3


@dataclass(frozen=True)
class Encounter:
    """One contact's encounter this cycle.

    `bearing_rel_rad`: the contact's bearing from our ship relative to our heading, in
    (-pi, pi], positive to port. `pass_side`: how it is passed, from our side (see
    `PassSide`). `active`: it has a predictive term this cycle (we act on it: give way, or
    stand on with collision imminent, and it is among the `max_contacts` most urgent).
    `tcpa_s` is inf when the range does not change; `cpa_m` is then the range.
    """

    contact_id: str
    situation: Situation
    role: Role
    pass_side: PassSide
    cpa_m: float
    tcpa_s: float
    range_m: float
    bearing_rel_rad: float
    active: bool
    imminent: bool = False


@dataclass(frozen=True)
class EncounterDecision:
    """What was decided for one contact when its encounter began (held for hysteresis).

    `keep_out_enu_rad`: the direction of the keep-out extension for PORT and STARBOARD, our
    beam on that side when the side was chosen. Held in the world frame so that our own turn
    does not swing the extension round with it; None for ASTERN (it follows the contact's
    bow) and NONE.
    """

    contact_id: str
    situation: Situation
    role: Role
    pass_side: PassSide
    imminent: bool = False
    keep_out_enu_rad: float | None = None
    contact_underway: bool = True  # the contact had a course when this was decided


@dataclass(frozen=True)
class EncounterMemory:
    """The decisions in force, carried between cycles by the caller."""

    decisions: tuple[EncounterDecision, ...] = ()

    def get(self, contact_id: str) -> EncounterDecision | None:
        for decision in self.decisions:
            if decision.contact_id == contact_id:
                return decision
        return None


def cpa_tcpa(
    rel_x_m: float, rel_y_m: float, rel_vx_mps: float, rel_vy_mps: float
) -> tuple[float, float]:
    """(CPA distance, TCPA) of a relative position and velocity under constant velocities.

    TCPA = -(p . v) / |v|^2 (negative once past the closest approach), CPA = |p + v TCPA|.
    With no relative motion the range is constant: TCPA = inf and CPA = the range.
    """
    v2 = rel_vx_mps * rel_vx_mps + rel_vy_mps * rel_vy_mps
    if v2 < MIN_RELATIVE_SPEED_MPS * MIN_RELATIVE_SPEED_MPS:
        return math.hypot(rel_x_m, rel_y_m), math.inf
    tcpa = -(rel_x_m * rel_vx_mps + rel_y_m * rel_vy_mps) / v2
    return math.hypot(rel_x_m + rel_vx_mps * tcpa, rel_y_m + rel_vy_mps * tcpa), tcpa


def keep_out_direction(side: PassSide, own_heading_enu_rad: float) -> float | None:
    """ENU direction of the keep-out extension for a side chosen at this heading.

    PORT (it passes down our port side): we must not go left of it, so the keep-out extends
    along our port beam. STARBOARD: along our starboard beam. ASTERN and NONE: None.
    """
    if side is PassSide.PORT:
        return own_heading_enu_rad + 0.5 * math.pi
    if side is PassSide.STARBOARD:
        return own_heading_enu_rad - 0.5 * math.pi
    return None


def extension_direction(
    decision: EncounterDecision, contact_orientation_enu_rad: float | None
) -> tuple[float, float]:
    """Unit vector from the predicted footprint toward the region we must not enter.

    PORT and STARBOARD: the held beam direction. ASTERN: we must not cross ahead of it, so
    the keep-out extends ahead of its bow. NONE: no extension.
    """
    if decision.keep_out_enu_rad is not None:
        return math.cos(decision.keep_out_enu_rad), math.sin(decision.keep_out_enu_rad)
    if decision.pass_side is PassSide.ASTERN and contact_orientation_enu_rad is not None:
        return math.cos(contact_orientation_enu_rad), math.sin(contact_orientation_enu_rad)
    return 0.0, 0.0


@dataclass(frozen=True)
class ContactRow:
    """One contact's geometry and decision this cycle (what the picture is built from)."""

    contact: MovingContact
    orientation_enu_rad: float | None
    cpa_m: float
    tcpa_s: float
    range_m: float
    bearing_rel_rad: float
    decision: EncounterDecision | None

    @property
    def acts(self) -> bool:
        """We manoeuvre for it: giving way, or standing on with collision imminent."""
        d = self.decision
        return (
            d is not None
            and (d.role is Role.GIVE_WAY or d.imminent)
            and 0.0 <= self.tcpa_s < math.inf
        )


def contact_row(
    own: OwnShip,
    own_velocity: tuple[float, float],
    contact: MovingContact,
    decision: EncounterDecision | None,
    params: MovingParams,
) -> ContactRow:
    """Geometry, then the decision: released (past and opening, or made while the contact
    lay stopped and it is now under way), kept, made, or escalated to imminent."""
    rel_x, rel_y = contact.x_m - own.x_m, contact.y_m - own.y_m
    cpa, tcpa = cpa_tcpa(
        rel_x, rel_y, contact.vx_mps - own_velocity[0], contact.vy_mps - own_velocity[1]
    )
    range_m = math.hypot(rel_x, rel_y)
    orientation = contact.orientation_enu_rad
    brg = bearing_rel(own.x_m, own.y_m, own.heading_enu_rad, contact.x_m, contact.y_m)

    underway = contact.speed_mps >= UNDERWAY_SPEED_MPS and orientation is not None
    if decision is not None and tcpa < 0.0 and range_m - cpa >= params.release_opening_m:
        decision = None  # past the closest approach and opening: the encounter is over
    elif decision is not None and underway and not decision.contact_underway:
        # Decided while it lay stopped (a vessel we come up with, either side): now that it
        # has a course, the rules of its encounter are those of a vessel under way.
        decision = None
    if decision is None and cpa < params.cpa_threshold_m and 0.0 <= tcpa <= params.horizon_s:
        aspect = (
            bearing_rel(contact.x_m, contact.y_m, orientation, own.x_m, own.y_m)
            if orientation is not None
            else 0.0
        )
        situation = classify(brg, aspect, underway)
        side = pass_side(situation, brg)
        decision = EncounterDecision(
            contact.contact_id,
            situation,
            role_of(situation),
            side,
            keep_out_enu_rad=keep_out_direction(side, own.heading_enu_rad),
            contact_underway=underway,
        )
    if (
        decision is not None
        and decision.role is Role.STAND_ON
        and not decision.imminent
        and 0.0 <= tcpa <= params.imminent_tcpa_s
        and cpa < params.imminent_cpa_m
        and (not params.seamanship  # the paper's field needs its lead time to shape a path
             or range_m <= params.imminent_range_m or tcpa <= params.imminent_short_tcpa_s)
    ):
        side = pass_side(decision.situation, brg, imminent=True)
        decision = replace(
            decision,
            imminent=True,
            pass_side=side,
            keep_out_enu_rad=keep_out_direction(side, own.heading_enu_rad),
        )
    return ContactRow(contact, orientation, cpa, tcpa, range_m, brg, decision)


def encounter_of(row: ContactRow, active: bool) -> Encounter:
    """The row as reported: SAFE / NONE when no decision is in force."""
    d = row.decision
    if d is None:
        situation, role, side, imminent = Situation.SAFE, Role.NONE, PassSide.NONE, False
    else:
        situation, role, side, imminent = d.situation, d.role, d.pass_side, d.imminent
    return Encounter(
        row.contact.contact_id,
        situation,
        role,
        side,
        row.cpa_m,
        row.tcpa_s,
        row.range_m,
        row.bearing_rel_rad,
        active,
        imminent,
    )
