"""Messages per second of `papf-companion analyze` against pymavlink's `mavlogdump.py`.

Both tools parse every record of the same tlogs (the test logs in tests/data/tlogs, or the
files given), each run as a user runs it: a fresh process from this venv, timed on the wall
clock from start to exit, output thrown away.

    mavlogdump     python -m pymavlink.tools.mavlogdump -q LOG
    analyze        python -m papf_companion.cli analyze LOG --out TMP --no-progress
                   (the default command: summary.json and the two figures)
    --no-figures   the same with --no-figures (summary.json only)

Before timing, the project's modules are compiled to bytecode (`compileall`), as `pip install`
does for an installed package and did for pymavlink's: with PYTHONDONTWRITEBYTECODE set, as in
some shells and containers, each analyze run would otherwise recompile the project's sources
(about 0.07 s of CPU a run) while mavlogdump's modules load compiled.

Each repeat runs every (file, tool) triple once, in a fresh random order, so machine noise hits
all alike; the figure per pair is the median over repeats. Messages are the records pymavlink
decodes (BAD_DATA excluded), the same count for both tools. Throughput and the ratio to
mavlogdump's are reported per file and in total (all messages over the sum of the median
times), for the default command and for --no-figures alike. The targets are a total ratio of
at least 2 with the figures and 2.5 without, start-up included; the verdict is given for
both. Each tool's fixed start-up (a one-record tlog) is measured too, and throughput without
it shown, since on small logs the start-up is a large part of either tool's time.

    .venv/bin/python bench/analyze_speed.py            # table
    .venv/bin/python bench/analyze_speed.py --json     # one JSON object
    .venv/bin/python bench/analyze_speed.py --quick    # fewer repeats
"""

from __future__ import annotations

import argparse
import compileall
import importlib.util
import json
import random
import resource
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis.tlog import read_tlog

TARGET_RATIO = {"analyze": 2.0, "analyze_no_figures": 2.5}
"""Total throughput over mavlogdump's, start-up included: with the two figures, and without."""
TEST_TLOGS = Path(__file__).resolve().parents[1] / "tests" / "data" / "tlogs"
SEED = 20240612
TOOLS = ("mavlogdump", "analyze", "analyze_no_figures")
ANALYZE_TOOLS = ("analyze", "analyze_no_figures")
LABELS = {"analyze": "analyze (default, with figures)",
          "analyze_no_figures": "analyze --no-figures"}


def command(tool: str, log: Path, out: Path) -> list[str]:
    if tool == "mavlogdump":
        return [sys.executable, "-m", "pymavlink.tools.mavlogdump", "-q", str(log)]
    cmd = [sys.executable, "-m", "papf_companion.cli", "analyze", str(log), "--out", str(out),
           "--no-progress"]
    return cmd if tool == "analyze" else [*cmd, "--no-figures"]


CPU: dict[tuple[str, str], list[float]] = {}
"""CPU seconds (user + system, the command and every process it started) per (file, tool)."""


def time_run(cmd: list[str], cpu: list[float] | None = None) -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=False)
    elapsed = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {done.stderr.decode(errors='replace')}")
    if cpu is not None:
        cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return elapsed


