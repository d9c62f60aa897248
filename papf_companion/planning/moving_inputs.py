"""What the moving-obstacle picture is built from: a tracked vessel and the tunables.

`MovingContact` is one vessel as the planner takes it (local ENU position and velocity, hull
size, heading if reported); `MovingParams` the `contacts:` section of the service config
(the picture, the COLREGs encounters and the seamanship layer). Both are checked when made,
so a bad track or setting is refused by name before a plan is built on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from papf_companion.planning.colregs import UNDERWAY_SPEED_MPS
from papf_companion.planning.traffic import SeamanshipParams


@dataclass(frozen=True)
class MovingContact:
    """A tracked vessel in local ENU: position, velocity and hull size.

    `heading_enu_rad` None means "use the course" (the velocity's direction); a contact with
    neither a heading nor a speed of at least `UNDERWAY_SPEED_MPS` has no known orientation,
    and its footprint is a square that covers the hull at any orientation.
    """

    contact_id: str
    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float
    length_m: float
    beam_m: float
    heading_enu_rad: float | None = None

    def __post_init__(self) -> None:
        for name in ("x_m", "y_m", "vx_mps", "vy_mps", "length_m", "beam_m"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(
                    f"contact {self.contact_id!r}: {name} must be finite, got {value!r}; "
                    "drop the contact or fix its track"
                )
        for name in ("length_m", "beam_m"):
            if not getattr(self, name) > 0.0:
                raise ValueError(
                    f"contact {self.contact_id!r}: {name} must be > 0, got "
                    f"{getattr(self, name)!r}; use a default hull size when none is reported"
                )
        if self.heading_enu_rad is not None and not math.isfinite(self.heading_enu_rad):
            raise ValueError(
                f"contact {self.contact_id!r}: heading_enu_rad must be finite or None (use "
                f"the course), got {self.heading_enu_rad!r}"
            )

    @property
    def speed_mps(self) -> float:
        return math.hypot(self.vx_mps, self.vy_mps)

    @property
    def orientation_enu_rad(self) -> float | None:
        """The hull's axis: the heading, else the course when underway, else unknown."""
        if self.heading_enu_rad is not None:
            return self.heading_enu_rad
        if self.speed_mps >= UNDERWAY_SPEED_MPS:
            return math.atan2(self.vy_mps, self.vx_mps)
        return None


@dataclass(frozen=True)
class MovingParams:
    """Tunables of the moving-obstacle picture. Distances centre to centre unless stated."""

    # Hull-to-hull distance to keep: the footprint is the hull grown by this (own ship = point).
    safety_margin_m: float = 15.0
    # Encounters whose closest approach is further ahead than this are ignored.
    horizon_s: float = 300.0
    # An encounter starts when the predicted CPA is below this (and 0 <= TCPA <= horizon).
    cpa_threshold_m: float = 60.0
    # Priority by TCPA: at most this many contacts get a predictive term.
    max_contacts: int = 8
    # Collision imminent (a stand-on vessel acts, rule 17(b)): 0 <= TCPA <= this and CPA < ...
    imminent_tcpa_s: float = 60.0
    imminent_cpa_m: float = 25.0
    # ... and the range is down to this (centres): rule 17(a) holds the course and speed until
    # the give-way vessel alone cannot avoid the collision, a matter of room, not only of time:
    # at 1.5 m/s closing, 60 s of TCPA is still 90 m, room enough for it to act. A fast vessel
    # leaves too little time at that range: within `imminent_short_tcpa_s` at any range.
    imminent_range_m: float = 55.0
    imminent_short_tcpa_s: float = 30.0
    # Hysteresis: a decision holds until past the CPA with the range opened by this much.
    release_opening_m: float = 20.0
    # Length of the keep-out extension of the predicted footprint on the forbidden side.
    keep_out_m: float = 100.0
    # Seamanship (planning/seamanship.py): explicit give-way / stand-on manoeuvres with speed
    # as an avoidance action, in place of the predictive field on vessels. Off: the paper's
    # moving-obstacle prediction as before.
    seamanship: bool = True
    cpa_clear_m: float = 45.0  # give-way CPA counted clear at half the hull diagonal + this
    resume_extra_m: float = 60.0  # the goal course is resumed at a CPA this much larger
    action_tcpa_s: float = 240.0  # give-way action starts at this TCPA (or sooner)
    min_alteration_deg: float = 30.0  # the least alteration of course (rule 8: apparent)
    max_alteration_deg: float = 90.0
    shadow_rel_speed_mps: float = 0.4  # slower relative motion inside the clear CPA: shadowing
    slow_contact_mps: float = 0.5  # slower vessels are avoided like islands (no COLREGs)
    slow_sweep_s: float = 60.0  # ... on their footprint swept along this much of their track

    def seamanship_params(self) -> SeamanshipParams:
        """The seamanship layer's view of these parameters."""
        return SeamanshipParams(
            enabled=self.seamanship,
            safety_margin_m=self.safety_margin_m,
            cpa_clear_m=self.cpa_clear_m,
            resume_extra_m=self.resume_extra_m,
            action_tcpa_s=self.action_tcpa_s,
            horizon_s=self.horizon_s,
            min_alteration_rad=math.radians(self.min_alteration_deg),
            max_alteration_rad=math.radians(self.max_alteration_deg),
            shadow_rel_speed_mps=self.shadow_rel_speed_mps,
            slow_contact_mps=self.slow_contact_mps,
        )

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "seamanship":
                if not isinstance(value, bool):
                    raise ValueError(f"moving parameter seamanship must be true or false, "
                                     f"got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"moving parameter {f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"moving parameter {f.name} must be finite, got {value!r}")
        for name in ("horizon_s", "cpa_threshold_m", "imminent_tcpa_s", "imminent_cpa_m",
                     "imminent_range_m", "imminent_short_tcpa_s"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"moving parameter {name} must be > 0, got {getattr(self, name)}")
        for name in ("cpa_clear_m", "action_tcpa_s", "shadow_rel_speed_mps", "slow_sweep_s"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"moving parameter {name} must be > 0, got {getattr(self, name)}")
        if not 0.0 < self.min_alteration_deg <= self.max_alteration_deg <= 150.0:
            raise ValueError(
                "moving parameters need 0 < min_alteration_deg <= max_alteration_deg <= 150, "
                f"got {self.min_alteration_deg} and {self.max_alteration_deg}")
        for name in ("safety_margin_m", "release_opening_m", "keep_out_m", "resume_extra_m",
                     "slow_contact_mps"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"moving parameter {name} must be >= 0, got {getattr(self, name)}")
        if not isinstance(self.max_contacts, int) or self.max_contacts < 1:
            raise ValueError(
                f"moving parameter max_contacts must be a whole number >= 1, got "
                f"{self.max_contacts!r}"
            )
        if self.imminent_tcpa_s > self.horizon_s:
            raise ValueError(
                f"moving parameter imminent_tcpa_s ({self.imminent_tcpa_s}) must be <= "
                f"horizon_s ({self.horizon_s})"
            )
        if self.imminent_short_tcpa_s > self.imminent_tcpa_s:
            raise ValueError(
                f"moving parameter imminent_short_tcpa_s ({self.imminent_short_tcpa_s}) must be "
                f"<= imminent_tcpa_s ({self.imminent_tcpa_s})"
            )
        if self.imminent_cpa_m > self.cpa_threshold_m:
            raise ValueError(
                f"moving parameter imminent_cpa_m ({self.imminent_cpa_m}) must be <= "
                f"cpa_threshold_m ({self.cpa_threshold_m})"
            )

