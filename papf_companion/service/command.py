"""`papf-companion run` and `papf-companion check-config`: the service at the command line.

`run` exits 0 after SIGINT/SIGTERM (having stopped commanding, requested HOLD when configured
and flushed its logs), 2 on a bad config, 1 when it ends for any other reason.
"""

from __future__ import annotations

import argparse
import asyncio
import signal
import sys
from pathlib import Path
from typing import Any

from papf_companion.config.errors import ConfigError


def register(sub: Any) -> None:
    run = sub.add_parser("run", help="run the companion service against an autopilot",
                         description="Run the service: MAVLink in, PAPF guidance out.")
    run.add_argument("--config", required=True, type=Path, help="service YAML file")
    run.add_argument("--connect", metavar="URL",
                     help="tcp:HOST:PORT, udpin:HOST:PORT, udpout:HOST:PORT or /dev/ttyX:BAUD "
                          "(overrides connection.url)")
    run.add_argument("--log-dir", type=Path, help="write companion.tlog and events.jsonl here "
                                                  "(overrides logs.dir)")
    run.add_argument("--time-scale", type=float, metavar="N",
                     help="vehicle seconds per wall second (overrides clock.time_scale; the "
                          "simulator's --speedup)")
    run.add_argument("--exit-when-done", action="store_true",
                     help="exit 0 once the last goal is reached (default: keep running)")
    run.add_argument("--shadow", action="store_true",
                     help="plan, log and tell the ground station, but never send a target, a "
                          "mode change or an arm command (sets guidance.mode: shadow)")
    run.add_argument("--quiet", action="store_true", help="no progress lines")
    run.set_defaults(func=run_command)
    chk = sub.add_parser("check-config", help="validate a service YAML file (exit 2 if bad)")
    chk.add_argument("config", type=Path)
    chk.set_defaults(func=check_command)


def check_command(args: argparse.Namespace) -> int:
    from papf_companion.service.config import load_service_config

    try:
        cfg = load_service_config(args.config)
    except ConfigError as exc:
        print(f"papf-companion: {exc}", file=sys.stderr)
        return 2
    goals = (f"{len(cfg.goals.waypoints)} waypoint(s) from the file"
             if cfg.goals.source == "config" else "the autopilot's mission")
    print(f"{args.config}: ok — connect {cfg.connection.url}, guidance "
          f"{cfg.guidance.rate_hz:g} Hz via {cfg.guidance.command} ({cfg.guidance.mode}), "
          f"engagement "
          f"{cfg.guidance.engagement}, goals: {goals}, {len(cfg.chart.polygons)} static "
          f"obstacle(s)")
    for warning in cfg.chart.warnings:  # repairs the chart reader made: worth a look
        print(f"papf-companion: chart warning: {warning}", file=sys.stderr)
    return 0


def run_command(args: argparse.Namespace) -> int:
    import dataclasses

    from papf_companion.service.app import CompanionService, NmeaSourceError
    from papf_companion.service.config import load_service_config

    try:
        cfg = load_service_config(args.config, url=args.connect)
    except ConfigError as exc:
        print(f"papf-companion: {exc}", file=sys.stderr)
        return 2
    if args.time_scale is not None:
        if not 0 < args.time_scale <= 1000:
            print("papf-companion: --time-scale must be in (0, 1000]", file=sys.stderr)
            return 2
        cfg = dataclasses.replace(cfg, clock=dataclasses.replace(cfg.clock,
                                                                 time_scale=args.time_scale))
    log_dir = args.log_dir if args.log_dir is not None else cfg.logs.dir
    if log_dir is not None and (cfg.logs.tlog or cfg.logs.events):
        problem = log_dir_problem(log_dir)
        if problem is not None:
            where = "--log-dir" if args.log_dir is not None else f"{cfg.source}: logs.dir"
            print(f"papf-companion: {where} {log_dir}: {problem}; give a directory this user "
                  f"can write to", file=sys.stderr)
            return 2
    problem = shadow_problem(cfg, args.shadow, CompanionService)
    if problem:
        print(f"papf-companion: {problem}", file=sys.stderr)
        return 2
    if args.shadow:
        cfg = dataclasses.replace(cfg, guidance=dataclasses.replace(cfg.guidance,
                                                                    mode="shadow"))
    progress = None if args.quiet else _progress_printer()
    service = CompanionService(cfg, log_dir=args.log_dir, progress=progress,
                               exit_when_done=args.exit_when_done,
                               shadow=cfg.guidance.mode == "shadow")
    print(f"papf-companion: connecting to {cfg.connection.url}", file=sys.stderr, flush=True)
    try:
        return asyncio.run(_run(service, args.exit_when_done, progress))
    except NmeaSourceError as exc:
        print(f"papf-companion: {exc}; check contacts.nmea in {cfg.source or 'the config'} "
              "(a free UDP port, or the serial device of the AIS receiver)", file=sys.stderr)
        return 2


def log_dir_problem(path: Path) -> str | None:
    """Why the logs cannot be written under `path` (None if they can): create it, write and
    remove a probe file, so the answer is the operating system's, not a guess from modes."""
    import tempfile

    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".probe-"):
            pass
    except OSError as exc:
        return f"cannot write there ({exc.strerror or exc})"
    return None


def shadow_problem(cfg: Any, shadow_flag: bool, service_cls: Any) -> str | None:
    """Why shadow mode cannot start, or None. A service class honours it only if it says so
    (``SUPPORTS_SHADOW = True``): a shadow run that steered would be worse than none."""
    if not (shadow_flag or cfg.guidance.mode == "shadow"):
        return None
    if shadow_flag and cfg.guidance.engagement == "takeover":
        return (f"--shadow: {cfg.source}: guidance.engagement is takeover, which changes the "
                "mode and arms; shadow mode never does: set guidance.engagement: wait")
    if not getattr(service_cls, "SUPPORTS_SHADOW", False):
        return ("guidance.mode shadow: this service does not honour shadow mode yet and would "
                "steer; refusing to start (run without --shadow / set guidance.mode: steer)")
    return None


async def _console(service: Any, progress: Any) -> None:
    """The progress line also while no guidance cycle runs (no link yet, a dead link)."""
    while True:
        await asyncio.sleep(1.0)
        progress(service.status)


async def _run(service: Any, exit_when_done: bool, progress: Any = None) -> int:
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    signalled: list[int] = []

    def on_signal(sig: int) -> None:
        signalled.append(sig)
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, on_signal, sig)
    console = asyncio.create_task(_console(service, progress)) if progress else None
    try:
        status = await service.run(stop)
    finally:
        if console is not None:
            console.cancel()
    if signalled:
        print(f"papf-companion: stopped by {signal.Signals(signalled[0]).name}; "
              f"{status.goals_reached}/{status.goals_total} goals reached", file=sys.stderr)
        return 0
    if exit_when_done and status.finished:
        print(f"papf-companion: all {status.goals_total} goals reached", file=sys.stderr)
        return 0
    return 1


def _progress_printer() -> Any:
    """Lines on stderr (operator/console.py): every few vehicle seconds while linked, "no
    link" while not, at once on a change; the wall clock is read here, at the edge."""
    import time

    from papf_companion.operator.console import ConsoleLine

    console = ConsoleLine()

    def show(st: Any) -> None:
        line = console.update(st, time.monotonic())
        if line is not None:
            print(line, file=sys.stderr, flush=True)

    return show
