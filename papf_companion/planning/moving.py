"""Moving obstacles: each tracked vessel becomes two obstacles for one planner step.

* `current`: its hull now, a length x beam rectangle along its heading (or course), grown by
  the safety margin. The planner puts the repulsive field (eqs 2-3) on it: the last-moment
  safety net, which acts for every contact, stand-on ones included.
* `predicted`: the same footprint where the contact will be at the time of closest approach
  (TCPA), extended on the side we must not pass (the COLREGs decision). The planner puts the
  predictive field (eqs 8-10) on it, so the boat steers round the meeting point long before
  the two are close (the paper's moving-obstacle prediction).

Pure: no I/O, no clock. The decisions that must persist across cycles (the situation and the
side, for hysteresis) are returned in `EncounterMemory` and handed back by the caller.
See docs/planner.md, "Moving obstacles and COLREGs", for the equations.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace

import numpy as np
import shapely
from shapely.geometry import Polygon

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
from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.planning.step_types import OwnShip
from papf_companion.planning.traffic import SeamanshipParams, Traffic, TrafficContact

# Below this relative speed the range does not change: no closest approach to predict.
MIN_RELATIVE_SPEED_MPS = 1e-3
_EMPTY = ObstacleSet([])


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
        for name in ("horizon_s", "cpa_threshold_m", "imminent_tcpa_s", "imminent_cpa_m"):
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
        if self.imminent_cpa_m > self.cpa_threshold_m:
            raise ValueError(
                f"moving parameter imminent_cpa_m ({self.imminent_cpa_m}) must be <= "
                f"cpa_threshold_m ({self.cpa_threshold_m})"
            )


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
    reference_course_enu_rad: float | None = None  # our heading when it began (stand-on)


@dataclass(frozen=True)
class EncounterMemory:
    """The decisions in force, carried between cycles by the caller."""

    decisions: tuple[EncounterDecision, ...] = ()

    def get(self, contact_id: str) -> EncounterDecision | None:
        for decision in self.decisions:
            if decision.contact_id == contact_id:
                return decision
        return None


@dataclass(frozen=True)
class MovingPicture:
    """The planner's view of the traffic for one step, and why."""

    current: ObstacleSet  # footprints now: repulsive field
    predicted: ObstacleSet  # shaped footprints at TCPA of the active contacts: predictive field
    encounters: tuple[Encounter, ...]  # one per contact, in the order given
    traffic: Traffic | None = None  # PlannerInputs.traffic (`params.enabled`: the layer on)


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


def footprint_corners(
    x_m: float,
    y_m: float,
    orientation_enu_rad: float | None,
    length_m: float,
    beam_m: float,
    margin_m: float,
) -> np.ndarray:
    """(4, 2) corners, counter-clockwise, of the hull rectangle grown by the margin.

    The growth has mitred corners (the corners lie margin * sqrt 2 out): four vertices keep the
    per-step geometry cheap and err on the safe side. Unknown orientation: a square whose
    inscribed circle holds the hull at any orientation, grown by the margin.
    """
    return np.array(
        _corner_points(x_m, y_m, orientation_enu_rad, length_m, beam_m, margin_m))


_Corners = tuple[tuple[float, float], tuple[float, float], tuple[float, float],
                 tuple[float, float]]


def _corner_points(x_m: float, y_m: float, orientation_enu_rad: float | None, length_m: float,
                   beam_m: float, margin_m: float) -> _Corners:
    """`footprint_corners` as plain tuples: the cycle puts every contact's in one array."""
    if orientation_enu_rad is None:
        half_l = half_b = 0.5 * math.hypot(length_m, beam_m) + margin_m
        c, s = 1.0, 0.0
    else:
        half_l, half_b = 0.5 * length_m + margin_m, 0.5 * beam_m + margin_m
        c, s = math.cos(orientation_enu_rad), math.sin(orientation_enu_rad)
    ax, ay = half_l * c, half_l * s  # along the hull
    bx, by = -half_b * s, half_b * c  # toward its port side
    return (
        (x_m - ax - bx, y_m - ay - by),
        (x_m + ax - bx, y_m + ay - by),
        (x_m + ax + bx, y_m + ay + by),
        (x_m - ax + bx, y_m - ay + by),
    )


