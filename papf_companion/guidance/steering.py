"""One planning step as the service runs it: the own ship on the heading reference, the
tracked contacts turned into moving obstacles, the planner, and the retry on the chart's true
outlines when the boat is inside a planning margin. Pure but for a CPU meter that is passed in.

The heading reference is the last commanded heading while the boat follows it (within
`max_heading_lag_rad` of the measured heading), so the planner's rate limits act on what it
asked for, not on the boat's lag; a larger lag (or a reset) takes the measurement again.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from papf_companion.estimation.ownship import OwnShipEstimate
from papf_companion.hull import Hull, hull_centre, hull_clearances_m, own_outline
from papf_companion.planning import (
    Goal,
    OwnShip,
    PlannerInputs,
    PlannerMemory,
    PlannerOutput,
    PlannerParams,
    Status,
    plan,
)
from papf_companion.planning.angles import wrap_pi
from papf_companion.planning.channel import ChannelSet
from papf_companion.planning.encounters import Encounter, EncounterMemory
from papf_companion.planning.moving import moving_obstacles
from papf_companion.planning.moving_inputs import MovingContact, MovingParams
from papf_companion.planning.obstacles import ObstacleSet
from papf_companion.planning.traffic import Traffic

ChartQuery = Callable[[float, float, Goal, bool], ObstacleSet]
"""(x_m, y_m, goal, raw) -> the chart's obstacles in range of (x_m, y_m) and of the goal:
the margin-grown outlines, or the true ones with `raw` (a ChartIndex range query)."""


@dataclass(frozen=True, slots=True)
class PlanStep:
    """What one step decided: the planner's output and the encounters it planned around."""

    output: PlannerOutput
    encounters: Sequence[Encounter]
    hull_clearance_m: float | None = None
    """Own hull outline to the nearest true chart outline in range (None: no hull given,
    inf: nothing in range)."""
    own: OwnShip | None = None
    """Where the step planned from (the hull centre) on the heading reference."""
    traffic: Traffic | None = None
    """The vessels as the seamanship layer judges them (also with the layer off)."""
    chart: ObstacleSet | None = None
    """The charted obstacles (margin-grown) the step planned among."""


class Steering:
    """The planner, its memory and the heading reference, for one boat."""

    def __init__(self, planner: PlannerParams, moving: MovingParams, static: ObstacleSet,
                 static_raw: ObstacleSet, *, margin_m: float, max_heading_lag_rad: float,
                 cpu_time: Callable[[], float] | None = None,
                 chart_query: ChartQuery | None = None, hull: Hull | None = None,
                 channels: ChannelSet | None = None) -> None:
        self.planner = planner
        self.moving = moving
        self.static = static
        self.static_raw = static_raw
        self.margin_m = margin_m
        self.max_heading_lag_rad = max_heading_lag_rad
        self._cpu = cpu_time
        self.chart_query = chart_query
        """None: every step plans on the whole chart (`static`, `static_raw`)."""
        self.hull = hull
        """The own hull: planning starts from its centre (the fix is the GPS antenna's) and
        each step reports the hull's clearance; None plans from the fix."""
        self.channels = channels  # narrow channels on the chart (rule 9), or None
        self.memory = PlannerMemory()
        self.encounters: EncounterMemory | None = None
        self.ref_heading_enu_rad: float | None = None
        self.ref_speed_mps = 0.0
        self.planner_cpu_s = 0.0
        """CPU seconds spent in `plan` (0 without a meter)."""

    def reset_reference(self) -> None:
        """Take the measured heading again next step (steering paused, the operator acted)."""
        self.ref_heading_enu_rad = None

    def reset_memory(self) -> None:
        """A new goal: the planner's memory (stall detection, rate limits) starts over."""
        self.memory = PlannerMemory()

    def reset(self) -> None:
        """Everything timed on an old clock is void (a vehicle reboot)."""
        self.memory = PlannerMemory()
        self.encounters = None
        self.ref_heading_enu_rad = None

    def _meter(self) -> float:
        return self._cpu() if self._cpu is not None else 0.0

    def step(self, est: OwnShipEstimate, goal: Goal,
             contacts: Sequence[MovingContact]) -> PlanStep:
        measured = est.heading_enu_rad
        ref = self.ref_heading_enu_rad
        if ref is None or abs(wrap_pi(ref - measured)) > self.max_heading_lag_rad:
            ref = measured
            self.ref_speed_mps = min(est.speed_mps, self.planner.max_speed_mps)
        hull = self.hull
        x_m, y_m = ((est.x_m, est.y_m) if hull is None
                    else hull_centre(est.x_m, est.y_m, measured, hull))
        own = OwnShip(x_m, y_m, ref, max(0.0, self.ref_speed_mps))
        picture, self.encounters = moving_obstacles(
            own, (est.vx_mps, est.vy_mps), contacts, self.moving, self.encounters)
        query = self.chart_query
        static = self.static if query is None else query(x_m, y_m, goal, False)
        inputs = PlannerInputs(own, goal, static, moving=picture.current,
                               predicted=picture.predicted, traffic=picture.traffic,
                               channels=self.channels)
        cpu0 = self._meter()
        out, memory = plan(inputs, self.planner, self.memory)
        if out.status is Status.INSIDE_OBSTACLE and self.margin_m > 0:
            # Inside the planning margin but outside the outline itself: steer out on the
            # true outlines (their field is steep this close) rather than stop and drift.
            raw = replace(inputs, obstacles=self._raw(x_m, y_m, goal))
            out_raw, memory_raw = plan(raw, self.planner, self.memory)
            if out_raw.status is not Status.INSIDE_OBSTACLE:
                out, memory = out_raw, memory_raw
        self.planner_cpu_s += self._meter() - cpu0
        self.memory = memory
        self.ref_heading_enu_rad = out.heading_enu_rad
        self.ref_speed_mps = out.speed_mps
        clearance = None
        if hull is not None:
            gaps = hull_clearances_m(own_outline(est.x_m, est.y_m, measured, hull),
                                     self._raw(x_m, y_m, goal).polygons)
            clearance = float(gaps.min()) if len(gaps) else float("inf")
        return PlanStep(out, picture.encounters, clearance, own, picture.traffic, static)

    def commanded(self, heading_enu_rad: float, speed_mps: float) -> None:
        """Something other than the planner's output was commanded (keeping clear before a
        HOLD): the reference follows what was sent."""
        self.ref_heading_enu_rad = heading_enu_rad
        self.ref_speed_mps = speed_mps

    def _raw(self, x_m: float, y_m: float, goal: Goal) -> ObstacleSet:
        """The chart's true outlines (no planning margin) in range."""
        query = self.chart_query
        return self.static_raw if query is None else query(x_m, y_m, goal, True)
