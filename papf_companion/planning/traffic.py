"""The traffic as the seamanship layer sees it: one plain record per tracked vessel.

`moving_obstacles` builds a `Traffic` each cycle (the contacts' kinematics, hull sizes and the
COLREGs decision held for each) and hands it to the planner together with the footprints, so
that `plan` can reason about velocities (speed as an avoidance action, course alterations
judged by the CPA they give) and not only about shapes. Plain data, no dependencies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class SeamanshipParams:
    """The tunables of the seamanship layer (taken from `MovingParams`). See docs/planner.md."""

    enabled: bool = True
    safety_margin_m: float = 15.0  # hull-to-hull distance to keep (as the footprints)
    cpa_clear_m: float = 45.0  # a give-way CPA counts as clear at hull + this (centre distance)
    resume_extra_m: float = 60.0  # hysteresis: resume the goal course at a CPA this much larger
    action_tcpa_s: float = 240.0  # give-way action starts at this TCPA (rule 8: early)
    horizon_s: float = 300.0
    min_alteration_rad: float = math.radians(30.0)  # rule 8: an alteration readily apparent
    max_alteration_rad: float = math.radians(90.0)
    alteration_step_rad: float = math.radians(10.0)
    relax_margin_m: float = 20.0  # a milder action replaces the held one when it clears by this
    shadow_rel_speed_mps: float = 0.4  # slower relative motion within the clear CPA: shadowing
    slow_contact_mps: float = 0.5  # slower contacts are charted like islands (no COLREGs sweep)


@dataclass(frozen=True)
class TrafficContact:
    """One vessel: kinematics (local ENU), hull, and the COLREGs decision held for it.

    `situation`, `role` and `pass_side` are the values of `colregs.Situation`, `Role` and
    `PassSide` held for the vessel ("safe", "none", "none" without an encounter).
    """

    contact_id: str
    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float
    half_diagonal_m: float  # half the hull's diagonal: the hull fits in this circle
    situation: str = "safe"
    role: str = "none"
    pass_side: str = "none"
    imminent: bool = False

    @property
    def speed_mps(self) -> float:
        return math.hypot(self.vx_mps, self.vy_mps)


@dataclass(frozen=True)
class Traffic:
    """All the vessels of one cycle and the parameters to judge them by."""

    contacts: tuple[TrafficContact, ...] = ()
    params: SeamanshipParams = SeamanshipParams()
