"""One voyage of the unchanged service against ArduRover SITL, judged by the simulator's state.

The service gets the config `papf-companion demo` would build for the scenario (its chart,
`task:` goals, `engagement: takeover`) with the clock at the SITL's speed-up, and
`--exit-when-done`. The run is turned into the same `LoopResult` as a sitl_boat loop
(tests/support/loop.py): the track is ArduPilot's SIM_STATE (where the simulated boat really
is), the clearance is hull to outline as sitl_boat's truth measures it, so tests/sitl/limits.py
judges both the same way. Budgets are simulated seconds; wall limits only catch hangs.
"""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from ardupilot.ardurover import (
    COMPANION_SERIAL,
    VEHICLE,
    ArduRoverProcess,
    GroundStation,
    free_instance,
    port_of,
    start_ardurover,
)
from ardupilot.environment import ArduPilotSetup
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from sitl.limits import first_reach_s
from support.loop import SCENARIOS, LoopResult, deep_merge, tlog_messages
from support.processes import BIN, stop

from papf_companion.demo.run import DEFAULT_CONFIG, service_config_for
from sitl_boat.scenario import Scenario, load_scenario
from sitl_boat.truth import hull_polygon

HULL_LENGTH_M, HULL_BEAM_M = 2.0, 1.0
"""The hull sitl_boat simulates and the service plans for (clearances are hull to outline)."""
AFTER_EXIT_S = 10.0
"""Vehicle seconds watched after the service has gone: long past Rover's 3 s guided timeout,
so a HOLD that was lost would show as the timeout's text and a vehicle still in GUIDED."""
GUIDED_TIMEOUT_TEXT = "target not received"
WALL_PACED = {"guidance": {"max_estimate_age_s": 2.5}, "filter": {"max_dead_reckoning_s": 3.0},
              "keepup": {"failsafe_gap_fraction": 1.0}}
"""Paced by the wall clock, a 100 ms stall of a process on a loaded machine is half a second
of vehicle time at 5x without a message, and a 0.6 s one a 3 s gap between targets: not the
subject of these runs (the lockstep tests of tests/sitl/ judge keeping up). So the service
steers on a position up to 2.5 s old and counts a target gap as a failsafe only when it
reaches the vehicle's own guided timeout."""


def mode_name(mode: int) -> str:
    entry = mavlink.enums["ROVER_MODE"].get(mode)
    return entry.name.removeprefix("ROVER_MODE_") if entry is not None else str(mode)


@dataclass
class Run:
    result: LoopResult
    """The run as a sitl_boat loop result: truth-like summary, states, the service's events."""
    station: GroundStation
    scenario: Scenario
    service_exit_s: float
    """Vehicle time at which the service process had exited."""

    def heartbeats(self) -> list[tuple[float, int, bool]]:
        """(vehicle time, custom_mode, armed) of every vehicle heartbeat."""
        return [(r.t_s, int(r.msg.custom_mode),
                 bool(r.msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED))
                for r in self.station.from_vehicle("HEARTBEAT")]

    def texts(self) -> list[tuple[float, str]]:
        return self.station.texts()


def _states(station: GroundStation, scenario: Scenario) -> list[dict[str, Any]]:
    """SIM_STATE records in the shape of sitl_boat's truth states (local metres, compass)."""
    frame = scenario.frame
    out = []
    for r in station.from_vehicle("SIM_STATE"):
        m = r.msg
        if r.t_s < 0:
            continue
        x, y = frame.to_local_xy(m.lat_int / 1e7, m.lon_int / 1e7)
        out.append({"t_s": r.t_s, "own": {
            "x_m": x, "y_m": y, "heading_deg": math.degrees(m.yaw) % 360.0,
            "speed_mps": math.hypot(m.vn, m.ve)}, "vessels": []})
    return out


def truth_summary(states: list[dict[str, Any]], scenario: Scenario) -> dict[str, Any]:
    """Collisions and least hull-to-outline distance per obstacle, as sitl_boat's truth."""
    least = {f"obstacle:{o.name}": math.inf for o in scenario.obstacles}
    collisions, touching, events = 0, set(), []
    for s in states:
        own = s["own"]
        hull = hull_polygon(own["x_m"], own["y_m"], math.radians(own["heading_deg"]),
                            HULL_LENGTH_M, HULL_BEAM_M)
        for o in scenario.obstacles:
            key = f"obstacle:{o.name}"
            d = float(hull.distance(o.polygon))
            least[key] = min(least[key], d)
            if d <= 0.0 and key not in touching:
                collisions += 1
                events.append({"t_s": s["t_s"], "kind": "collision", "with": key})
                touching.add(key)
            elif d > 0.5:
                touching.discard(key)
    return {"collisions": collisions, "events": events,
            "min_distance_m": {k: round(v, 3) for k, v in least.items()}}


def takeover_s(beats: list[tuple[float, int, bool]]) -> float | None:
    """The first vehicle time the vehicle reported itself GUIDED and armed."""
    return next((t for t, mode, armed in beats
                 if mode == mavlink.ROVER_MODE_GUIDED and armed and t >= 0), None)