def keep_out_polygons(corners: np.ndarray, extensions_xy_m: np.ndarray) -> list[Polygon]:
    """Each footprint swept along its extension vector: the convex hull of it and its copy.

    `corners` (N, 4, 2), `extensions_xy_m` (N, 2); one vectorised shapely call for all N.
    Each footprint's eight points go in as one line string: GEOS takes the hull of the same
    coordinates in the same order as from a multipoint (the same polygon, vertex for vertex),
    and one geometry per footprint is half the cost of building eight points.
    """
    swept = np.concatenate((corners, corners + extensions_xy_m[:, None, :]), axis=1)
    return list(shapely.convex_hull(shapely.linestrings(swept)))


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
class _Row:
    """One contact's geometry and decision this cycle (internal)."""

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


def moving_obstacles(
    own: OwnShip,
    own_velocity_xy_mps: tuple[float, float],
    contacts: Sequence[MovingContact],
    params: MovingParams,
    memory: EncounterMemory | None,
) -> tuple[MovingPicture, EncounterMemory]:
    """The moving-obstacle picture for one cycle, and the decisions to carry to the next.

    Raises ValueError (naming the field) on a non-finite own ship or velocity, or on two
    contacts with the same id: the caller's data is wrong, and a plan on it would be too.
    """
    _check_own(own, own_velocity_xy_mps)
    memory = memory or EncounterMemory()
    prior = {d.contact_id: d for d in memory.decisions}
    rows: list[_Row] = []
    seen: set[str] = set()
    for contact in contacts:
        if contact.contact_id in seen:
            raise ValueError(
                f"contact id {contact.contact_id!r} appears twice; give each vessel one track"
            )
        seen.add(contact.contact_id)
        rows.append(_row(own, own_velocity_xy_mps, contact, prior.get(contact.contact_id), params))

    acting = sorted((i for i, r in enumerate(rows) if r.acts), key=lambda i: rows[i].tcpa_s)
    active = set(acting[: params.max_contacts])

    current = _footprints(rows, params.safety_margin_m)
    # Always built: the failsafes judge who is closing by it even with the layer off.
    traffic = _traffic(rows, params)
    if params.seamanship:
        # The manoeuvres come from the seamanship layer; the predictive field is kept only
        # for vessels too slow to have a course, on their footprints now, as on an island.
        slow = [r for r in rows if r.contact.speed_mps < params.slow_contact_mps]
        predicted = _swept(slow, params) if slow else ObstacleSet([])
    else:
        predicted = _predicted([rows[i] for i in sorted(active)], params)
    encounters = tuple(_encounter(r, i in active) for i, r in enumerate(rows))
    kept = tuple(r.decision for r in rows if r.decision is not None)
    return MovingPicture(current, predicted, encounters, traffic), EncounterMemory(kept)


def _swept(rows: list[_Row], params: MovingParams) -> ObstacleSet:
    """Slow vessels' footprints now, swept along `slow_sweep_s` of their track: where they
    will be while we pass, for the predictive field as on an island."""
    corners = np.array([_corner_points(r.contact.x_m, r.contact.y_m, r.orientation_enu_rad,
                                       r.contact.length_m, r.contact.beam_m,
                                       params.safety_margin_m) for r in rows])
    sweep = np.array([(r.contact.vx_mps * params.slow_sweep_s,
                       r.contact.vy_mps * params.slow_sweep_s) for r in rows])
    polygons = keep_out_polygons(corners, sweep)
    return ObstacleSet.from_valid(polygons, [r.contact.contact_id for r in rows])


def _traffic(rows: list[_Row], params: MovingParams) -> Traffic:
    """The vessels' kinematics and held decisions, for the seamanship layer."""
    out = []
    for r in rows:
        c, d = r.contact, r.decision
        out.append(TrafficContact(
            c.contact_id, c.x_m, c.y_m, c.vx_mps, c.vy_mps,
            0.5 * math.hypot(c.length_m, c.beam_m),
            situation=d.situation.value if d is not None else "safe",
            role=d.role.value if d is not None else "none",
            pass_side=d.pass_side.value if d is not None else "none",
            imminent=d.imminent if d is not None else False,
            reference_course_enu_rad=d.reference_course_enu_rad if d is not None else None,
        ))
    return Traffic(tuple(out), params.seamanship_params())


