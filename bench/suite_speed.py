"""Suite throughput: Imazu runs per wall hour, processes against a local Ray, 1 and 2 workers.

Each run is a whole lockstep voyage (sitl-boat + the service, start-up and boot included), run
and scored exactly as `papf-companion suite run` does (no figures). For every backend and
worker count it reports

* `runs_per_wall_hour`: finished runs over the wall time of the whole batch (a local Ray's
  start-up included);
* `sim_s_per_wall_s`: simulated seconds of all runs over that wall time, and
  `sim_s_per_wall_s_per_core`, the same divided by the worker count (a run, simulator
  and service taking turns in lockstep, keeps about one core busy);
* `speedup_2_over_1`: how the batch's wall time scales from 1 to 2 workers.

    python bench/suite_speed.py [--cases imazu-01,imazu-02,...|--all] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from papf_companion.suite.command import select, tasks_for
from papf_companion.suite.runner import run_tasks
from papf_companion.suite.spec import load_suite

ROOT = Path(__file__).resolve().parents[1]
IMAZU = ROOT / "config" / "suites" / "imazu.yaml"
DEFAULT_CASES = "imazu-01,imazu-02,imazu-05,imazu-13"
"""One, one, two and three targets: a cross-section of the suite's work per run."""


def measure(backend: str, workers: int, only: str | None) -> dict[str, Any]:
    suite = load_suite(IMAZU)
    runs = select(suite.runs, only, None)
    with tempfile.TemporaryDirectory() as tmp:
        tasks = tasks_for(suite, runs, Path(tmp), False)
        t0 = time.perf_counter()
        results = run_tasks(tasks, workers=workers,
                            ray_address="auto" if backend == "ray" else None)
        wall_s = time.perf_counter() - t0
    rows = [r["row"] for r in results]
    sim_s = sum(r.get("sim_s") or 0.0 for r in rows)
    return {"backend": backend, "workers": workers, "runs": len(rows),
            "errors": sum(r["status"] == "error" for r in rows), "wall_s": round(wall_s, 2),
            "sim_s": round(sim_s, 1),
            "runs_per_wall_hour": round(len(rows) / wall_s * 3600.0, 1),
            "sim_s_per_wall_s": round(sim_s / wall_s, 2),
            "sim_s_per_wall_s_per_core": round(sim_s / wall_s / workers, 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=DEFAULT_CASES,
                    help=f"comma-separated Imazu runs (default {DEFAULT_CASES})")
    ap.add_argument("--all", action="store_true", help="all 22 Imazu cases")
    ap.add_argument("--backends", default="processes,ray", help="processes,ray")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    only = None if args.all else args.cases
    results = []
    for backend in args.backends.split(","):
        for workers in (1, 2):
            r = measure(backend, workers, only)
            results.append(r)
            if not args.json:
                print(f"{backend:>9} x{workers}: {r['runs']} runs in {r['wall_s']:.1f} s wall "
                      f"-> {r['runs_per_wall_hour']:.0f} runs/h, {r['sim_s_per_wall_s']:.1f} sim "
                      f"s per wall s ({r['sim_s_per_wall_s_per_core']:.1f} per core)",
                      file=sys.stderr, flush=True)
    scaling = {}
    for backend in args.backends.split(","):
        one = next(r for r in results if r["backend"] == backend and r["workers"] == 1)
        two = next(r for r in results if r["backend"] == backend and r["workers"] == 2)
        scaling[backend] = round(one["wall_s"] / two["wall_s"], 2)
    doc = {"suite": "imazu", "cases": "all" if args.all else args.cases,
           "cpu_cores": os.cpu_count(),
           "load_average_1min_at_end": round(os.getloadavg()[0], 2), "results": results,
           "speedup_2_over_1": scaling}
    if args.json:
        print(json.dumps(doc))
    else:
        print("\n| backend | workers | runs | wall s | runs per wall hour | sim s per wall s | "
              "per core |\n|---|---|---|---|---|---|---|")
        for r in results:
            print(f"| {r['backend']} | {r['workers']} | {r['runs']} | {r['wall_s']:.1f} | "
                  f"{r['runs_per_wall_hour']:.0f} | {r['sim_s_per_wall_s']:.1f} | "
                  f"{r['sim_s_per_wall_s_per_core']:.1f} |")
        print("\nspeed-up from 1 to 2 workers (wall time ratio): "
              + ", ".join(f"{k} {v:.2f}x" for k, v in scaling.items()))
    return 0 if all(r["errors"] == 0 for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
