"""The SITL loop: sitl-boat and `papf-companion run` as two processes over loopback TCP.

The service is started from a config built the way `papf-companion demo` builds it (the
scenario's chart and `task:` goals; lockstep by default, so the outcome does not depend on the
machine's load), plus per-test overrides. The test judges the run by the simulator's truth
log, never by what the service believes.
"""

from __future__ import annotations

import copy
import json
import math
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pymavlink import mavutil

from papf_companion.demo.run import DEFAULT_CONFIG, pacing_args, read_truth, service_config_for
from support.mavclient import join_lockstep
from support.processes import BIN, SitlProcess, start_sitl, stop

SCENARIOS = Path(__file__).resolve().parents[1] / "sitl" / "scenarios"


@dataclass
class LoopResult:
    truth: dict[str, Any]
    states: list[dict[str, Any]]
    events: list[dict[str, Any]]
    service_rc: int | None
    service_stderr: str
    out: Path
    extra: dict[str, Any] = field(default_factory=dict)

    # --- judged by truth ------------------------------------------------------------------
    @property
    def collisions(self) -> int:
        return int(self.truth["collisions"])

    def min_distance_m(self, key: str) -> float:
        return float(self.truth["min_distance_m"][key])

    def min_vessel_distance_m(self) -> float:
        vals = [v for k, v in self.truth["min_distance_m"].items() if k.startswith("vessel:")]
        return min(vals) if vals else math.inf

    def reached(self, x_m: float, y_m: float, radius_m: float) -> bool:
        return any(math.hypot(s["own"]["x_m"] - x_m, s["own"]["y_m"] - y_m) <= radius_m + 1.0
                   for s in self.states)

    def events_of(self, kind: str) -> list[dict[str, Any]]:
        return [e for e in self.events if e.get("event") == kind]

    def closest_approach(self, mmsi: int) -> tuple[dict[str, Any], dict[str, Any]]:
        """The truth state (own, vessel) at the smallest centre distance to a vessel."""
        best = None
        for s in self.states:
            for v in s["vessels"]:
                if v["mmsi"] == mmsi:
                    d = math.hypot(v["x_m"] - s["own"]["x_m"], v["y_m"] - s["own"]["y_m"])
                    if best is None or d < best[0]:
                        best = (d, s["own"], v)
        assert best is not None, f"vessel {mmsi} not in the truth log"
        return best[1], best[2]


def relative_side(own: dict[str, Any], other_x_m: float, other_y_m: float) -> str:
    """'port' or 'starboard': on which side of the own ship's heading a point lies."""
    h = math.radians(own["heading_deg"])  # truth heading: compass (0 north, clockwise)
    fx, fy = math.sin(h), math.cos(h)
    dx, dy = other_x_m - own["x_m"], other_y_m - own["y_m"]
    cross = fx * dy - fy * dx  # > 0: to the left of the heading
    return "port" if cross > 0 else "starboard"


def deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out


def gcs(port: int, *, lockstep: bool = True) -> mavutil.mavfile:
    """A ground-station client (system 255) on its own TCP connection to the simulator.

    By default it joins the lockstep, so what it does happens at the same vehicle time
    however long the test takes to do it; a watching one (lockstep=False) never holds the
    simulation back.
    """
    m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255,
                                   source_component=190, autoreconnect=False)
    if lockstep:
        join_lockstep(m)
    if m.wait_heartbeat(timeout=10) is None:
        raise AssertionError("no heartbeat from sitl-boat")
    return m


def vehicle_time_s(m: mavutil.mavfile, timeout_s: float = 5.0) -> float:
    msg = m.recv_match(type=["GLOBAL_POSITION_INT", "ATTITUDE", "SYSTEM_TIME"], blocking=True,
                       timeout=timeout_s)
    if msg is None:
        raise AssertionError("no timed message from sitl-boat")
    return msg.time_boot_ms / 1000.0


def wait_vehicle_time(m: mavutil.mavfile, t_s: float, wall_timeout_s: float = 120.0) -> float:
    end = time.monotonic() + wall_timeout_s
    while time.monotonic() < end:
        now = vehicle_time_s(m)
        if now >= t_s:
            return now
    raise AssertionError(f"vehicle time did not reach {t_s} s")


