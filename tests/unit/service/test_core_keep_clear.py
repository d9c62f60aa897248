"""The core's planner HOLDs with traffic about (sans-IO): a stall with a vessel closing keeps
clear first, says so, and holds once clear or when the bound is reached; a data failure holds
at once whatever is closing."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from unit.service.test_guidance_core import LAT0, LON0, _msg, heartbeat, param

from papf_companion.estimation.samples import AisSample
from papf_companion.guidance.outputs import Outputs
from papf_companion.service.config import load_service_config
from papf_companion.service.core import GuidanceCore
from papf_companion.service.vehicle_time import VehicleTime

HOLD = 4
MMSI = 235000123


class Driver:
    """The shell's part: vehicle time, a cycle when due; a boat going north at 2 m/s whose
    planner stalls after 2 s (the watchdog asks for 50 m of progress in 2 s). The paper's
    moving prediction: the seamanship layer's manoeuvres would restart the watchdog."""

    def __init__(self, tmp_path: Path, keep_clear_s: float = 60.0) -> None:
        cfg = tmp_path / "service.yaml"
        cfg.write_text(f"""
origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}
goals: {{waypoints: [{{x_m: 0.0, y_m: 500.0}}]}}
guidance: {{engagement: wait, keep_clear_max_s: {keep_clear_s}}}
planner: {{stall_window_s: 2.0, stall_progress_m: 50.0}}
contacts: {{seamanship: false}}
logs: {{tlog: false, events: false}}
""")
        self.core = GuidanceCore(load_service_config(cfg))
        self.core.transport_open = True
        self.outputs: list[Outputs] = [self.core.out.take()]
        self.t_s = 0.0
        self.east_m = self.north_m = 0.0
        self.heading_enu_rad, self.speed_mps = math.pi / 2, 2.0

    def time(self) -> VehicleTime:
        return VehicleTime(self.t_s, self.t_s)

    def give(self, msg: Any) -> None:
        self.outputs.append(self.core.on_message(msg, self.time()))
        if self.core.cycle_due:
            self.outputs.append(self.core.cycle(self.time()))

    def start(self) -> None:
        self.give(heartbeat())
        self.give(param("WP_SPEED", 2.0))
        self.give(param("GUID_TIMEOUT", 3.0))

    def sail(self, seconds: float) -> None:
        """The boat follows what was commanded at once (the steering reference), and stops
        once it holds."""
        for _ in range(round(seconds / 0.2)):
            self.t_s = round(self.t_s + 0.2, 3)
            ref = self.core.steering.ref_heading_enu_rad
            if ref is not None:
                self.heading_enu_rad = ref
            self.speed_mps = 0.0 if self.holds() else (
                self.core.steering.ref_speed_mps if ref is not None else 2.0)
            self.east_m += 0.2 * self.speed_mps * math.cos(self.heading_enu_rad)
            self.north_m += 0.2 * self.speed_mps * math.sin(self.heading_enu_rad)
            self.give(heartbeat())
            self.give(self.attitude())
            self.give(self.position())

    def attitude(self) -> Any:
        yaw = math.remainder(math.pi / 2 - self.heading_enu_rad, 2 * math.pi)
        return _msg(mavlink.MAVLink_attitude_message(int(self.t_s * 1000), 0.0, 0.0, yaw,
                                                     0.0, 0.0, 0.0))

    def position(self) -> Any:
        lat, lon = self.core.frame.to_geodetic(self.east_m, self.north_m)  # type: ignore
        vn = self.speed_mps * math.sin(self.heading_enu_rad)
        ve = self.speed_mps * math.cos(self.heading_enu_rad)
        hdg = round(math.degrees(math.pi / 2 - self.heading_enu_rad) % 360.0 * 100) % 36000
        return _msg(mavlink.MAVLink_global_position_int_message(
            int(self.t_s * 1000), int(lat * 1e7), int(lon * 1e7), 0, 0, round(vn * 100),
            round(ve * 100), 0, hdg))

    def vessel(self, x_m: float, y_m: float, course_enu_rad: float, speed_mps: float) -> None:
        lat, lon = self.core.frame.to_geodetic(x_m, y_m)  # type: ignore[union-attr]
        sample = AisSample(mmsi=MMSI, lat_deg=lat, lon_deg=lon, cog_enu_rad=course_enu_rad,
                           speed_mps=speed_mps, heading_enu_rad=course_enu_rad,
                           turn_rate_radps=None, length_m=30.0, beam_m=8.0, name="SHIP",
                           callsign="", nav_status=0, tslc_s=0.0)
        self.outputs.append(self.core.on_contact(sample, self.t_s, self.time(), "NMEA"))

    def sent(self, kind: str) -> list[Any]:
        return [m for o in self.outputs for m in o.messages if m.get_type() == kind]

    def logs(self, kind: str) -> list[dict[str, Any]]:
        return [r.fields for o in self.outputs for r in o.logs if r.kind == kind]

    def holds(self) -> list[Any]:
        return [m for m in self.sent("COMMAND_LONG")
                if m.command == 176 and int(m.param2) == HOLD]

    def texts(self) -> list[str]:
        return [m.text for m in self.sent("STATUSTEXT")]


