"""A kinematic seaway for the seamanship tests: the planner steering a unicycle among vessels.

The own ship follows the planner's heading and speed exactly (dt 0.2 s, the angle limit and
velocity adjustment of the planner); each vessel keeps a scripted constant course and speed
with its own hull size. Distances are measured here, hull rectangle to own-ship position,
independently of the footprints the code under test builds. Headings are judged by
`reversals`: how often the heading swings back by more than a threshold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely import affinity

from papf_companion.planning import (
    Goal,
    ObstacleSet,
    OwnShip,
    PlannerInputs,
    PlannerMemory,
    PlannerParams,
    Status,
    plan,
)
from papf_companion.planning.encounters import EncounterMemory
from papf_companion.planning.moving import moving_obstacles
from papf_companion.planning.moving_inputs import MovingContact, MovingParams

DT_S = PlannerParams().dt_s
NORTH, EAST, WEST, SOUTH = math.pi / 2, 0.0, math.pi, -math.pi / 2


@dataclass
class Ship:
    cid: str
    x_m: float
    y_m: float
    course_rad: float
    speed_mps: float
    length_m: float = 12.0
    beam_m: float = 4.0

    def step(self) -> None:
        self.x_m += self.speed_mps * math.cos(self.course_rad) * DT_S
        self.y_m += self.speed_mps * math.sin(self.course_rad) * DT_S

    def track(self) -> MovingContact:
        return MovingContact(self.cid, self.x_m, self.y_m,
                             self.speed_mps * math.cos(self.course_rad),
                             self.speed_mps * math.sin(self.course_rad),
                             self.length_m, self.beam_m, self.course_rad)

    def hull(self) -> shapely.Polygon:
        box = shapely.box(-self.length_m / 2, -self.beam_m / 2, self.length_m / 2,
                          self.beam_m / 2)
        turned = affinity.rotate(box, self.course_rad, use_radians=True, origin=(0, 0))
        return affinity.translate(turned, self.x_m, self.y_m)


@dataclass
class Voyage:
    status: Status
    xy_m: np.ndarray
    heading_rad: np.ndarray  # unwrapped
    speed_mps: np.ndarray
    hull_distance_m: dict[str, np.ndarray]
    ship_xy_m: dict[str, np.ndarray]
    reasons: list[str] = field(default_factory=list)
    steps: int = 0

    @property
    def reached(self) -> bool:
        return self.status is Status.REACHED

    def min_distance_m(self, cid: str | None = None) -> float:
        if cid is not None:
            return float(self.hull_distance_m[cid].min())
        return min(float(d.min()) for d in self.hull_distance_m.values())

    def bearing_rad(self, cid: str, k: int) -> float:
        dx, dy = self.ship_xy_m[cid][k] - self.xy_m[k]
        return math.remainder(math.atan2(dy, dx) - self.heading_rad[k], 2 * math.pi)

    def time_s(self) -> float:
        return self.steps * DT_S


def reversals(heading_rad: np.ndarray, threshold_deg: float = 15.0) -> int:
    """Heading reversals larger than the threshold: swings back by more than it after a turn.

    The highest and lowest heading since the last change of direction are followed; a fall of
    more than the threshold from the highest while turning to port (or a rise from the lowest
    while turning to starboard) is one reversal. The first turn of a voyage is not one.
    """
    h = np.degrees(np.asarray(heading_rad, dtype=float))
    if len(h) == 0:
        return 0
    count, direction = 0, 0
    hi = lo = float(h[0])
    for v in h[1:]:
        hi, lo = max(hi, v), min(lo, v)
        if direction >= 0 and hi - v > threshold_deg:
            count += direction > 0
            direction, lo = -1, v
        elif direction <= 0 and v - lo > threshold_deg:
            count += direction < 0
            direction, hi = 1, v
    return int(count)


# The service's planner settings (config/service.yaml): 2 m/s cruise and top speed.
SERVICE = PlannerParams(cruise_speed_mps=2.0, max_speed_mps=2.0, min_speed_mps=0.8)


def sail(own: OwnShip, goal: Goal, ships: list[Ship], moving: MovingParams,
         static: ObstacleSet | None = None, params: PlannerParams | None = None,
         max_steps: int = 4000, lag_s: float = 0.0) -> Voyage:
    """Run the planner in the loop until it reaches the goal, stops being OK, or runs out.

    With `lag_s` > 0 the hull follows the commanded heading and speed with that first-order
    time constant, and the planner is fed as the service feeds it: the previous command as
    the heading and speed reference, the hull's own velocity over ground as the velocity
    (the loop through which the prediction can chase the boat's own turning).
    """
    params = params or SERVICE
    hull_heading, hull_speed = own.heading_enu_rad, own.speed_mps
    static = static or ObstacleSet([])
    memory: EncounterMemory | None = None
    pmemory = PlannerMemory()
    xy, headings, speeds = [(own.x_m, own.y_m)], [own.heading_enu_rad], [own.speed_mps]
    dist: dict[str, list[float]] = {s.cid: [] for s in ships}
    sxy: dict[str, list[tuple[float, float]]] = {s.cid: [(s.x_m, s.y_m)] for s in ships}
    reasons: list[str] = []
    status = Status.OK
    k = 0
    for k in range(max_steps):  # noqa: B007 (k is the step count after the loop)
        point = shapely.Point(own.x_m, own.y_m)
        for s in ships:
            dist[s.cid].append(s.hull().distance(point))
        velocity = (hull_speed * math.cos(hull_heading), hull_speed * math.sin(hull_heading))
        picture, memory = moving_obstacles(own, velocity, [s.track() for s in ships], moving,
                                           memory)
        out, pmemory = plan(PlannerInputs(own, goal, static, picture.current,
                                          picture.predicted, picture.traffic), params,
                             pmemory)
        status = out.status
        reasons.append(out.reason)
        if status is not Status.OK:
            break
        if lag_s > 0.0:
            gain = 1.0 - math.exp(-DT_S / lag_s)
            hull_heading += gain * math.remainder(out.heading_enu_rad - hull_heading, 2 * math.pi)
            hull_speed += gain * (out.speed_mps - hull_speed)
        else:
            hull_heading, hull_speed = out.heading_enu_rad, out.speed_mps
        step_m = hull_speed * DT_S
        own = OwnShip(own.x_m + step_m * math.cos(hull_heading),
                      own.y_m + step_m * math.sin(hull_heading),
                      out.heading_enu_rad, out.speed_mps)
        for s in ships:
            s.step()
            sxy[s.cid].append((s.x_m, s.y_m))
        xy.append((own.x_m, own.y_m))
        headings.append(hull_heading)
        speeds.append(hull_speed)
    return Voyage(status, np.array(xy), np.unwrap(np.array(headings)), np.array(speeds),
                  {c: np.array(d) for c, d in dist.items()},
                  {c: np.array(p) for c, p in sxy.items()}, reasons, k)
