"""`papf-companion suite run` and `papf-companion sweep`: the command-line side of suites."""

from __future__ import annotations

import argparse
import fnmatch
import os
import signal
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from papf_companion.config.errors import ConfigError
from papf_companion.suite.spec import RunSpec, Suite, load_suite

WORST_PLOTS = 10


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("suite", type=Path, help="suite file (config/suites/*.yaml)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--workers", type=int, default=None,
                   help="runs at a time (default: the number of CPU cores)")
    p.add_argument("--ray", metavar="ADDRESS|auto", default=None,
                   help="run the runs as Ray tasks: `auto` starts a local Ray, an address "
                        "(ray://HEAD:10001, HEAD:6379) joins a cluster (docs/suites.md)")
    p.add_argument("--only", default=None,
                   help="comma-separated run names or patterns (imazu-0*) to run")
    p.add_argument("--limit", type=int, default=None, help="run only the first N runs")
    p.add_argument("--keep-tlogs", action="store_true",
                   help="keep each run's vehicle.tlog (deleted once scored)")
    p.add_argument("--plots", type=int, default=WORST_PLOTS,
                   help=f"track.png for the failed runs and the worst N (default "
                        f"{WORST_PLOTS}; 0: only the failed)")


def register(sub: Any) -> None:
    s = sub.add_parser("suite", help="scored encounter suites (docs/suites.md)")
    ssub = s.add_subparsers(dest="suite_command", required=True)
    r = ssub.add_parser("run", help="run every scenario of a suite in lockstep and score it",
                        description="Run every scenario of a suite (simulator + service in "
                                    "lockstep) and score it from the simulator's truth.")
    _common(r)
    r.set_defaults(func=suite_run_command)
    w = sub.add_parser("sweep", help="a suite over a grid of parameter values",
                       description="Run a suite for every combination of parameter values; "
                                   "one results table and a plot of each score per parameter.")
    _common(w)
    w.add_argument("--param", action="append", required=True, metavar="KEY=V1,V2,...",
                   help="a dotted service-config key and its values, e.g. "
                        "planner.k_rep=100,200,400 (repeatable)")
    w.add_argument("--sample", type=int, default=None,
                   help="run a seeded random sample of N combinations instead of all")
    w.add_argument("--seed", type=int, default=0, help="seed of --sample (default 0)")
    w.set_defaults(func=sweep_command)


def select(runs: Sequence[RunSpec], only: str | None, limit: int | None) -> list[RunSpec]:
    out = list(runs)
    if only:
        pats = [p.strip() for p in only.split(",") if p.strip()]
        out = [r for r in out if any(fnmatch.fnmatchcase(r.name, p) for p in pats)]
        if not out:
            raise ConfigError("--only", only, "matches no run of the suite",
                              "give run names from the suite (see its results.csv)")
    return out[:limit] if limit is not None else out


def _workers(args: argparse.Namespace) -> int:
    if args.workers is not None and args.workers < 1:
        raise ConfigError("--workers", str(args.workers), "must be at least 1", "e.g. 2")
    return args.workers or os.cpu_count() or 1


def tasks_for(suite: Suite, runs: Sequence[RunSpec], out: Path, keep_tlogs: bool) -> list:
    from papf_companion.suite.run import RunTask

    return [RunTask(r, str(suite.service_config), suite.service_overrides, suite.max_sim_s,
                    suite.scoring.colregs, str(out.resolve()), keep_tlogs) for r in runs]


def validate_config(task: Any) -> None:
    """Build and load one run's service config (no simulator): a bad key stops here, exit 2."""
    from papf_companion.demo import run as demo
    from papf_companion.service.config import load_service_config
    from papf_companion.suite.run import base_config

    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        (d / "scenario.yaml").write_text(yaml.safe_dump(task.spec.scenario))
        (d / "base.yaml").write_text(yaml.safe_dump(base_config(task)))
        draft = demo.service_config_for(d / "scenario.yaml", d / "base.yaml",
                                        "tcp:127.0.0.1:5760", None, d)
        (d / "service.yaml").write_text(yaml.safe_dump(draft))
        try:
            load_service_config(d / "service.yaml")
        except ConfigError as exc:
            label = " ".join(f"{k}={v}" for k, v in task.spec.params)
            src = f"--param {label}" if label else str(task.service_config)
            raise ConfigError(src, exc.key, exc.problem, exc.fix) from None


