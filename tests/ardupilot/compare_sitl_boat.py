"""The loops of test_ardurover_loops.py on sitl_boat, with the same figures, for comparison.

    .venv/bin/python tests/ardupilot/compare_sitl_boat.py [--speedup N] [--out DIR]

Runs open water, the island and the operator's MANUAL / HOLD / GUIDED on sitl_boat (lockstep
unless --speedup) with the service configured as the ArduRover module configures it, and
prints one JSON line per loop: time and path from takeover to the last goal, least hull
clearance per obstacle, final mode (tests/ardupilot/voyage.py `metrics`).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ardupilot.voyage import WALL_PACED, metrics
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from sitl.limits import scenario_goals
from sitl.test_loop_operations import (
    ground_station,
    select_mode,
    under_way,
)
from support.loop import SCENARIOS, run_loop, tlog_messages, wait_vehicle_time

GUIDED, MANUAL, HOLD = (mavlink.ROVER_MODE_GUIDED, mavlink.ROVER_MODE_MANUAL,
                        mavlink.ROVER_MODE_HOLD)


def heartbeats(out: Path) -> list[tuple[float, int, bool]]:
    """(vehicle time, custom_mode, armed) of the vehicle's heartbeats in its own tlog."""
    now, beats = -1.0, []
    for m in tlog_messages(out / "vehicle.tlog"):
        if (m.get_srcSystem(), m.get_srcComponent()) != (1, 1):
            continue
        if hasattr(m, "time_boot_ms"):
            now = max(now, m.time_boot_ms / 1000.0)
        elif m.get_type() == "HEARTBEAT":
            beats.append((now, int(m.custom_mode),
                          bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)))
    return beats


def wait_for_link(events: Path, wall_guard_s: float = 60.0) -> None:
    """Until the service has its link up: a ground station joined to the lockstep before it
    would run the clock on alone while the service starts."""
    end = time.monotonic() + wall_guard_s
    while time.monotonic() < end:
        if events.exists() and '"event":"link","state":"up"' in events.read_text():
            return
        time.sleep(0.05)
    raise SystemExit("the service never brought its link up")


def operator_for(out: Path) -> Any:
    def operator(sitl: Any, service: Any) -> dict[str, Any]:
        wait_for_link(out / "events.jsonl")
        return switch_modes(sitl)

    return operator


def switch_modes(sitl: Any) -> dict[str, Any]:
    m = ground_station(sitl.port)
    try:
        while True:
            hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=30)
            if hb is None:
                raise SystemExit("no heartbeat from sitl-boat")
            if (hb.get_srcComponent() == 1 and hb.custom_mode == GUIDED
                    and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED):
                break
        t_steering = under_way(m)
        wait_vehicle_time(m, t_steering + 20.0)
        t_manual = select_mode(m, "MANUAL", MANUAL)
        wait_vehicle_time(m, t_manual + 20.0)
        t_hold = select_mode(m, "HOLD", HOLD)
        wait_vehicle_time(m, t_hold + 15.0)
        t_back = select_mode(m, "GUIDED", GUIDED)
    finally:
        m.close()
    return {"steering_s": t_steering, "manual_s": t_manual, "hold_s": t_hold, "back_s": t_back}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speedup", type=float, default=None,
                    help="pace sitl-boat by the wall clock (default: lockstep)")
    ap.add_argument("--out", type=Path, default=None, help="keep the runs here")
    args = ap.parse_args()
    root = args.out or Path(tempfile.mkdtemp(prefix="compare-sitl-boat-"))
    overrides = WALL_PACED if args.speedup else {}
    for scenario, operated in (("open_water.yaml", False), ("one_island.yaml", False),
                               ("ops_islet_ahead.yaml", True)):
        tmp = root / scenario.removesuffix(".yaml")
        during = operator_for(tmp / "run") if operated else None
        result = run_loop(tmp, scenario, speedup=args.speedup,
                          overrides=overrides, during=during, max_wall_s=300.0,
                          sitl_args=("--lockstep-timeout-s", "60"))
        figures = metrics(result, scenario_goals(SCENARIOS / scenario), heartbeats(result.out))
        figures["service_rc"] = result.service_rc
        figures["collisions"] = result.collisions
        print(f"sitl_boat {scenario}: {json.dumps(figures)}", flush=True)
    print(f"runs in {root}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
