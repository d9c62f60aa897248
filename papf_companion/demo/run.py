"""`papf-companion demo`: the simulator and the service end to end, judged by ground truth.

Starts `sitl-boat` as a subprocess on a scenario (islands, a concave reef, AIS traffic), runs
the service against it over a real loopback TCP socket in lockstep (simulated time advances
only as the service answers, so the outcome is the same on an idle or a loaded machine; see
docs/sitl_boat.md) or, with --speedup N, paced against the wall clock, and
writes `summary.json`, `track.png`, both tlogs, the event log, the truth log and the service
config it generated (so the run can be repeated with `papf-companion run`). The verdict comes
from the simulator's truth, never from what the service believes.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from papf_companion.config.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_SCENARIO = ROOT / "config" / "sim" / "islands_traffic.yaml"
DEFAULT_CONFIG = ROOT / "config" / "service.yaml"


def register(sub: Any) -> None:
    p = sub.add_parser("demo", help="run sitl-boat and the service end to end; write a plot",
                       description=__doc__.splitlines()[0])
    p.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO,
                   help="simulator scenario with a `task:` (default: islands_traffic)")
    p.add_argument("--config", type=Path, default=DEFAULT_CONFIG,
                   help="service config to start from (default: config/service.yaml)")
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    p.add_argument("--speedup", type=float, default=None,
                   help="pace the simulator at N simulated seconds per wall second instead of "
                        "lockstep (to watch the run in a ground station)")
    p.add_argument("--seed", type=int, default=None,
                   help="the simulator's random seed (default: the scenario's)")
    p.add_argument("--max-sim-s", type=float, default=1500.0,
                   help="give up after this much simulated time (default 1500 s)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=demo_command)


def service_config_for(scenario: Path, base_config: Path, url: str, speedup: float | None,
                       out: Path) -> dict[str, Any]:
    """The service config of a demo run: the base file with chart, goals and link set.

    ``speedup`` None: the simulator runs in lockstep and the service joins it.
    """
    base = yaml.safe_load(base_config.read_text(encoding="utf-8")) or {}
    scen = yaml.safe_load(scenario.read_text(encoding="utf-8")) or {}
    task = scen.get("task") or {}
    if not isinstance(task, dict) or not task.get("goals"):
        raise ConfigError(str(scenario), "task.goals", "is missing",
                          "add `task: {goals: [{x_m: .., y_m: .., acceptance_radius_m: ..}]}`")
    cfg = dict(base)
    cfg["connection"] = {**(base.get("connection") or {}), "url": url}
    clock = dict(base.get("clock") or {})
    if speedup is None:
        clock.update({"time_scale": 1.0, "lockstep": True})
    else:
        clock.update({"time_scale": speedup, "lockstep": False})
    cfg["clock"] = clock
    chart = {k: v for k, v in (base.get("chart") or {}).items() if k == "margin_m"}
    chart["file"] = str(scenario.resolve())
    cfg["chart"] = chart
    cfg.pop("origin", None)
    goals = {k: v for k, v in (base.get("goals") or {}).items() if k == "acceptance_radius_m"}
    goals.update({"source": "config", "waypoints": task["goals"]})
    cfg["goals"] = goals
    cfg["logs"] = {**(base.get("logs") or {}), "dir": str(out.resolve())}
    guidance = dict(base.get("guidance") or {})
    guidance["engagement"] = "takeover"
    cfg["guidance"] = guidance
    return cfg


def pacing_args(speedup: float | None) -> list[str]:
    """sitl-boat's pacing flags: lockstep unless a speed-up is asked for."""
    return ["--lockstep"] if speedup is None else ["--speedup", f"{speedup:g}"]


