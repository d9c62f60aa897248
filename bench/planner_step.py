"""Median time of one planner step (`plan` with the default, full-PAPF `PlannerParams()`).

Scenes: 1, 10 and 100 random star-shaped polygons (8 to 32 vertices) around random centres in
a 1 km square, from a seeded numpy Generator. A step's cost only matters where obstacles are
close, so every vehicle pose is placed 5 to 80 m off the outline of a chosen obstacle (inside
the repulsive range d_o = 25 m for some poses, the predictive range d_prd = 60 m for most),
heading roughly toward the goal; the goal is fixed per scene (as it is over a leg of a real
run) and lies well clear of every obstacle. Each timed call cycles through 64 such poses.

Timing: the three sizes run side by side in one process. Each repeat times one batch of calls
per size, in a fresh random order of the sizes, so machine noise hits all sizes alike. A batch
is timed as a whole with `time.perf_counter_ns`; its mean per call is one sample, and the
reported figure is the median of those per-batch means.

    .venv/bin/python bench/planner_step.py            # table
    .venv/bin/python bench/planner_step.py --json     # one JSON object
    .venv/bin/python bench/planner_step.py --quick    # fewer repeats
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import statistics
import sys
import time
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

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

SIZES = (1, 10, 100)
TARGET_MEDIAN_STEP_US_10_OBSTACLES = 100
SQUARE_M = 1000.0
POSES_PER_SCENE = 64
SEED = 20240611


@dataclass(frozen=True)
class Scene:
    """One obstacle set with its goal and the vehicle poses a batch cycles through."""

    n_obstacles: int
    inputs: tuple[PlannerInputs, ...]
    memories: tuple[PlannerMemory, ...]


def star_polygon(rng: np.random.Generator, cx: float, cy: float) -> Polygon:
    """A valid star-shaped polygon: strictly increasing angles, radii in [0.55, 1] R."""
    n = int(rng.integers(8, 33))
    radius = float(rng.uniform(10.0, 45.0))
    # Jittered but strictly increasing angles keep the outline simple (star-shaped about c).
    base = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    angles = base + rng.uniform(0.0, 0.8, n) * (2.0 * math.pi / n) + rng.uniform(0, 2 * math.pi)
    radii = radius * rng.uniform(0.55, 1.0, n)
    poly = Polygon(np.column_stack((cx + radii * np.cos(angles), cy + radii * np.sin(angles))))
    if not poly.is_valid:  # cannot happen for a star-shaped outline; guard the benchmark anyway
        raise RuntimeError("generated an invalid polygon")
    return poly


def make_scene(rng: np.random.Generator, n_obstacles: int, params: PlannerParams) -> Scene:
    """Random obstacles, a goal clear of them all, and poses near the obstacles."""
    polys = [star_polygon(rng, *rng.uniform(0.0, SQUARE_M, 2)) for _ in range(n_obstacles)]
    obstacles = ObstacleSet(polys)
    union = shapely.union_all(polys)
    while True:
        gx, gy = rng.uniform(0.0, SQUARE_M, 2)
        if union.distance(shapely.Point(gx, gy)) > 10.0 * params.goal_clearance_m + 20.0:
            break
    goal = Goal(float(gx), float(gy), acceptance_radius_m=5.0)
    inputs: list[PlannerInputs] = []
    while len(inputs) < POSES_PER_SCENE:
        poly = polys[int(rng.integers(n_obstacles))]
        # A point 5-80 m off this outline: buffer the outline and take a random vertex of it.
        off = float(rng.uniform(5.0, 80.0))
        ring = np.asarray(poly.buffer(off, quad_segs=8).exterior.coords)[:-1]
        x, y = ring[int(rng.integers(len(ring)))]
        if union.distance(shapely.Point(x, y)) < 1.0:  # inside or touching another obstacle
            continue
        if math.hypot(gx - x, gy - y) < 4.0 * goal.acceptance_radius_m:
            continue
        heading = math.atan2(gy - y, gx - x) + float(rng.uniform(-1.0, 1.0))
        own = OwnShip(float(x), float(y), heading, float(rng.uniform(1.2, 3.5)))
        inputs.append(PlannerInputs(own, goal, obstacles))
    # The watchdog state of a run in progress toward this goal (every step makes progress).
    memory = PlannerMemory(goal_xy_m=(goal.x_m, goal.y_m))
    return Scene(n_obstacles, tuple(inputs), (memory,) * len(inputs))


def time_batch(scene: Scene, params: PlannerParams, calls: int) -> float:
    """Mean ns per call over one batch of `calls` planner steps."""
    inputs, memories = scene.inputs, scene.memories
    k = len(inputs)
    start = time.perf_counter_ns()
    for i in range(calls):
        j = i % k
        plan(inputs[j], params, memories[j])
    return (time.perf_counter_ns() - start) / calls


def run(repeats: int, calls_per_batch: int) -> dict[str, object]:
    params = PlannerParams()
    rng = np.random.default_rng(SEED)
    scenes = {n: make_scene(rng, n, params) for n in SIZES}
    ok_share = {}
    for n, scene in scenes.items():
        statuses = [
            plan(x, params, m)[0].status for x, m in zip(scene.inputs, scene.memories, strict=True)
        ]
        ok_share[n] = sum(s == Status.OK for s in statuses) / len(statuses)
        time_batch(scene, params, calls_per_batch)  # warm-up
    samples: dict[int, list[float]] = {n: [] for n in SIZES}
    order_rng = np.random.default_rng(SEED + 1)
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeats):
            for n in order_rng.permutation(SIZES):
                samples[int(n)].append(time_batch(scenes[int(n)], params, calls_per_batch))
            gc.collect()
    finally:
        if gc_was_enabled:
            gc.enable()
    med = {n: statistics.median(s) / 1000.0 for n, s in samples.items()}
    return {
        "median_step_us_1_obstacle": round(med[1], 2),
        "median_step_us_10_obstacles": round(med[10], 2),
        "median_step_us_100_obstacles": round(med[100], 2),
        "ratio_100_to_10_obstacles": round(med[100] / med[10], 3),
        "target_median_step_us_10_obstacles": TARGET_MEDIAN_STEP_US_10_OBSTACLES,
        "meets_target": bool(med[10] <= TARGET_MEDIAN_STEP_US_10_OBSTACLES),
        "_detail": {
            "repeats": repeats,
            "calls_per_batch": calls_per_batch,
            "ok_share": ok_share,
            "min_us": {n: min(s) / 1000.0 for n, s in samples.items()},
            "max_us": {n: max(s) / 1000.0 for n, s in samples.items()},
        },
    }


def print_table(result: dict[str, object]) -> None:
    detail = result["_detail"]
    assert isinstance(detail, dict)
    keys = {
        1: "median_step_us_1_obstacle",
        10: "median_step_us_10_obstacles",
        100: "median_step_us_100_obstacles",
    }
    print(
        f"planner step, PlannerParams() (full PAPF); median of {detail['repeats']} per-batch "
        f"means, {detail['calls_per_batch']} calls per batch"
    )
    print(f"{'obstacles':>9} | {'median us':>9} | {'min us':>8} | {'max us':>8} | {'OK share':>8}")
    print("-" * 55)
    for n, key in keys.items():
        print(
            f"{n:>9} | {result[key]:>9.1f} | {detail['min_us'][n]:>8.1f} | "
            f"{detail['max_us'][n]:>8.1f} | {detail['ok_share'][n]:>8.0%}"
        )
    print(f"ratio 100 / 10 obstacles: {result['ratio_100_to_10_obstacles']:.2f}")
    target = result["target_median_step_us_10_obstacles"]
    verdict = "meets" if result["meets_target"] else "misses"
    print(f"10 obstacles {verdict} the target of <= {target} us per step")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a rough figure)")
    args = parser.parse_args(argv)
    repeats, calls = (7, 200) if args.quick else (31, 500)
    result = run(repeats, calls)
    if args.json:
        print(json.dumps({k: v for k, v in result.items() if not k.startswith("_")}))
    else:
        print_table(result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
