"""Planner parameters: one frozen dataclass, SI units in every name.

The paper's four planners are one planner with three switches (`angle_limit`,
`velocity_adjustment`, `predictive`); `PlannerParams.for_variant` sets them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from enum import StrEnum


class Variant(StrEnum):
    """The paper's planners: traditional APF, +angle limit, +velocity adjustment, predictive."""

    TAPF = "tapf"
    AL = "al"
    AL_VA = "al_va"
    PAPF = "papf"


MAX_REP_GOAL_EXPONENT = 4.0  # n in d^n; the paper's n is small, and d^n must stay finite

_SWITCHES: dict[Variant, tuple[bool, bool, bool]] = {
    Variant.TAPF: (False, False, False),
    Variant.AL: (True, False, False),
    Variant.AL_VA: (True, True, False),
    Variant.PAPF: (True, True, True),
}


@dataclass(frozen=True)
class PlannerParams:
    """Every tunable of the planner. Defaults describe a 3 m USV cruising at 2 m/s."""

    # Switches (the variant).
    angle_limit: bool = True
    velocity_adjustment: bool = True
    predictive: bool = True
    # Time step of one planner cycle (the paper's sampling period).
    dt_s: float = 0.2
    # Attractive field, eq 1: parabolic within d_g, conic beyond.
    k_att: float = 1.0  # force per metre of goal distance (parabolic part)
    d_goal_parabolic_m: float = 20.0  # d_g
    # Repulsive field, eq 2: acts within d_o of an obstacle outline.
    k_rep: float = 200.0
    d_rep_m: float = 25.0  # d_o
    rep_goal_exponent: float = 1.0  # n in d(q, q_g)^n
    # Predictive field, eqs 8-10.
    # d_prd is "far wider" than d_o (the paper): 2.4 d_o, 30 s of travel at cruise speed.
    # K_prd = e * K_att * d_g: head-on at rho = d_prd the lateral push equals the far-field pull.
    k_prd: float = 54.4
    d_prd_m: float = 60.0  # d_prd: e-folding distance of the predictive potential
    # Angle limit, eqs 5-7: the per-step turn limit is turn_rate_max * dt.
    turn_rate_max_radps: float = math.radians(20.0)
    # Velocity adjustment, Algorithm 1.
    va_theta1_rad: float = math.radians(5.0)  # |turn| <= theta1: accelerate to v_max
    va_theta2_rad: float = math.radians(30.0)  # <= theta2: regress to v_c; beyond: v_min
    cruise_speed_mps: float = 2.0  # V_c; also the constant speed without VA
    max_speed_mps: float = 3.5  # V_max (paper: 1.5-2 V_c)
    min_speed_mps: float = 1.2  # V_min (paper: 0.5-0.7 V_c)
    accel_mps2: float = 0.5
    decel_mps2: float = 1.0
    # Goal handling and progress watchdog.
    goal_clearance_m: float = 0.5  # a goal nearer than this to an obstacle is unreachable
    stall_window_s: float = 90.0  # no progress for this long -> STALLED (local minimum)
    stall_progress_m: float = 2.0  # what counts as progress towards the goal
    force_epsilon: float = 1e-9  # |F| below this is a vanished gradient (local minimum)

    @classmethod
    def for_variant(cls, variant: Variant | str, **overrides: float | bool) -> PlannerParams:
        """Parameters for one of the paper's variants, other fields as given or default."""
        return cls(**overrides).with_variant(variant)  # type: ignore[arg-type]

    def with_variant(self, variant: Variant | str) -> PlannerParams:
        al, va, prd = _SWITCHES[Variant(variant)]
        return replace(self, angle_limit=al, velocity_adjustment=va, predictive=prd)

    @property
    def variant(self) -> Variant | None:
        """The paper variant these switches match, if any."""
        for variant, switches in _SWITCHES.items():
            if switches == (self.angle_limit, self.velocity_adjustment, self.predictive):
                return variant
        return None

    @property
    def max_turn_per_step_rad(self) -> float:
        """Eq 5b: the angle limit is the turn-rate limit times the sampling period."""
        return self.turn_rate_max_radps * self.dt_s

    @property
    def stall_window_steps(self) -> int:
        return max(1, round(self.stall_window_s / self.dt_s))

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool):
                continue
            if not math.isfinite(value):
                raise ValueError(f"planner parameter {f.name} must be finite, got {value!r}")
        positive = (
            "dt_s",
            "k_att",
            "d_goal_parabolic_m",
            "d_rep_m",
            "d_prd_m",
            "turn_rate_max_radps",
            "cruise_speed_mps",
            "max_speed_mps",
            "min_speed_mps",
            "accel_mps2",
            "decel_mps2",
            "stall_window_s",
            "stall_progress_m",
            "force_epsilon",
        )
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"planner parameter {name} must be > 0, got {getattr(self, name)}")
        for name in ("k_rep", "k_prd", "rep_goal_exponent", "goal_clearance_m"):
            if getattr(self, name) < 0.0:
                raise ValueError(
                    f"planner parameter {name} must be >= 0, got {getattr(self, name)}"
                )
        if self.rep_goal_exponent > MAX_REP_GOAL_EXPONENT:
            raise ValueError(
                f"planner parameter rep_goal_exponent must be <= {MAX_REP_GOAL_EXPONENT:g} "
                f"(d^n overflows beyond), got {self.rep_goal_exponent}"
            )
        if not 0.0 <= self.va_theta1_rad <= self.va_theta2_rad <= math.pi:
            raise ValueError(
                "planner parameters need 0 <= va_theta1_rad <= va_theta2_rad <= pi, got "
                f"{self.va_theta1_rad} and {self.va_theta2_rad}"
            )
        if not self.min_speed_mps <= self.cruise_speed_mps <= self.max_speed_mps:
            raise ValueError(
                "planner parameters need min_speed_mps <= cruise_speed_mps <= max_speed_mps, got "
                f"{self.min_speed_mps}, {self.cruise_speed_mps}, {self.max_speed_mps}"
            )