LOCKSTEP_HANG_GUARD_S = 900.0
"""The least wall time a lockstep voyage is given: its outcome is fixed on the vehicle's clock,
and a run that takes 20 s alone took over 90 s with other work on both cores."""


def until_simulation_ends(guard_s: float
                          ) -> Callable[[SitlProcess, subprocess.Popen[str]], dict[str, Any]]:
    """A `during` for run_loop: the simulator stops itself (--duration-s), then the service is
    stopped as well; guard_s is only a hang guard (lockstep makes the voyage the same)."""
    def during(sitl: SitlProcess, service: subprocess.Popen[str]) -> dict[str, Any]:
        sitl.proc.wait(timeout=guard_s)
        service.terminate()
        return {}
    return during


def run_loop(tmp: Path, scenario: str | Path, *, speedup: float | None = None,
             overrides: dict[str, Any] | None = None, max_wall_s: float = 120.0,
             during: Callable[[SitlProcess, subprocess.Popen[str]], dict[str, Any]] | None = None,
             before: Callable[[SitlProcess], None] | None = None,
             connect_port: Callable[[int], int] | None = None,
             sitl_args: tuple[str, ...] = (), exit_when_done: bool = True) -> LoopResult:
    """Run one voyage; `during` runs in the test while both processes live (its dict is kept).

    `speedup` None (the default) runs the simulator in lockstep with the service.

    `connect_port` maps the simulator's port to the one the service should use (a proxy).
    The service is given --exit-when-done (unless `exit_when_done` is False: it then stays
    after its last goal, answering the lockstep, so the simulator's world goes on until `during`
    stops it); a run that does not finish is stopped after
    `max_wall_s` (in lockstep at least LOCKSTEP_HANG_GUARD_S) with SIGTERM (then its exit code
    must still be 0).
    """
    scenario = Path(scenario)
    if not scenario.is_absolute():
        scenario = SCENARIOS / scenario
    if speedup is None:  # in lockstep the guard only catches a hang: the load sets the wall time
        max_wall_s = max(max_wall_s, LOCKSTEP_HANG_GUARD_S)
    out = tmp / "run"
    out.mkdir(parents=True, exist_ok=True)
    truth_path = out / "truth.jsonl"
    sitl = start_sitl("--scenario", str(scenario), *pacing_args(speedup),
                      "--truth", str(truth_path), "--tlog", str(out / "vehicle.tlog"),
                      *sitl_args)
    service: subprocess.Popen[str] | None = None
    extra: dict[str, Any] = {}
    stderr = ""
    try:
        if before is not None:
            before(sitl)
        port = connect_port(sitl.port) if connect_port else sitl.port
        cfg = service_config_for(scenario, DEFAULT_CONFIG, f"tcp:127.0.0.1:{port}", speedup, out)
        cfg = deep_merge(cfg, overrides or {})
        cfg_path = out / "service.yaml"
        cfg_path.write_text(yaml.safe_dump(cfg, sort_keys=False))
        service = subprocess.Popen(
            [str(BIN / "papf-companion"), "run", "--config", str(cfg_path),
             *(("--exit-when-done",) if exit_when_done else ()), "--quiet", "--log-dir", str(out)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if during is not None:
            extra = during(sitl, service) or {}
        try:
            _, stderr = service.communicate(timeout=max_wall_s)
        except subprocess.TimeoutExpired:
            service.terminate()
            _, stderr = service.communicate(timeout=20)
        time.sleep(0.1)
    finally:
        if service is not None and service.poll() is None:
            service.kill()
            service.wait(5)
        stop(sitl.proc, timeout_s=10)
    states, truth = read_truth(truth_path)
    events = []
    ev_path = out / "events.jsonl"
    if ev_path.exists():
        events = [json.loads(line) for line in ev_path.read_text().splitlines() if line.strip()]
    return LoopResult(truth, states, events, service.returncode if service else None, stderr,
                      out, extra)


def tlog_messages(path: Path) -> list[Any]:
    """Every message of a .tlog in file order (the order the writer saw them)."""
    log = mavutil.mavlink_connection(str(path))
    out = []
    try:
        while (msg := log.recv_match()) is not None:
            if msg.get_type() != "BAD_DATA":
                out.append(msg)
    finally:
        log.close()
    return out
