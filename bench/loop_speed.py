"""How fast a whole voyage runs with the service in the loop, in lockstep.

Runs the demo's scenario (config/sim/islands_traffic.yaml: an island, a crescent reef, a
head-on and a crossing vessel) the way `papf-companion demo` does: `sitl-boat --lockstep` and
`papf-companion run` as two processes on loopback TCP, the service joined to the simulator's
TIMESYNC handshake, until the goal is reached. Reports

* `sim_seconds_per_wall_second`: simulated voyage time over the wall time from the
  simulator's ready line to the service's exit (start-up and boot included);
* `service_cpu_ms_per_cycle`: the service's CPU time while it ran (its own `keepup` event:
  process time from the start of its run loop to its stop) per guidance cycle, with the
  planner's share of it (`planner_cpu_ms_per_cycle`, time inside the planner's `plan`);
* `sim_cpu_ms_per_sim_s`: the simulator's CPU time (user + system, from the kernel's
  accounting of the child process, start-up included) per simulated second.

    python bench/loop_speed.py [--runs 1] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from papf_companion.demo.run import DEFAULT_CONFIG, DEFAULT_SCENARIO, read_truth, service_config_for

BIN = Path(sys.executable).parent


def _wait_cpu_s(proc: subprocess.Popen[str]) -> float:
    """Reap a child and return its user + system CPU seconds."""
    _, _, usage = os.wait4(proc.pid, 0)
    proc.returncode = 0
    return usage.ru_utime + usage.ru_stime


def run_once(scenario: Path) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        truth = out / "truth.jsonl"
        sim = subprocess.Popen(
            [str(BIN / "sitl-boat"), "--listen", "tcp:127.0.0.1:0", "--lockstep",
             "--scenario", str(scenario), "--truth", str(truth)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert sim.stdout is not None
        line = sim.stdout.readline()
        port = int(line.split("tcp:127.0.0.1:")[1].split()[0])
        t0 = time.perf_counter()
        cfg = service_config_for(scenario, DEFAULT_CONFIG, f"tcp:127.0.0.1:{port}", None, out)
        (out / "service.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
        service = subprocess.Popen(
            [str(BIN / "papf-companion"), "run", "--config", str(out / "service.yaml"),
             "--exit-when-done", "--quiet", "--log-dir", str(out)],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            service_cpu_total_s = _wait_cpu_s(service)
            wall_s = time.perf_counter() - t0
        finally:
            if service.returncode is None and service.poll() is None:
                service.kill()
            sim.terminate()
        sim_cpu_s = _wait_cpu_s(sim)
        states, summary = read_truth(truth)
        events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
        keepup = next(e for e in events if e["event"] == "keepup")
        finished = any(e["event"] == "finished" for e in events)
        sim_s = float(states[-1]["t_s"]) if states else 0.0
    cycles = max(1, int(keepup["cycles"]))
    result: dict[str, Any] = {
        "sim_s": sim_s, "wall_s": wall_s, "finished": finished, "cycles": cycles,
        "ratio": sim_s / wall_s,
        "service_cpu_ms_per_cycle": 1000.0 * keepup["cpu_s"] / cycles,
        "service_cpu_total_s": service_cpu_total_s,
        "sim_cpu_ms_per_sim_s": 1000.0 * sim_cpu_s / max(sim_s, 1e-9),
        "late_replies": summary.get("lockstep", {}).get("late_replies"),
    }
    planner = keepup.get("planner_cpu_s")
    result["planner_cpu_ms_per_cycle"] = None if planner is None else 1000.0 * planner / cycles
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1, help="voyages (default 1); medians")
    parser.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    runs = [run_once(args.scenario) for _ in range(max(1, args.runs))]

    def med(key: str) -> float | None:
        values = [r[key] for r in runs if r[key] is not None]
        return statistics.median(values) if values else None

    planner = med("planner_cpu_ms_per_cycle")
    service = med("service_cpu_ms_per_cycle")
    share = None if planner is None or not service else planner / service
    figures = {
        "sim_seconds_per_wall_second": round(med("ratio") or 0.0, 1),
        "service_cpu_ms_per_cycle": round(service or 0.0, 3),
        "planner_cpu_ms_per_cycle": None if planner is None else round(planner, 3),
        "planner_share_of_service_cpu": None if share is None else round(share, 3),
        "sim_cpu_ms_per_sim_s": round(med("sim_cpu_ms_per_sim_s") or 0.0, 3),
        "voyage_sim_s": round(med("sim_s") or 0.0, 1),
        "voyage_wall_s": round(med("wall_s") or 0.0, 2),
        "guidance_cycles": int(med("cycles") or 0),
        "late_replies": max(int(r["late_replies"] or 0) for r in runs),
        "all_finished": all(r["finished"] for r in runs),
        "runs": len(runs),
        "cpu_count": os.cpu_count(),
    }
    if args.json:
        print(json.dumps(figures))
        return 0 if figures["all_finished"] else 1
    print(f"voyage in lockstep with the service in the loop: {args.scenario.name}, "
          f"{len(runs)} run(s), medians")
    rows = [("simulated s per wall s", f"{figures['sim_seconds_per_wall_second']:.1f}"),
            ("voyage simulated / wall", f"{figures['voyage_sim_s']:.0f} s / "
                                        f"{figures['voyage_wall_s']:.1f} s"),
            ("service CPU per cycle", f"{figures['service_cpu_ms_per_cycle']:.3f} ms"),
            ("  of which the planner", "n/a" if planner is None else
             f"{planner:.3f} ms ({100 * (share or 0):.0f} %)"),
            ("simulator CPU per sim s", f"{figures['sim_cpu_ms_per_sim_s']:.2f} ms"),
            ("guidance cycles", str(figures["guidance_cycles"])),
            ("late lockstep replies", str(figures["late_replies"])),
            ("goal reached", "yes" if figures["all_finished"] else "NO")]
    for name, value in rows:
        print(f"  {name:<26}{value:>22}")
    return 0 if figures["all_finished"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
