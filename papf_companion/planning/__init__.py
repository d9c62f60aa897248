"""The PAPF planner: pure functions, no I/O, no clock, no logging.

`plan(inputs, params, memory) -> (output, memory)` is the one entry point; the variants of the
paper (TAPF, AL, AL+VA, PAPF) are switches in `PlannerParams`, not separate planners.
"""

from papf_companion.planning.obstacles import ObstacleSet, circle_polygon
from papf_companion.planning.params import PlannerParams, Variant
from papf_companion.planning.planner import plan
from papf_companion.planning.step_types import (
    Goal,
    OwnShip,
    PlannerInputs,
    PlannerMemory,
    PlannerOutput,
    Status,
)

__all__ = [
    "Goal",
    "ObstacleSet",
    "OwnShip",
    "PlannerInputs",
    "PlannerMemory",
    "PlannerOutput",
    "PlannerParams",
    "Status",
    "Variant",
    "circle_polygon",
    "plan",
]
