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

Charts (the second table): 10, 1,000 and 10,000 star polygons at one density (10 per square
km: a 1 km square, a 10 km one, a 31.6 km one), so only the chart's size differs, with 0, 10
and 100 moving contacts within 600 m. A timed step is what the service does per cycle: the
range query (`ChartIndex.in_range`, planner_range_m) for the obstacles near the boat, the
moving picture (`moving_obstacles`) of the contacts, and `plan` on both. The poses are 4 tracks
of 16 consecutive positions 0.4 m apart (2 m/s at 5 Hz), each starting 5 to 80 m off an
outline: the neighbourhood, and so the subset, changes at every track switch, one step in 16
(a real boat changes it about once per few hundred steps, so this is the pessimistic case).
`no index` plans on the whole chart, for contrast.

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

from papf_companion.chart import ChartIndex, planner_range_m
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

SIZES = (1, 10, 100)
TARGET_MEDIAN_STEP_US_10_OBSTACLES = 100
SQUARE_M = 1000.0
POSES_PER_SCENE = 64
SEED = 20240611
CHART_SIZES = (10, 1000, 10_000)
CONTACT_COUNTS = (0, 10, 100)
CHART_DENSITY_PER_M2 = 10 / 1e6
NO_INDEX_SIZES = (1000,)
TRACKS, TRACK_STEPS, STEP_M = 4, 16, 0.4
CONTACT_RADIUS_M = 600.0
TARGET_CHART_RATIO = 2.0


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


@dataclass(frozen=True)
class ChartScene:
    """A chart with its index, a goal, the tracks' poses and the contacts around them."""

    n_features: int
    n_contacts: int
    index: ChartIndex | None  # None: plan on the whole chart
    obstacles: ObstacleSet
    goal: Goal
    poses: tuple[OwnShip, ...]
    contacts: tuple[tuple[MovingContact, ...], ...]  # per track


def _tracks(rng: np.random.Generator, polys: list[Polygon], union: object,
            goal: Goal) -> list[OwnShip]:
    poses: list[OwnShip] = []
    while len(poses) < TRACKS * TRACK_STEPS:
        poly = polys[int(rng.integers(len(polys)))]
        off = float(rng.uniform(5.0, 80.0))
        ring = np.asarray(poly.buffer(off, quad_segs=8).exterior.coords)[:-1]
        x, y = ring[int(rng.integers(len(ring)))]
        heading = math.atan2(goal.y_m - y, goal.x_m - x) + float(rng.uniform(-1.0, 1.0))
        track = [OwnShip(float(x + k * STEP_M * math.cos(heading)),
                         float(y + k * STEP_M * math.sin(heading)), heading, 2.0)
                 for k in range(TRACK_STEPS)]
        if all(union.distance(shapely.Point(p.x_m, p.y_m)) >= 1.0 for p in track):  # type: ignore[attr-defined]
            poses.extend(track)
    return poses


def make_chart_scenes(rng: np.random.Generator, params: PlannerParams) -> list[ChartScene]:
    """For each chart size: the chart, one goal, the poses, and each contact count."""
    out = []
    for n in CHART_SIZES:
        side = math.sqrt(n / CHART_DENSITY_PER_M2)
        polys = [star_polygon(rng, *rng.uniform(0.0, side, 2)) for _ in range(n)]
        obstacles = ObstacleSet(polys)
        index = ChartIndex(obstacles)
        union = shapely.union_all(polys)
        while True:
            gx, gy = rng.uniform(0.0, side, 2)
            if union.distance(shapely.Point(gx, gy)) > 10.0 * params.goal_clearance_m + 20.0:
                break
        goal = Goal(float(gx), float(gy), acceptance_radius_m=5.0)
        poses = _tracks(rng, polys, union, goal)
        for m in CONTACT_COUNTS:
            contacts = []
            for t in range(TRACKS):
                first = poses[t * TRACK_STEPS]
                ring = []
                for k in range(m):
                    r, a = rng.uniform(60.0, CONTACT_RADIUS_M), rng.uniform(0.0, 2 * math.pi)
                    speed, course = rng.uniform(1.0, 6.0), rng.uniform(0.0, 2 * math.pi)
                    ring.append(MovingContact(
                        f"{k}", first.x_m + r * math.cos(a), first.y_m + r * math.sin(a),
                        speed * math.cos(course), speed * math.sin(course),
                        float(rng.uniform(8.0, 40.0)), float(rng.uniform(3.0, 8.0))))
                contacts.append(tuple(ring))
            out.append(ChartScene(n, m, index, obstacles, goal, tuple(poses), tuple(contacts)))
            if m == 0 and n in NO_INDEX_SIZES:
                out.append(ChartScene(n, m, None, obstacles, goal, tuple(poses),
                                      tuple(contacts)))
    return out