def _check_own(own: OwnShip, velocity: tuple[float, float]) -> None:
    for name, value in (
        ("own.x_m", own.x_m),
        ("own.y_m", own.y_m),
        ("own.heading_enu_rad", own.heading_enu_rad),
        ("own_velocity_xy_mps[0]", velocity[0]),
        ("own_velocity_xy_mps[1]", velocity[1]),
    ):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}; wait for a valid estimate")


def _row(
    own: OwnShip,
    own_velocity: tuple[float, float],
    contact: MovingContact,
    decision: EncounterDecision | None,
    params: MovingParams,
) -> _Row:
    """Geometry, then the decision: released, kept, made, or escalated to imminent."""
    rel_x, rel_y = contact.x_m - own.x_m, contact.y_m - own.y_m
    cpa, tcpa = cpa_tcpa(
        rel_x, rel_y, contact.vx_mps - own_velocity[0], contact.vy_mps - own_velocity[1]
    )
    range_m = math.hypot(rel_x, rel_y)
    orientation = contact.orientation_enu_rad
    brg = bearing_rel(own.x_m, own.y_m, own.heading_enu_rad, contact.x_m, contact.y_m)

    if decision is not None and tcpa < 0.0 and range_m - cpa >= params.release_opening_m:
        decision = None  # past the closest approach and opening: the encounter is over
    elif decision is None and cpa < params.cpa_threshold_m and 0.0 <= tcpa <= params.horizon_s:
        underway = contact.speed_mps >= UNDERWAY_SPEED_MPS and orientation is not None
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
            reference_course_enu_rad=own.heading_enu_rad,
        )
    if (
        decision is not None
        and decision.role is Role.STAND_ON
        and not decision.imminent
        and 0.0 <= tcpa <= params.imminent_tcpa_s
        and cpa < params.imminent_cpa_m
    ):
        side = pass_side(decision.situation, brg, imminent=True)
        decision = replace(
            decision,
            imminent=True,
            pass_side=side,
            keep_out_enu_rad=keep_out_direction(side, own.heading_enu_rad),
        )
    return _Row(contact, orientation, cpa, tcpa, range_m, brg, decision)


def _footprints(rows: list[_Row], margin_m: float) -> ObstacleSet:
    if not rows:
        return _EMPTY
    corners = np.array(
        [
            _corner_points(
                r.contact.x_m,
                r.contact.y_m,
                r.orientation_enu_rad,
                r.contact.length_m,
                r.contact.beam_m,
                margin_m,
            )
            for r in rows
        ]
    )
    polygons = list(shapely.polygons(corners))
    return ObstacleSet.from_valid(polygons, [r.contact.contact_id for r in rows], corners)


def _predicted(rows: list[_Row], params: MovingParams) -> ObstacleSet:
    """The footprints at min(TCPA, horizon), extended on the side we must not pass."""
    if not rows:
        return _EMPTY
    points: list[_Corners] = []
    extensions: list[tuple[float, float]] = []
    for row in rows:
        c = row.contact
        t_s = min(row.tcpa_s, params.horizon_s)
        points.append(_corner_points(
            c.x_m + c.vx_mps * t_s,
            c.y_m + c.vy_mps * t_s,
            row.orientation_enu_rad,
            c.length_m,
            c.beam_m,
            params.safety_margin_m,
        ))
        if row.decision is not None:
            ux, uy = extension_direction(row.decision, row.orientation_enu_rad)
            extensions.append((ux * params.keep_out_m, uy * params.keep_out_m))
        else:
            extensions.append((0.0, 0.0))
    polygons = keep_out_polygons(np.array(points), np.array(extensions))
    return ObstacleSet.from_valid(polygons, [r.contact.contact_id for r in rows])


def _encounter(row: _Row, active: bool) -> Encounter:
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