SHIP_X0_M, SHIP_Y_M, SHIP_T0_S, SHIP_MPS = 80.0, 60.4, 1.0, 2.5


def closing_ship(d: Driver) -> None:
    """A ship crossing from the starboard bow, westward on y = 60 m: where we would stop."""
    d.vessel(SHIP_X0_M - SHIP_MPS * (d.t_s - SHIP_T0_S), SHIP_Y_M, math.pi, SHIP_MPS)


def test_a_stall_with_a_vessel_closing_keeps_clear_then_holds_once_clear(
        tmp_path: Path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail(1.0)
    closing_ship(d)
    d.sail(4.0)  # the watchdog fires at ~2 s of steering
    starts = [r for r in d.logs("keep_clear") if r["state"] == "start"]
    assert len(starts) == 1, d.logs("keep_clear")
    start = starts[0]
    assert start["status"] == "stalled" and start["contacts"] == [str(MMSI)]
    assert start["reason"].startswith(f"stall with vessel {MMSI} closing at ")
    assert "keeping clear before HOLD" in start["reason"]
    assert start["speed_mps"] > 0.0
    assert d.holds() == [] and d.core.status.engaged  # still steering, no HOLD asked for
    assert not d.core.safety.cause
    t_start = next(o for o in d.outputs for r in o.logs if r.kind == "keep_clear")
    assert t_start is not None
    after = [m for m in d.sent("SET_ATTITUDE_TARGET") if m.time_boot_ms > 3500]
    assert len(after) >= 5  # targets keep going out while keeping clear
    assert any("keep clear of" in t and "then HOLD" in t for t in d.texts())
    # Its reports go on as it crosses: HOLD once stopping here is clear of it.
    closest_m = math.inf
    while not d.holds() and d.t_s < 120.0:
        closing_ship(d)
        d.sail(1.0)
        ship_x = SHIP_X0_M - SHIP_MPS * (d.t_s - SHIP_T0_S)
        closest_m = min(closest_m, math.hypot(ship_x - d.east_m, SHIP_Y_M - d.north_m))
    assert d.holds()
    ship_x = SHIP_X0_M - SHIP_MPS * (d.t_s - SHIP_T0_S)
    # Stopped off its track by about its hull and the clear CPA (15.5 + 45 m, as tracked),
    # or astern of it: never in its path.
    assert abs(SHIP_Y_M - d.north_m) > 55.0 or ship_x < d.east_m - 20.0
    assert closest_m > 15.5 + 15.0  # never inside its hull and the safety margin
    ends = [r for r in d.logs("keep_clear") if r["state"] == "end"]
    assert len(ends) == 1 and f"clear of {MMSI} after" in ends[0]["reason"]
    fails = [r for r in d.logs("failsafe") if r["state"] == "start"]
    assert len(fails) == 1 and fails[0]["reason"].startswith("planner stalled: no progress")
    assert "holding" in fails[0]["reason"] and fails[0]["action"] == "hold"
    assert len(d.holds()) == 1 and not d.core.status.engaged


def test_keeping_clear_is_bounded_by_the_config(tmp_path: Path) -> None:
    d = Driver(tmp_path, keep_clear_s=3.0)
    d.start()
    d.sail(1.0)
    closing_ship(d)
    d.sail(2.5)
    assert [r["state"] for r in d.logs("keep_clear")] == ["start"] and d.holds() == []
    for _ in range(8):
        closing_ship(d)  # still closing: the bound, not the traffic, ends it
        d.sail(0.5)
    fails = [r for r in d.logs("failsafe") if r["state"] == "start"]
    assert len(fails) == 1 and "(limit 3 s), holding" in fails[0]["reason"]
    assert len(d.holds()) == 1


def test_a_stall_with_no_vessel_closing_holds_at_once(tmp_path: Path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail(1.0)
    d.vessel(0.0, -300.0, -math.pi / 2, 2.0)  # astern, opening
    d.sail(3.0)
    assert d.logs("keep_clear") == []
    fails = [r for r in d.logs("failsafe") if r["state"] == "start"]
    assert [f["reason"] for f in fails] == [
        "planner stalled: no progress toward the goal for 2 s: local minimum"]
    assert len(d.holds()) == 1


def test_stale_data_holds_at_once_even_with_a_vessel_closing(tmp_path: Path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail(1.0)
    closing_ship(d)
    d.sail(3.0)
    assert [r["state"] for r in d.logs("keep_clear")] == ["start"]
    d.t_s += 5.0  # positions stop: no manoeuvre on stale data
    d.give(heartbeat())
    d.outputs.append(d.core.tick(d.time()))
    assert [r["state"] for r in d.logs("keep_clear")] == ["start", "end"]
    fails = [r for r in d.logs("failsafe") if r["state"] == "start"]
    assert len(fails) == 1 and "stale" in fails[0]["reason"]
    assert len(d.holds()) == 1