def chart_step(scene: ChartScene, j: int, params: PlannerParams, moving: MovingParams,
               reach_m: float) -> Status:
    """One cycle as the service runs it: range query, moving picture, plan."""
    own = scene.poses[j]
    goal = scene.goal
    if scene.index is None:
        static = scene.obstacles
    else:
        static = scene.index.in_range(own.x_m, own.y_m, reach_m, (goal.x_m, goal.y_m),
                                      params.goal_clearance_m)
    contacts = scene.contacts[j // TRACK_STEPS]
    picture, _ = moving_obstacles(own, (2.0 * math.cos(own.heading_enu_rad),
                                        2.0 * math.sin(own.heading_enu_rad)),
                                  contacts, moving, EncounterMemory())
    inputs = PlannerInputs(own, goal, static, moving=picture.current,
                           predicted=picture.predicted, traffic=picture.traffic)
    return plan(inputs, params, PlannerMemory(goal_xy_m=(goal.x_m, goal.y_m)))[0].status


def time_chart_batch(scene: ChartScene, params: PlannerParams, moving: MovingParams,
                     reach_m: float, calls: int) -> float:
    """Mean ns per cycle over one batch of `calls` cycles."""
    k = len(scene.poses)
    start = time.perf_counter_ns()
    for i in range(calls):
        chart_step(scene, i % k, params, moving, reach_m)
    return (time.perf_counter_ns() - start) / calls


def chart_key(scene: ChartScene) -> str:
    tail = "_no_index" if scene.index is None else ""
    return f"median_step_us_{scene.n_features}_features_{scene.n_contacts}_contacts{tail}"


def run_charts(repeats: int, calls: int) -> dict[str, object]:
    params, moving = PlannerParams(), MovingParams()
    reach = planner_range_m(params)
    scenes = make_chart_scenes(np.random.default_rng(SEED + 2), params)
    ok_share, in_range = {}, {}
    for sc in scenes:
        statuses = [chart_step(sc, j, params, moving, reach) for j in range(len(sc.poses))]
        ok_share[chart_key(sc)] = sum(s == Status.OK for s in statuses) / len(statuses)
        if sc.index is not None:
            in_range[sc.n_features] = statistics.mean(
                len(sc.index.in_range(p.x_m, p.y_m, reach)) for p in sc.poses)
        time_chart_batch(sc, params, moving, reach, calls)  # warm-up
    samples: dict[str, list[float]] = {chart_key(sc): [] for sc in scenes}
    order_rng = np.random.default_rng(SEED + 3)
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeats):
            for i in order_rng.permutation(len(scenes)):
                sc = scenes[int(i)]
                samples[chart_key(sc)].append(
                    time_chart_batch(sc, params, moving, reach, calls))
            gc.collect()
    finally:
        if gc_was_enabled:
            gc.enable()
    out: dict[str, object] = {k: round(statistics.median(v) / 1000.0, 2)
                              for k, v in samples.items()}
    big, small = CHART_SIZES[-1], CHART_SIZES[0]
    ratios = {}
    for m in CONTACT_COUNTS:
        ratio = (statistics.median(samples[f"median_step_us_{big}_features_{m}_contacts"])
                 / statistics.median(samples[f"median_step_us_{small}_features_{m}_contacts"]))
        ratios[m] = ratio
        out[f"ratio_{big}_to_{small}_features_{m}_contacts"] = round(ratio, 3)
    out["query_range_m"] = round(reach, 1)
    out["target_ratio_10000_to_10_features"] = TARGET_CHART_RATIO
    out["meets_chart_target"] = bool(max(ratios.values()) <= TARGET_CHART_RATIO)
    out["_chart_detail"] = {"repeats": repeats, "calls_per_batch": calls,
                            "ok_share": ok_share, "mean_obstacles_in_range": in_range}
    return out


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
    charts = result.get("_chart_detail")
    if not isinstance(charts, dict):
        return
    print()
    print(f"chart cycles (range query + moving picture + plan), query range "
          f"{result['query_range_m']} m; median of {charts['repeats']} per-batch means, "
          f"{charts['calls_per_batch']} calls per batch")
    print(f"{'features':>8} | {'contacts':>8} | {'index':>5} | {'median us':>9} | "
          f"{'in range':>8} | {'OK share':>8}")
    print("-" * 62)
    for key, value in result.items():
        if not key.startswith("median_step_us_") or "_features_" not in key:
            continue
        parts = key.split("_")
        n, m = int(parts[3]), int(parts[5])
        indexed = not key.endswith("no_index")
        near = charts["mean_obstacles_in_range"].get(n, 0.0) if indexed else float(n)
        print(f"{n:>8} | {m:>8} | {'yes' if indexed else 'no':>5} | {value:>9.1f} | "
              f"{near:>8.1f} | {charts['ok_share'][key]:>8.0%}")
    for m in CONTACT_COUNTS:
        key = f"ratio_{CHART_SIZES[-1]}_to_{CHART_SIZES[0]}_features_{m}_contacts"
        print(f"ratio {CHART_SIZES[-1]} / {CHART_SIZES[0]} features, {m} contacts: "
              f"{result[key]:.2f}")
    verdict = "meets" if result["meets_chart_target"] else "misses"
    print(f"the chart's size {verdict} the target of <= "
          f"{result['target_ratio_10000_to_10_features']:g}x per step")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a rough figure)")
    args = parser.parse_args(argv)
    repeats, calls = (7, 200) if args.quick else (31, 500)
    result = run(repeats, calls)
    result.update(run_charts(*((5, 64) if args.quick else (15, 128))))
    if args.json:
        print(json.dumps({k: v for k, v in result.items() if not k.startswith("_")}))
    else:
        print_table(result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