def execute(suite: Suite, runs: Sequence[RunSpec], args: argparse.Namespace, title: str,
            extra_meta: dict[str, Any]) -> tuple[list[dict], list[dict], dict[str, Any]]:
    from papf_companion.suite.plots import plot_run, runs_to_plot
    from papf_companion.suite.progress import Progress, format_duration
    from papf_companion.suite.report import write_outputs
    from papf_companion.suite.runner import run_tasks

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    workers = _workers(args)
    tasks = tasks_for(suite, runs, out, args.keep_tlogs)
    backend = f"ray {args.ray}" if args.ray else "processes"
    print(f"suite {suite.name}: {len(tasks)} runs on {workers} workers ({backend}), "
          f"writing {out}", file=sys.stderr, flush=True)
    wall0 = time.monotonic()
    results = run_tasks(tasks, workers=workers, ray_address=args.ray,
                        on_done=Progress(len(tasks)))
    wall_s = time.monotonic() - wall0
    meta = {"suite": f"{suite.name} ({suite.source})", **extra_meta, "runs": len(tasks),
            "backend": f"{backend}, {workers} workers", "wall time": format_duration(wall_s),
            "simulated": f"{sum(r['row'].get('sim_s') or 0 for r in results):.0f} s",
            "command": " ".join(["papf-companion", *sys.argv[1:]])}
    rows, encounters = write_outputs(out, title, results, meta)
    for name in runs_to_plot(rows, args.plots):
        try:
            plot_run(out / "runs" / name)
        except Exception as exc:  # a figure that cannot be drawn must not lose the results
            print(f"suite: no track.png for {name}: {exc}", file=sys.stderr)
    meta["wall_s"] = wall_s
    return rows, encounters, meta


def _interrupt_on_sigterm() -> None:
    """SIGTERM stops a suite as Ctrl-C does: its workers and their simulators are stopped
    (runner._stop_workers) instead of being left running when this process ends."""
    def interrupt(_signum: int, _frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, interrupt)


def suite_run_command(args: argparse.Namespace) -> int:
    from papf_companion.suite.report import totals, totals_line

    _interrupt_on_sigterm()
    suite = load_suite(args.suite)
    runs = select(suite.runs, args.only, args.limit)
    validate_config(tasks_for(suite, runs[:1], args.out, False)[0])
    rows, encounters, _ = execute(suite, runs, args, f"Suite {suite.name}", {})
    t = totals(rows, encounters)
    print(f"suite {suite.name}: {totals_line(t)}; wrote {args.out / 'results.csv'}, "
          f"{args.out / 'summary.md'}", file=sys.stderr)
    return 0 if t["ok"] == t["runs"] else 1


def sweep_command(args: argparse.Namespace) -> int:
    from papf_companion.suite.plots import plot_sweep
    from papf_companion.suite.report import totals, totals_line
    from papf_companion.suite.sweep import (
        combinations,
        combo_scores,
        combos_markdown,
        parse_param,
        sweep_runs,
    )

    _interrupt_on_sigterm()
    suite = load_suite(args.suite)
    params = [parse_param(p) for p in args.param]
    names = [k for k, _ in params]
    combos = combinations(params, args.sample, args.seed)
    base_runs = select(suite.runs, args.only, args.limit)
    runs = sweep_runs(base_runs, combos)
    for i in range(len(combos)):
        validate_config(tasks_for(suite, runs[i * len(base_runs):][:1], args.out, False)[0])
    rows, encounters, _ = execute(
        suite, runs, args, f"Sweep over suite {suite.name}",
        {"parameters": ", ".join(f"{k} = {v}" for k, v in params),
         "combinations": len(combos)})
    scores = combo_scores(rows, encounters, combos)
    with (args.out / "summary.md").open("a", encoding="utf-8") as fh:
        fh.write("\n" + combos_markdown(scores, names))
    from papf_companion.suite.report import write_csv

    write_csv(args.out / "combos.csv", [{**s, **s["values"]} for s in scores],
              ["combo", *names, "runs", "ok_rate", "collisions", "near_misses",
               "colregs_pass_rate", "min_vessel_m", "mean_min_vessel_m", "mean_path_ratio"])
    plot_sweep(args.out / "sweep.png", scores, names)
    t = totals(rows, encounters)
    print(f"sweep {suite.name}: {len(combos)} combinations x {len(base_runs)} runs: "
          f"{totals_line(t)}; wrote {args.out / 'results.csv'}, {args.out / 'combos.csv'}, "
          f"{args.out / 'sweep.png'}", file=sys.stderr)
    return 0 if t["ok"] == t["runs"] else 1
