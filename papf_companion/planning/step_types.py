"""What one planner step takes, hands back, and carries to the next: frozen records.

`plan` (planner.py) reads `PlannerInputs` and the step before's `PlannerMemory` and returns
a `PlannerOutput` with the memory for the next step; the safety layer keys on `Status`.
Plain data, so the moving picture, the guidance pieces and the tests can name them without
pulling in the step itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

from papf_companion.planning.channel import ChannelAdvice, ChannelSet
from papf_companion.planning.forces import ForceTerms
from papf_companion.planning.limits import SpeedBand
from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.planning.seamanship import Advice, SeamanshipMemory
from papf_companion.planning.traffic import Traffic


class Status(StrEnum):
    """What the caller should do with the output (the safety layer keys on this)."""

    OK = "ok"  # steer the heading at the speed
    REACHED = "reached"  # within the goal's acceptance radius: stop or take the next goal
    STALLED = "stalled"  # local minimum or no progress: hold and report
    NO_SAFE_COMMAND = "no_safe_command"  # bad input or unreachable goal: hold
    INSIDE_OBSTACLE = "inside_obstacle"  # the vehicle is inside an obstacle: hold


@dataclass(frozen=True)
class OwnShip:
    """Own-ship pose in local ENU metres; heading counter-clockwise from east."""

    x_m: float
    y_m: float
    heading_enu_rad: float
    speed_mps: float


@dataclass(frozen=True)
class Goal:
    """A goal in local ENU metres, reached within its acceptance radius."""

    x_m: float
    y_m: float
    acceptance_radius_m: float = 5.0


@dataclass(frozen=True)
class PlannerInputs:
    """One step's inputs. `obstacles` are static; the moving sets come from `moving.py`.

    `moving`: contact footprints now (hull + safety margin), repulsive field only: the
    predictive field on where a contact is now would push us across its bow, toward where it
    is going. `predicted`: footprints at the time of closest approach, predictive field only
    (the paper's moving-obstacle prediction).
    """

    own: OwnShip
    goal: Goal
    obstacles: ObstacleSet
    moving: ObstacleSet | None = None
    predicted: ObstacleSet | None = None
    traffic: Traffic | None = None  # the vessels for the seamanship layer (MovingPicture's)
    channels: ChannelSet | None = None  # charted narrow channels (rule 9, `channel.py`)


@dataclass(frozen=True)
class PlannerMemory:
    """The progress watchdog and the seamanship engagement, carried between steps."""

    goal_xy_m: tuple[float, float] | None = None
    best_goal_distance_m: float = math.inf
    steps_without_progress: int = 0
    seamanship: SeamanshipMemory | None = None
    route: tuple[tuple[float, float], ...] = ()  # waypoints round large, slow hulls


@dataclass(frozen=True)
class PlannerOutput:
    status: Status
    reason: str
    heading_enu_rad: float  # the command: heading after the angle limit
    speed_mps: float  # the command: 0 unless status is OK
    heading_ideal_enu_rad: float = math.nan  # theta_v: attractive + repulsive
    heading_desired_enu_rad: float = math.nan  # with the predictive force
    turn_ideal_rad: float = 0.0  # eq 6
    turn_rad: float = 0.0  # eq 7, after the angle limit
    band: SpeedBand = SpeedBand.CONSTANT
    goal_distance_m: float = math.nan
    min_clearance_m: float = math.inf
    nearest_obstacle: str = ""
    forces: ForceTerms = field(default_factory=ForceTerms)
    min_moving_clearance_m: float = math.inf  # to the nearest moving footprint (0 inside)
    nearest_moving: str = ""
    inside_moving: str = ""  # the footprint the vehicle is inside: it steers out, not holds
    advice: Advice = field(default_factory=Advice)  # the seamanship manoeuvre in force
    channel: ChannelAdvice = field(default_factory=ChannelAdvice)  # rule 9 in force
    bad_input: bool = False  # NO_SAFE_COMMAND on inputs that cannot be planned on (no data)
