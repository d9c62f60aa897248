"""The `papf-companion` command line: one subcommand per job.

Errors a user can fix (bad file, bad value) print one line naming the problem and exit 2;
they never end in a traceback.
"""

from __future__ import annotations

import argparse
import gc
import json
import sys
from pathlib import Path

from papf_companion.config.errors import ConfigError


def _cmd_plan(args: argparse.Namespace) -> int:
    import numpy as np

    from papf_companion.config.scenario import load_planner_scenario
    from papf_companion.reproduction.figures import plot_runs
    from papf_companion.reproduction.kinematic import aggregate_metrics, run_kinematic

    scenario = load_planner_scenario(args.scenario)
    params = scenario.params.with_variant(args.variant) if args.variant else scenario.params
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs = [
        run_kinematic(scenario.start, goal, scenario.obstacles, params, scenario.max_steps)
        for goal in scenario.goals
    ]
    doc: dict[str, object] = {
        "scenario": scenario.name,
        "variant": params.variant.value if params.variant else "custom",
        "runs": [
            {
                "goal": {"x_m": g.x_m, "y_m": g.y_m},
                "metrics": r.metrics.as_dict(),
                "path": {
                    "x_m": r.xy_m[:, 0].round(3).tolist(),
                    "y_m": r.xy_m[:, 1].round(3).tolist(),
                    "heading_enu_deg": np.degrees(r.heading_enu_rad).round(3).tolist(),
                    "speed_mps": r.speed_mps.round(3).tolist(),
                },
            }
            for g, r in zip(scenario.goals, runs, strict=True)
        ],
    }
    doc.update(aggregate_metrics([r.metrics for r in runs]))
    if len(runs) == 1:  # the common case: the path at the top level too
        doc["path"] = doc["runs"][0]["path"]  # type: ignore[index]
    (out / "run.json").write_text(json.dumps(doc, indent=1) + "\n")
    label = doc["variant"]
    plot_runs(
        runs,
        [f"{label} goal {i}" for i in range(len(runs))] if len(runs) > 1 else [label],
        scenario.obstacles,
        scenario.goals,
        params,
        f"{scenario.name} ({label})",
        out / "run.png",
        profiles=len(runs) <= 6,
    )
    for g, r in zip(scenario.goals, runs, strict=True):
        m = r.metrics
        print(
            f"goal ({g.x_m:.0f}, {g.y_m:.0f}): {m.status} in {m.steps} steps ({m.time_s:.1f} s), "
            f"path {m.path_length_m:.1f} m, max turn {m.max_turn_deg_per_step:.2f} deg/step, "
            f"min clearance {m.min_clearance_m:.1f} m"
        )
    print(f"wrote {out / 'run.json'} and {out / 'run.png'}")
    return 0 if all(r.metrics.reached for r in runs) else 1


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from papf_companion.reproduction.experiments import reproduce, sensitivity, sensitivity_markdown

    out = Path(args.out)
    results = reproduce(out)
    print((out / "table1.md").read_text(), end="")
    for v, m in results["crescent"].items():
        print(f"crescent {v}: {m['status']} after {m['steps']} steps")
    for v, r in results["reachability"].items():
        print(f"reachability {v}: {r['reached']} of {r['total']} goals reached")
    if args.sensitivity:
        rows = sensitivity()
        (out / "sensitivity.json").write_text(json.dumps(rows, indent=2) + "\n")
        (out / "sensitivity.md").write_text(sensitivity_markdown(rows))
        print(sensitivity_markdown(rows), end="")
    print(f"wrote {out}/results.json, table1.md and figures")
    return 0


def _version() -> str:
    """The installed distribution's version (what pip installed), else the package's."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("papf-companion")
    except PackageNotFoundError:
        from papf_companion import __version__

        return __version__


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="papf-companion", description=__doc__)
    parser.add_argument("--version", action="version", version=f"papf-companion {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="run the planner on a scenario in the kinematic loop")
    p.add_argument("scenario", help="planner scenario YAML (config/scenarios/)")
    p.add_argument("--variant", choices=["tapf", "al", "al_va", "papf"], default=None)
    p.add_argument("--out", required=True, help="output directory for run.json and run.png")
    p.set_defaults(func=_cmd_plan)
    r = sub.add_parser("reproduce", help="the paper's three experiments")
    r.add_argument("--out", default="out/reproduce", help="output directory")
    r.add_argument(
        "--sensitivity",
        action="store_true",
        help="also sweep the predictive range d_prd and write sensitivity.json/.md",
    )
    r.set_defaults(func=_cmd_reproduce)
    from papf_companion.analysis import command as analysis_command
    from papf_companion.demo import run as demo
    from papf_companion.preflight import command as preflight_command
    from papf_companion.service import command as service_command
    from papf_companion.suite import command as suite_command

    service_command.register(sub)
    demo.register(sub)
    analysis_command.register(sub)
    suite_command.register(sub)
    preflight_command.register(sub)
    return parser


def _analyze_parser() -> argparse.ArgumentParser:
    """The parser with only `analyze`: a log analysis needs none of the service's and the
    simulator's imports (asyncio, yaml), which are a tenth of its run on a small log."""
    from papf_companion.analysis import command as analysis_command

    parser = argparse.ArgumentParser(prog="papf-companion", description=__doc__)
    analysis_command.register(parser.add_subparsers(dest="command", required=True))
    return parser


def main(argv: list[str] | None = None) -> int:
    words = sys.argv[1:] if argv is None else argv
    own_analysis = argv is None and words[:1] == ["analyze"]
    if own_analysis:
        # A log analysis is one pass that makes a message object per decoded record and no
        # garbage cycles to speak of (the same peak memory either way): Python's cyclic
        # collector, which walks the live objects again and again as they pile up, was a
        # tenth of the CPU of the copter test log and a sixth of a small boat log's. Only
        # in the command's own process: a program calling `main` keeps its collector.
        gc.disable()
    parser = _analyze_parser() if words[:1] == ["analyze"] else build_parser()
    args = parser.parse_args(argv)
    args.own_process = argv is None  # started as the console command, not called from a program
    try:
        return int(args.func(args))
    except ConfigError as exc:
        print(f"papf-companion: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # output piped into a pager or `head` that closed early
        sys.stderr.close()
        return 0
    finally:
        if own_analysis:
            # Nor at exit, where the interpreter's last collection would walk everything
            # still alive (numpy's, pymavlink's and the log's objects) to free memory the
            # system takes back anyway: frozen, it is skipped; the rest of the shutdown
            # (atexit, flushing) is as ever. That collection was most of the exit, which
            # took 0.18 to 0.20 s after the analysis against 0.05 to 0.06 s frozen.
            gc.freeze()


if __name__ == "__main__":
    sys.exit(main())
