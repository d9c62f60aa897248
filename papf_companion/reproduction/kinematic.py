"""The paper's kinematic loop: the vehicle follows the commanded heading and speed exactly.

Used by `plan` and `reproduce` to compare the planner variants without vehicle dynamics, as
the paper does. The loop is pure apart from the planner it folds over.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import shapely

from papf_companion.planning import (
    Goal,
    ObstacleSet,
    OwnShip,
    PlannerInputs,
    PlannerMemory,
    PlannerOutput,
    PlannerParams,
    Status,
    plan,
)
from papf_companion.planning.angles import wrap_pi

REVERSAL_MIN_TURN_RAD = 1e-6  # turns smaller than this do not count as a direction
SETTLE_S = 10.0  # the first seconds of a run, when the vehicle first swings onto its course
STEP_CAP = "step_cap"  # run status when the step cap ends a run (not a planner status)


@dataclass(frozen=True)
class RunMetrics:
    reached: bool
    status: str
    reason: str
    steps: int
    time_s: float
    path_length_m: float
    max_turn_deg_per_step: float
    max_turn_deg_per_step_after_10s: float
    total_heading_change_deg: float
    heading_reversals: int
    min_clearance_m: float
    mean_speed_mps: float

    def as_dict(self) -> dict[str, object]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class Run:
    """A finished run: the path (x, y, heading, speed per step) and its metrics."""

    xy_m: np.ndarray  # (steps + 1, 2)
    heading_enu_rad: np.ndarray  # (steps + 1,)
    speed_mps: np.ndarray  # (steps + 1,)
    metrics: RunMetrics
    outputs: list[PlannerOutput] = field(repr=False, default_factory=list)


def run_kinematic(
    start: OwnShip,
    goal: Goal,
    obstacles: ObstacleSet,
    params: PlannerParams,
    max_steps: int,
    keep_outputs: bool = False,
) -> Run:
    """Step the planner until it reports anything but OK, or `max_steps` is reached."""
    own = start
    memory = PlannerMemory()
    xs, ys, hs, vs = [own.x_m], [own.y_m], [own.heading_enu_rad], [own.speed_mps]
    outputs: list[PlannerOutput] = []
    status, reason = Status.OK.value, ""
    steps = 0
    while steps < max_steps:
        out, memory = plan(PlannerInputs(own, goal, obstacles), params, memory)
        if keep_outputs:
            outputs.append(out)
        status, reason = out.status.value, out.reason
        if out.status is not Status.OK:
            break
        dist = out.speed_mps * params.dt_s
        own = OwnShip(
            own.x_m + dist * math.cos(out.heading_enu_rad),
            own.y_m + dist * math.sin(out.heading_enu_rad),
            out.heading_enu_rad,
            out.speed_mps,
        )
        steps += 1
        xs.append(own.x_m)
        ys.append(own.y_m)
        hs.append(own.heading_enu_rad)
        vs.append(own.speed_mps)
    else:
        reason = f"step cap of {max_steps} reached"
        status = STEP_CAP
    xy = np.column_stack((xs, ys))
    headings = np.asarray(hs)
    metrics = _metrics(xy, headings, np.asarray(vs), obstacles, params, steps, status, reason)
    return Run(xy, headings, np.asarray(vs), metrics, outputs)


def _metrics(
    xy: np.ndarray,
    headings: np.ndarray,
    speeds: np.ndarray,
    obstacles: ObstacleSet,
    params: PlannerParams,
    steps: int,
    status: str,
    reason: str,
) -> RunMetrics:
    seg = np.diff(xy, axis=0)
    length = float(np.hypot(seg[:, 0], seg[:, 1]).sum())
    turns = np.array([wrap_pi(b - a) for a, b in itertools.pairwise(headings)])
    max_turn = float(np.degrees(np.abs(turns).max())) if turns.size else 0.0
    settled = turns[round(SETTLE_S / params.dt_s) :]
    max_turn_settled = float(np.degrees(np.abs(settled).max())) if settled.size else 0.0
    total_turn = float(np.degrees(np.abs(turns).sum())) if turns.size else 0.0
    signs = np.sign(turns[np.abs(turns) > REVERSAL_MIN_TURN_RAD])
    reversals = int(np.count_nonzero(signs[1:] != signs[:-1])) if signs.size > 1 else 0
    if len(obstacles):
        path = shapely.LineString(xy) if len(xy) > 1 else shapely.Point(xy[0])
        clearance = float(min(path.distance(p) for p in obstacles.polygons))
    else:
        clearance = math.inf
    return RunMetrics(
        reached=status == Status.REACHED.value,
        status=status,
        reason=reason,
        steps=steps,
        time_s=steps * params.dt_s,
        path_length_m=length,
        max_turn_deg_per_step=max_turn,
        max_turn_deg_per_step_after_10s=max_turn_settled,
        total_heading_change_deg=total_turn,
        heading_reversals=reversals,
        min_clearance_m=clearance,
        mean_speed_mps=length / (steps * params.dt_s) if steps else 0.0,
    )


def aggregate_metrics(metrics: list[RunMetrics]) -> dict[str, object]:
    """One set of metrics for several runs (one per goal): totals, extremes, all-reached."""
    if len(metrics) == 1:
        return metrics[0].as_dict()
    failed = [m for m in metrics if not m.reached]
    total_time = sum(m.time_s for m in metrics)
    total_length = sum(m.path_length_m for m in metrics)
    return {
        "reached": not failed,
        "status": "reached" if not failed else failed[0].status,
        "reason": f"{len(metrics) - len(failed)} of {len(metrics)} goals reached",
        "steps": sum(m.steps for m in metrics),
        "time_s": total_time,
        "path_length_m": total_length,
        "max_turn_deg_per_step": max(m.max_turn_deg_per_step for m in metrics),
        "max_turn_deg_per_step_after_10s": max(m.max_turn_deg_per_step_after_10s for m in metrics),
        "total_heading_change_deg": sum(m.total_heading_change_deg for m in metrics),
        "heading_reversals": sum(m.heading_reversals for m in metrics),
        "min_clearance_m": min(m.min_clearance_m for m in metrics),
        "mean_speed_mps": total_length / total_time if total_time else 0.0,
    }
