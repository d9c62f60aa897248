"""`papf-companion analyze LOG.tlog`: summary.json, track.png, timeseries.png, optional CSV.

Every input mistake (no such file, an empty file, a pipe or device, not a tlog, a bad scenario,
an unknown --csv type, an output directory that cannot be written) is one line on stderr and
exit status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from papf_companion.analysis.defaults import LINK_GAP_S, NEAR_MISS_M
from papf_companion.analysis.errors import LogError
from papf_companion.config.errors import ConfigError


def _positive(what: str, noun: str, unit: str) -> Callable[[str], float]:
    """An argparse type: a finite number > 0 of `what` (a `noun` in `unit`)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number of {what}") from None
        if not math.isfinite(value) or value <= 0.0:
            raise argparse.ArgumentTypeError(f"{text!r} must be a finite {noun} > 0 {unit}")
        return value

    return parse


_positive_m = _positive("metres", "distance", "m")
_positive_s = _positive("seconds", "duration", "s")


def register(subparsers: Any) -> None:
    """Add the `analyze` subcommand to the CLI's subparsers."""
    p = subparsers.add_parser(
        "analyze", help="analyse a MAVLink telemetry log (.tlog) from any ArduPilot vehicle",
        description="Summarise a tlog (vehicle, firmware, modes, travel, GPS, link, guided "
        "tracking, clearances and CPAs) into DIR/summary.json with a track and a time-series "
        "figure.")
    p.add_argument("log", help="the .tlog file")
    p.add_argument("--scenario", help="chart or simulator scenario YAML with the obstacles")
    p.add_argument("--events", help="the service's event log (JSON lines)")
    p.add_argument("--out", help="output directory (default: out/analyze/<log name>)")
    p.add_argument("--csv", metavar="TYPES",
                   help="also write DIR/messages.csv of these comma-separated message types "
                   "(wildcards as mavlogdump's --types: 'NAV_*,GPS*')")
    p.add_argument("--near-miss-m", type=_positive_m, default=NEAR_MISS_M,
                   help=f"near-miss distance in metres (default {NEAR_MISS_M:g})")
    p.add_argument("--link-gap-s", type=_positive_s, default=LINK_GAP_S,
                   help="silence beyond the usual heartbeat interval that counts as a link gap "
                   f"(default {LINK_GAP_S:g} s)")
    p.add_argument("--shadow", action="store_true",
                   help="compare the service's plans (--events) with what the boat did")
    p.add_argument("--no-figures", action="store_true", help="write summary.json only")
    p.add_argument("--no-progress", action="store_true", help="never draw a progress bar")
    p.set_defaults(func=run)


SIGNIFICANT_DIGITS = 10
"""Enough for 1 cm in latitude and 1 us in a day-long log, without float noise."""


def clean_json(value: Any) -> Any:
    """JSON-safe: numpy scalars to Python, NaN and infinities to null, floats to 10 digits."""
    if isinstance(value, dict):
        return {str(k): clean_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [clean_json(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, int | float | str):
        value = value.item()  # a numpy scalar
    if isinstance(value, float):
        return float(f"{value:.{SIGNIFICANT_DIGITS}g}") if math.isfinite(value) else None
    return value


def run(args: argparse.Namespace) -> int:
    """The `analyze` command; exit status 0, or 2 with one line on stderr for bad input."""
    painter = None
    if not args.no_figures:
        # Numpy and the drawing modules (which import nothing else) are loaded before the
        # drawing process is forked, so it shares them instead of importing them again; so
        # are the few modules both processes load later (numpy's masked arrays, which
        # np.median and matplotlib both use; logging and hashlib, for pymavlink and
        # matplotlib): the same CPU once instead of twice.
        import hashlib  # noqa: F401
        import logging  # noqa: F401

        import numpy.ma  # noqa: F401

        import papf_companion.analysis.series_drawing
        import papf_companion.analysis.track_drawing  # noqa: F401
        from papf_companion.analysis.painter import Painter

        # imports matplotlib on another core while the log is read (only in the command's own
        # process: see painter.can_fork)
        painter = Painter(own_process=getattr(args, "own_process", False))
    try:
        return _run(args, painter)
    except (LogError, ConfigError) as exc:
        print(f"papf-companion: error: {exc}", file=sys.stderr)
        return 2
    finally:
        if painter is not None:
            painter.close()


def _run(args: argparse.Namespace, painter: Any) -> int:
    # Numpy, shapely, pymap3d and matplotlib load only once the log is read, and only what
    # this log needs: a bad argument or a file that is no tlog is reported at once.
    from papf_companion.analysis.csv_export import parse_types
    from papf_companion.analysis.defaults import DECODED_TYPES
    from papf_companion.analysis.events import read_events
    from papf_companion.analysis.progress import ProgressBar
    from papf_companion.analysis.tlog import read_tlog

    if args.shadow and not args.events:
        raise LogError("--shadow needs --events EVENTS.jsonl: the plans to compare")
    csv_types = parse_types(args.csv) if args.csv else None
    chart = None
    if args.scenario:
        from papf_companion.chart import load_chart

        chart = load_chart(args.scenario)
    events = read_events(args.events) if args.events else None
    log = Path(args.log)
    out = Path(args.out) if args.out else Path("out") / "analyze" / log.stem
    bar = None
    if not args.no_progress and sys.stderr.isatty():
        bar = ProgressBar(sys.stderr, f"reading {log.name}")
    try:
        scan = read_tlog(log, (*DECODED_TYPES, *(csv_types.names if csv_types else ())), bar)
    finally:
        if bar is not None:
            bar.close()
    from papf_companion.analysis.csv_export import write_csv
    from papf_companion.analysis.report import human_summary
    from papf_companion.analysis.summary import analyze

    result = analyze(scan, file_name=log.name, chart=chart, events=events,
                     near_miss_m=args.near_miss_m, link_gap_s=args.link_gap_s)
    if args.shadow:
        from papf_companion.analysis.shadow import shadow_report

        result.summary["shadow"] = shadow_report(log, args.events)
    try:
        out.mkdir(parents=True, exist_ok=True)
        written = [out / "summary.json"]
        text = json.dumps(clean_json(result.summary), indent=1, allow_nan=False)
        (out / "summary.json").write_text(text + "\n", encoding="utf-8")
        if painter is not None:
            from papf_companion.analysis.figures import timeseries_plan
            from papf_companion.analysis.track_figure import track_plan

            painter.draw([("track", track_plan(result), out / "track.png"),
                          ("timeseries", timeseries_plan(result), out / "timeseries.png")])
            written += [out / "track.png", out / "timeseries.png"]
        if csv_types is not None:
            write_csv(scan, csv_types, out / "messages.csv")
            written.append(out / "messages.csv")
    except OSError as exc:
        raise LogError(f"{out}: cannot write the results ({exc.strerror or exc})") from None
    print(human_summary(result.summary))
    if "shadow" in result.summary:
        from papf_companion.analysis.shadow import shadow_line

        print(shadow_line(result.summary["shadow"]))
    print("wrote " + ", ".join(str(p) for p in written))
    return 0