def one_record_log(path: Path) -> Path:
    """A tlog of one heartbeat: what each tool costs before it reads anything."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    hb = mavlink.MAVLink_heartbeat_message(11, 3, 1, 0, 3, 3).pack(mav)
    path.write_bytes(struct.pack(">Q", 1_700_000_000_000_000) + bytes(hb))
    return path


def compile_project() -> Path:
    """Write the bytecode of the papf_companion the commands will import (as an install does)."""
    spec = importlib.util.find_spec("papf_companion")
    assert spec is not None and spec.origin is not None
    package = Path(spec.origin).parent
    compileall.compile_dir(package, quiet=1)
    return package


def run(logs: list[Path], repeats: int) -> dict[str, object]:
    messages = {log.name: read_tlog(log).message_total for log in logs}
    compile_project()
    rng = random.Random(SEED)
    with tempfile.TemporaryDirectory() as tmp:
        tmp_dir = Path(tmp)
        tiny = one_record_log(tmp_dir / "one_record.tlog")
        items = [(log, tool) for log in [*logs, tiny] for tool in TOOLS]
        # Warm the file cache (each log once) and each command's bytecode and font cache.
        for log, tool in [*((lg, "mavlogdump") for lg in logs), *((tiny, t) for t in TOOLS)]:
            time_run(command(tool, log, tmp_dir / "warm"))
        samples: dict[tuple[str, str], list[float]] = {(lg.name, t): [] for lg, t in items}
        for _ in range(repeats):
            rng.shuffle(items)
            for log, tool in items:
                cpu = CPU.setdefault((log.name, tool), [])
                samples[(log.name, tool)].append(time_run(command(tool, log, tmp_dir / "o"), cpu))
    med = {k: statistics.median(v) for k, v in samples.items()}
    startup = {tool: med[(tiny.name, tool)] for tool in TOOLS}
    per_file = []
    for log in logs:
        n = messages[log.name]
        row: dict[str, object] = {"file": log.name, "messages": n}
        for tool in TOOLS:
            t = med[(log.name, tool)]
            row[f"{tool}_s"] = round(t, 3)
            row[f"{tool}_msgs_per_s"] = round(n / t)
            parse = t - startup[tool]
            row[f"{tool}_msgs_per_s_without_startup"] = round(n / parse) if parse > 0 else None
        for tool in ANALYZE_TOOLS:
            row[f"{tool}_ratio"] = round(med[(log.name, "mavlogdump")] / med[(log.name, tool)], 2)
        per_file.append(row)
    total_n = sum(messages.values())
    total = {tool: sum(med[(log.name, tool)] for log in logs) for tool in TOOLS}
    net = {tool: total[tool] - startup[tool] * len(logs) for tool in TOOLS}
    result: dict[str, object] = {"messages_total": total_n, "total_s": {
        tool: round(v, 3) for tool, v in total.items()}}
    measurable = all(v > 0 for v in net.values())  # not for logs as small as the one-record one
    for tool in TOOLS:
        result[f"{tool}_msgs_per_s"] = round(total_n / total[tool])
        result[f"{tool}_msgs_per_s_without_startup"] = (round(total_n / net[tool])
                                                        if measurable else None)
    for tool in ANALYZE_TOOLS:
        ratio = total["mavlogdump"] / total[tool]
        result[f"{tool}_ratio"] = round(ratio, 2)
        result[f"{tool}_ratio_without_startup"] = (round(net["mavlogdump"] / net[tool], 2)
                                                   if measurable else None)
        result[f"{tool}_meets_target"] = bool(ratio >= TARGET_RATIO[tool])
    cpu_total = {tool: sum(statistics.median(CPU[(log.name, tool)]) for log in logs)
                 for tool in TOOLS}
    result["cpu_total_s"] = {tool: round(v, 3) for tool, v in cpu_total.items()}
    result["cpu_startup_s"] = {tool: round(statistics.median(CPU[(tiny.name, tool)]), 3)
                               for tool in TOOLS}
    result.update({"startup_s": {tool: round(v, 3) for tool, v in startup.items()},
                   "target_ratio": dict(TARGET_RATIO), "files": per_file, "_repeats": repeats})
    return result


def print_table(r: dict[str, object]) -> None:
    print(f"tlog parsing, whole files, median of {r['_repeats']} runs per file and command "
          "(fresh process each, wall clock); ratio = mavlogdump time / analyze time")
    head = (f"{'file':<32} {'messages':>8} | {'mavlogdump':>10} | {'analyze':>8} {'ratio':>5} | "
            f"{'--no-figures':>12} {'ratio':>5}")
    print(head)
    print("-" * len(head))
    files = r["files"]
    assert isinstance(files, list)
    for f in files:
        print(f"{f['file']:<32} {f['messages']:>8} | {f['mavlogdump_s']:>9.2f}s | "
              f"{f['analyze_s']:>7.2f}s {f['analyze_ratio']:>5.2f} | "
              f"{f['analyze_no_figures_s']:>11.2f}s {f['analyze_no_figures_ratio']:>5.2f}")
    print("-" * len(head))
    tot = r["total_s"]
    assert isinstance(tot, dict)
    print(f"{'total':<32} {r['messages_total']:>8} | {tot['mavlogdump']:>9.2f}s | "
          f"{tot['analyze']:>7.2f}s {r['analyze_ratio']:>5.2f} | "
          f"{tot['analyze_no_figures']:>11.2f}s {r['analyze_no_figures_ratio']:>5.2f}")
    print(f"{'msg/s':<32} {'':>8} | {r['mavlogdump_msgs_per_s']:>10} | "
          f"{r['analyze_msgs_per_s']:>8} {'':>5} | {r['analyze_no_figures_msgs_per_s']:>12}")
    su = r["startup_s"]
    assert isinstance(su, dict)
    print(f"start-up (one-record log): mavlogdump {su['mavlogdump']:.2f} s, analyze "
          f"{su['analyze']:.2f} s, analyze --no-figures {su['analyze_no_figures']:.2f} s")
    if r["analyze_ratio_without_startup"] is not None:
        print(f"without start-up: mavlogdump {r['mavlogdump_msgs_per_s_without_startup']} msg/s, "
              f"analyze {r['analyze_msgs_per_s_without_startup']} msg/s (ratio "
              f"{r['analyze_ratio_without_startup']:.2f}), --no-figures "
              f"{r['analyze_no_figures_msgs_per_s_without_startup']} msg/s (ratio "
              f"{r['analyze_no_figures_ratio_without_startup']:.2f})")
    cpu, cpu_su = r["cpu_total_s"], r["cpu_startup_s"]
    assert isinstance(cpu, dict) and isinstance(cpu_su, dict)
    print(f"CPU (user + system, all processes; median per file, summed): mavlogdump "
          f"{cpu['mavlogdump']:.2f} s, analyze {cpu['analyze']:.2f} s, --no-figures "
          f"{cpu['analyze_no_figures']:.2f} s; one-record log {cpu_su['mavlogdump']:.2f}, "
          f"{cpu_su['analyze']:.2f}, {cpu_su['analyze_no_figures']:.2f} s")
    targets = r["target_ratio"]
    assert isinstance(targets, dict)
    for tool in ANALYZE_TOOLS:
        verdict = "meets" if r[f"{tool}_meets_target"] else "misses"
        print(f"{LABELS[tool]}: {r[f'{tool}_ratio']:.2f}x mavlogdump's total throughput "
              f"(start-up included): {verdict} the >= {targets[tool]:g}x target")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("logs", nargs="*", type=Path, help="tlogs (default: the test logs)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a rough figure)")
    args = parser.parse_args(argv)
    logs = args.logs or sorted(TEST_TLOGS.glob("*.tlog"))
    if not logs:
        parser.error(f"no tlogs given and none in {TEST_TLOGS}")
    result = run(logs, 2 if args.quick else 5)
    if args.json:
        print(json.dumps({k: v for k, v in result.items() if not k.startswith("_")}))
    else:
        print_table(result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
