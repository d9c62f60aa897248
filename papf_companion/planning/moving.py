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

The parts: `moving_inputs.py` (the contact and the parameters), `encounters.py` (closest
approach and the decisions), `footprints.py` (the hull and keep-out geometry); this module
puts them together into the `MovingPicture`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from papf_companion.planning.encounters import (
    ContactRow,
    Encounter,
    EncounterMemory,
    contact_row,
    encounter_of,
    extension_direction,
)
from papf_companion.planning.footprints import Corners, corner_points, keep_out_polygons
from papf_companion.planning.moving_inputs import MovingContact, MovingParams
from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.planning.step_types import OwnShip
from papf_companion.planning.traffic import Traffic, TrafficContact

_EMPTY = ObstacleSet([])


@dataclass(frozen=True)
class MovingPicture:
    """The planner's view of the traffic for one step, and why."""

    current: ObstacleSet  # footprints now: repulsive field
    predicted: ObstacleSet  # shaped footprints at TCPA of the active contacts: predictive field
    encounters: tuple[Encounter, ...]  # one per contact, in the order given
    traffic: Traffic | None = None  # PlannerInputs.traffic (`params.enabled`: the layer on)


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
    rows: list[ContactRow] = []
    seen: set[str] = set()
    for contact in contacts:
        if contact.contact_id in seen:
            raise ValueError(
                f"contact id {contact.contact_id!r} appears twice; give each vessel one track"
            )
        seen.add(contact.contact_id)
        rows.append(contact_row(own, own_velocity_xy_mps, contact,
                                prior.get(contact.contact_id), params))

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
    encounters = tuple(encounter_of(r, i in active) for i, r in enumerate(rows))
    kept = tuple(r.decision for r in rows if r.decision is not None)
    return MovingPicture(current, predicted, encounters, traffic), EncounterMemory(kept)


def _swept(rows: list[ContactRow], params: MovingParams) -> ObstacleSet:
    """Slow vessels' footprints now, swept along `slow_sweep_s` of their track: where they
    will be while we pass, for the predictive field as on an island."""
    corners = np.array([corner_points(r.contact.x_m, r.contact.y_m, r.orientation_enu_rad,
                                       r.contact.length_m, r.contact.beam_m,
                                       params.safety_margin_m) for r in rows])
    sweep = np.array([(r.contact.vx_mps * params.slow_sweep_s,
                       r.contact.vy_mps * params.slow_sweep_s) for r in rows])
    polygons = keep_out_polygons(corners, sweep)
    return ObstacleSet.from_valid(polygons, [r.contact.contact_id for r in rows])


def _traffic(rows: list[ContactRow], params: MovingParams) -> Traffic:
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


def _footprints(rows: list[ContactRow], margin_m: float) -> ObstacleSet:
    if not rows:
        return _EMPTY
    corners = np.array(
        [
            corner_points(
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


def _predicted(rows: list[ContactRow], params: MovingParams) -> ObstacleSet:
    """The footprints at min(TCPA, horizon), extended on the side we must not pass."""
    if not rows:
        return _EMPTY
    points: list[Corners] = []
    extensions: list[tuple[float, float]] = []
    for row in rows:
        c = row.contact
        t_s = min(row.tcpa_s, params.horizon_s)
        points.append(corner_points(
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