def start_simulator(scenario: Path, speedup: float | None, out: Path,
                    seed: int | None = None) -> tuple[subprocess.Popen, int]:
    exe = Path(sys.executable).parent / "sitl-boat"
    cmd = [str(exe) if exe.exists() else "sitl-boat", "--scenario", str(scenario),
           "--listen", "tcp:127.0.0.1:0", *pacing_args(speedup),
           "--truth", str(out / "truth.jsonl"), "--tlog", str(out / "vehicle.tlog")]
    if seed is not None:
        cmd += ["--seed", str(seed)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    line = proc.stdout.readline()
    if "listening on tcp:127.0.0.1:" not in line:
        err = proc.stderr.read() if proc.stderr else ""
        proc.kill()
        raise RuntimeError(f"sitl-boat did not start: {line.strip()} {err.strip()}")
    port = int(line.split("tcp:127.0.0.1:")[1].split()[0])
    return proc, port


def stop_simulator(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(5)


def read_truth(path: Path) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    states: list[dict[str, Any]] = []
    summary: dict[str, Any] = {}
    if not path.exists():
        return states, summary
    for line in path.read_text(encoding="utf-8").splitlines():
        rec = json.loads(line)
        if "summary" in rec:
            summary = rec["summary"]
        elif "own" in rec:
            states.append(rec)
    return states, summary


def demo_command(args: argparse.Namespace) -> int:
    from papf_companion.service.config import load_service_config

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    for stale in ("truth.jsonl", "vehicle.tlog", "companion.tlog", "events.jsonl",
                  "summary.json", "track.png"):
        (out / stale).unlink(missing_ok=True)
    try:
        draft = service_config_for(args.scenario, args.config, "tcp:127.0.0.1:5760",
                                   args.speedup, out)
        (out / "service.yaml").write_text(yaml.safe_dump(draft, sort_keys=False))
        load_service_config(out / "service.yaml")  # validate before starting anything
    except (ConfigError, OSError) as exc:
        print(f"papf-companion: {exc}", file=sys.stderr)
        return 2
    wall0 = time.monotonic()
    proc, port = start_simulator(args.scenario, args.speedup, out, args.seed)
    try:
        url = f"tcp:127.0.0.1:{port}"
        draft["connection"]["url"] = url
        (out / "service.yaml").write_text(yaml.safe_dump(draft, sort_keys=False))
        cfg = load_service_config(out / "service.yaml")
        pace = "in lockstep" if args.speedup is None else f"at {args.speedup:g}x"
        print(f"demo: sitl-boat on {url} {pace}, scenario {args.scenario.name}",
              file=sys.stderr, flush=True)
        status = asyncio.run(run_service(cfg, out, args))
    finally:
        stop_simulator(proc)
    wall_s = time.monotonic() - wall0
    states, truth = read_truth(out / "truth.jsonl")
    from papf_companion.demo.summary import build_summary

    summary = build_summary(status, truth, states, args, wall_s, cfg, out)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    from papf_companion.demo.plot import plot_track

    plot_track(out / "track.png", args.scenario, states, cfg, summary)
    ok = summary["goals_reached"] == summary["goals_total"] and summary["collisions"] == 0
    print(f"demo: {'OK' if ok else 'FAILED'}: {summary['goals_reached']}/"
          f"{summary['goals_total']} goals in {summary['time_s']:.0f} s simulated "
          f"({wall_s:.1f} s wall), {summary['distance_m']:.0f} m, collisions "
          f"{summary['collisions']}, near misses {summary['near_misses']}, failsafes "
          f"{len(summary['failsafe_events'])}; wrote {out / 'summary.json'} and "
          f"{out / 'track.png'}", file=sys.stderr)
    return 0 if ok else 1


async def run_service(cfg: Any, out: Path, args: argparse.Namespace, *,
                      handle_signals: bool = True) -> Any:
    """Run the service to the end of the voyage. With `handle_signals`, SIGINT and SIGTERM end
    it as they end the service (HOLD, then exit); a caller that owns its signals (a suite
    worker, which must stop at once and take its simulator down) passes False."""
    from papf_companion.service.app import CompanionService
    from papf_companion.service.command import _progress_printer

    progress = None if args.quiet else _progress_printer()
    limit = args.max_sim_s

    def watch(st: Any) -> None:
        if progress is not None:
            progress(st)
        if st.t_s > limit:
            service.finish(st.t_s, f"--max-sim-s {limit:g} reached")

    stop = asyncio.Event()
    service = CompanionService(cfg, log_dir=out, progress=watch, exit_when_done=True)
    if handle_signals:
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, stop.set)
    status = await service.run(stop)
    if args.speedup is not None:
        # let the vehicle settle in HOLD for a moment of simulated time before truth is cut
        # (in lockstep the service itself stays on for that long, in vehicle time)
        await asyncio.sleep(max(0.1, 2.0 / args.speedup))
    return status

