"""Messages per second of `papf-companion analyze` against pymavlink's `mavlogdump.py`.

Both tools parse every record of the same tlogs (the real logs in ../shared/data/tlogs, or the
files given), each run as a user runs it: a fresh process from this venv, timed on the wall
clock from start to exit, output thrown away.

    mavlogdump  python -m pymavlink.tools.mavlogdump -q LOG
    analyze     python -m papf_companion.cli analyze LOG --out TMP --no-figures --no-progress
    + figures   the same with the two PNGs drawn (for information; not part of the target)

Each repeat runs every (file, tool) pair once, in a fresh random order, so machine noise hits
all alike; the figure per pair is the median over repeats. Messages are the records pymavlink
decodes (BAD_DATA excluded), the same count for both tools. Per-file and total throughput are
reported, the total as all messages over the sum of the median times, with the ratio
analyze / mavlogdump; the target is a ratio of at least 2. Both tools' fixed start-up (a
one-record tlog) is measured too, and throughput without it shown beside, since on small logs
the start-up is a large part of either tool's time.

    .venv/bin/python bench/analyze_speed.py            # table
    .venv/bin/python bench/analyze_speed.py --json     # one JSON object
    .venv/bin/python bench/analyze_speed.py --quick    # fewer repeats
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis.tlog import read_tlog

TARGET_RATIO = 2.0
SHARED_TLOGS = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "tlogs"
SEED = 20240612
TOOLS = ("mavlogdump", "analyze", "analyze_figures")


def command(tool: str, log: Path, out: Path) -> list[str]:
    if tool == "mavlogdump":
        return [sys.executable, "-m", "pymavlink.tools.mavlogdump", "-q", str(log)]
    cmd = [sys.executable, "-m", "papf_companion.cli", "analyze", str(log), "--out", str(out),
           "--no-progress"]
    return cmd if tool == "analyze_figures" else [*cmd, "--no-figures"]


def time_run(cmd: list[str]) -> float:
    start = time.perf_counter()
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=False)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {done.stderr.decode(errors='replace')}")
    return elapsed


def one_record_log(path: Path) -> Path:
    """A tlog of one heartbeat: what each tool costs before it reads anything."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    hb = mavlink.MAVLink_heartbeat_message(11, 3, 1, 0, 3, 3).pack(mav)
    path.write_bytes(struct.pack(">Q", 1_700_000_000_000_000) + bytes(hb))
    return path


def run(logs: list[Path], repeats: int) -> dict[str, object]:
    messages = {log.name: read_tlog(log).message_total for log in logs}
    rng = random.Random(SEED)
    with tempfile.TemporaryDirectory() as tmp:
        tmp_dir = Path(tmp)
        tiny = one_record_log(tmp_dir / "one_record.tlog")
        items = [(log, tool) for log in [*logs, tiny] for tool in TOOLS]
        for log, tool in items[:: len(TOOLS)]:  # warm the file cache and the bytecode
            time_run(command(tool, log, tmp_dir / "warm"))
        samples: dict[tuple[str, str], list[float]] = {(lg.name, t): [] for lg, t in items}
        for _ in range(repeats):
            rng.shuffle(items)
            for log, tool in items:
                samples[(log.name, tool)].append(time_run(command(tool, log, tmp_dir / "o")))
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
        row["ratio"] = round(med[(log.name, "mavlogdump")] / med[(log.name, "analyze")], 2)
        per_file.append(row)
    total_n = sum(messages.values())
    total = {tool: sum(med[(log.name, tool)] for log in logs) for tool in TOOLS}
    net = {tool: total[tool] - startup[tool] * len(logs) for tool in TOOLS}
    ratio = total["mavlogdump"] / total["analyze"]
    result: dict[str, object] = {
        "messages_total": total_n,
        "mavlogdump_msgs_per_s": round(total_n / total["mavlogdump"]),
        "analyze_msgs_per_s": round(total_n / total["analyze"]),
        "analyze_with_figures_msgs_per_s": round(total_n / total["analyze_figures"]),
        "ratio_analyze_to_mavlogdump": round(ratio, 2),
        "mavlogdump_msgs_per_s_without_startup": round(total_n / net["mavlogdump"]),
        "analyze_msgs_per_s_without_startup": round(total_n / net["analyze"]),
        "ratio_without_startup": round(net["mavlogdump"] / net["analyze"], 2),
        "startup_s": {tool: round(v, 3) for tool, v in startup.items()},
        "target_ratio": TARGET_RATIO,
        "meets_target": bool(ratio >= TARGET_RATIO),
        "files": per_file,
        "_repeats": repeats,
    }
    return result


def print_table(r: dict[str, object]) -> None:
    print(f"tlog parsing, whole files, median of {r['_repeats']} runs per file and tool "
          "(fresh process each, wall clock)")
    head = (f"{'file':<32} {'messages':>8} | {'mavlogdump':>10} {'msg/s':>8} | "
            f"{'analyze':>8} {'msg/s':>8} | {'ratio':>5} | {'+figures':>8}")
    print(head)
    print("-" * len(head))
    files = r["files"]
    assert isinstance(files, list)
    for f in files:
        print(f"{f['file']:<32} {f['messages']:>8} | {f['mavlogdump_s']:>9.2f}s "
              f"{f['mavlogdump_msgs_per_s']:>8} | {f['analyze_s']:>7.2f}s "
              f"{f['analyze_msgs_per_s']:>8} | {f['ratio']:>5.2f} | "
              f"{f['analyze_figures_s']:>7.2f}s")
    print("-" * len(head))
    print(f"{'total':<32} {r['messages_total']:>8} | {'':>10} {r['mavlogdump_msgs_per_s']:>8} | "
          f"{'':>8} {r['analyze_msgs_per_s']:>8} | {r['ratio_analyze_to_mavlogdump']:>5.2f} |")
    su = r["startup_s"]
    assert isinstance(su, dict)
    print(f"start-up (one-record log): mavlogdump {su['mavlogdump']:.2f} s, analyze "
          f"{su['analyze']:.2f} s, analyze with figures {su['analyze_figures']:.2f} s")
    print(f"without start-up: mavlogdump {r['mavlogdump_msgs_per_s_without_startup']} msg/s, "
          f"analyze {r['analyze_msgs_per_s_without_startup']} msg/s, ratio "
          f"{r['ratio_without_startup']:.2f}")
    verdict = "meets" if r["meets_target"] else "misses"
    print(f"analyze {verdict} the target of >= {r['target_ratio']:g}x mavlogdump's throughput "
          f"(total, start-up included)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("logs", nargs="*", type=Path, help="tlogs (default: the shared logs)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a rough figure)")
    args = parser.parse_args(argv)
    logs = args.logs or sorted(SHARED_TLOGS.glob("*.tlog"))
    if not logs:
        parser.error(f"no tlogs given and none in {SHARED_TLOGS}")
    result = run(logs, 2 if args.quick else 5)
    if args.json:
        print(json.dumps({k: v for k, v in result.items() if not k.startswith("_")}))
    else:
        print_table(result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