def metrics(result: LoopResult, goals: list[dict[str, float]],
            beats: list[tuple[float, int, bool]]) -> dict[str, Any]:
    """What a run is reported by: time and path from takeover to the last goal, clearance,
    final mode. The same for an ArduRover run and a sitl_boat one."""
    start = takeover_s(beats)
    t, times = start if start is not None else -math.inf, []
    for g in goals:
        t = first_reach_s(result.states, g["x_m"], g["y_m"], g["acceptance_radius_m"], t)
        if t is None:
            break
        times.append(t)
    end = times[-1] if len(times) == len(goals) else math.inf
    path = 0.0
    track = [s["own"] for s in result.states if (start or 0.0) <= s["t_s"] <= end]
    for a, b in itertools.pairwise(track):
        path += math.hypot(b["x_m"] - a["x_m"], b["y_m"] - a["y_m"])
    clear = {k: v for k, v in result.truth["min_distance_m"].items() if k.startswith("obstacle:")}
    return {
        "takeover_s": start,
        "goals_reached": len(times),
        "time_to_last_goal_s": (round(end - start, 1) if start is not None and times
                                and math.isfinite(end) else None),
        "path_m": round(path, 1) if math.isfinite(end) else None,
        "min_clearance_m": clear,
        "final_mode": mode_name(beats[-1][1]) if beats else None,
        "final_armed": beats[-1][2] if beats else None,
    }


def start_service(cfg_path: Path, out: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [str(BIN / "papf-companion"), "run", "--config", str(cfg_path), "--exit-when-done",
         "--quiet", "--log-dir", str(out)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def run_voyage(setup: ArduPilotSetup, tmp: Path, scenario_file: str, *,
               service_first: bool, budget_sim_s: float,
               overrides: dict[str, Any] | None = None,
               during: Callable[[GroundStation, subprocess.Popen[str]], dict[str, Any]]
               | None = None) -> Run:
    """Start ArduRover and the service (in either order), run `during`, wait for the service
    to finish (SIGTERM once the vehicle time passes `budget_sim_s`), watch AFTER_EXIT_S more."""
    path = SCENARIOS / scenario_file
    scenario = load_scenario(path)
    home = yaml.safe_load(path.read_text(encoding="utf-8"))["home"]
    out = tmp / "run"
    out.mkdir(parents=True, exist_ok=True)
    instance = free_instance()
    sitl: ArduRoverProcess | None = None
    station: GroundStation | None = None
    service: subprocess.Popen[str] | None = None
    extra: dict[str, Any] = {}
    stderr = ""
    wall_guard_s = 4.0 * budget_sim_s / setup.speedup + 180.0
    url = f"tcp:127.0.0.1:{port_of(instance, COMPANION_SERIAL)}"
    cfg = service_config_for(path, DEFAULT_CONFIG, url, setup.speedup, out)
    cfg = deep_merge(deep_merge(cfg, WALL_PACED), overrides or {})
    cfg_path = out / "service.yaml"
    cfg_path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    try:
        if service_first:
            service = start_service(cfg_path, out)
            time.sleep(2.0)  # it is up and knocking on a port nobody listens on yet
            assert service.poll() is None, service.communicate()[1]
        sitl = start_ardurover(setup.binary, setup.defaults, home, out / "sitl", setup.speedup,
                               instance)
        station = GroundStation(sitl)
        station.connect()
        if service is None:
            station.wait_until(station.ready, "a ready vehicle (fix, EKF, pre-arm)")
            service = start_service(cfg_path, out)
        if during is not None:
            extra = during(station, service) or {}
        end = time.monotonic() + wall_guard_s
        while service.poll() is None:
            if station.now_s > budget_sim_s or time.monotonic() > end:
                service.terminate()
                break
            time.sleep(0.2)
        _, stderr = service.communicate(timeout=30)
        exit_s = station.now_s
        station.wait_vehicle_time(exit_s + AFTER_EXIT_S)
    finally:
        if service is not None and service.poll() is None:
            service.kill()
            service.wait(5)
        if station is not None:
            station.close()
        if sitl is not None:
            stop(sitl.proc, timeout_s=10.0)
    assert station is not None
    states = _states(station, scenario)
    events = []
    ev_path = out / "events.jsonl"
    if ev_path.exists():
        events = [json.loads(line) for line in ev_path.read_text().splitlines() if line.strip()]
    result = LoopResult(truth_summary(states, scenario), states, events,
                        service.returncode if service else None, stderr, out, extra)
    return Run(result, station, scenario, exit_s)


def hold_confirmed_to_service(out: Path) -> tuple[bool, bool]:
    """After the service's last HOLD request, in its own tlog: (the vehicle's ACCEPTED ack
    addressed to it, a vehicle heartbeat in HOLD)."""
    msgs = tlog_messages(out / "companion.tlog")

    def who(m: Any) -> tuple[int, int]:
        return m.get_srcSystem(), m.get_srcComponent()

    requests = [i for i, m in enumerate(msgs) if who(m) == (1, 191)
                and m.get_type() == "COMMAND_LONG" and m.command == mavlink.MAV_CMD_DO_SET_MODE
                and m.param2 == mavlink.ROVER_MODE_HOLD]
    assert requests, "the service never asked for HOLD"
    after = [m for m in msgs[requests[-1]:] if who(m) == VEHICLE]
    acked = any(m.get_type() == "COMMAND_ACK" and m.command == mavlink.MAV_CMD_DO_SET_MODE
                and m.result == mavlink.MAV_RESULT_ACCEPTED and m.target_component == 191
                for m in after)
    held = any(m.get_type() == "HEARTBEAT" and m.custom_mode == mavlink.ROVER_MODE_HOLD
               for m in after)
    return acked, held
