"""The guidance core notices a starved AIS stream: one `ais_starved` event and console line,
from AIS_VESSEL as the autopilot sends it; a second contact source is not judged by it."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.config.errors import ConfigError
from papf_companion.estimation.samples import AisSample
from papf_companion.guidance.outputs import Outputs
from papf_companion.service.config import load_service_config
from papf_companion.service.core import GuidanceCore
from papf_companion.service.vehicle_time import VehicleTime

LAT0, LON0 = 50.78, -1.2
MAV = mavlink.MAVLink(None, 1, 1)
MMSI = 235100012
FLAGS = 2 | 4  # valid COG, valid velocity


def _msg(m: Any) -> Any:
    m.pack(MAV)
    return m


def heartbeat() -> Any:
    return _msg(mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
        mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, mavlink.MAV_STATE_STANDBY, 3))


def position(t_s: float) -> Any:
    return _msg(mavlink.MAVLink_global_position_int_message(
        int(t_s * 1000), int(LAT0 * 1e7), int(LON0 * 1e7), 0, 0, 0, 0, 0, 0))


def ais_vessel(north_m: float) -> Any:
    """A vessel 300 m east, heading south at 3 m/s (about 6 kn: Class A every 10 s)."""
    lat = LAT0 + north_m / 111_200.0
    lon = LON0 + 300.0 / (111_200.0 * math.cos(math.radians(LAT0)))
    return _msg(mavlink.MAVLink_ais_vessel_message(
        MMSI, int(lat * 1e7), int(lon * 1e7), 18000, 18000, 300, 0, 0, 70, 10, 10, 3, 3,
        b"", b"STARVED", 0, FLAGS))


class Core:
    def __init__(self, tmp_path: Path, extra: str = "") -> None:
        cfg = tmp_path / "service.yaml"
        cfg.write_text(f"""
origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}
goals: {{waypoints: [{{x_m: 0.0, y_m: 500.0}}]}}
guidance: {{engagement: wait}}
telemetry: {{ais_rate_hz: 4.0}}
logs: {{tlog: false, events: false}}
{extra}
""")
        self.core = GuidanceCore(load_service_config(cfg))
        self.core.transport_open = True
        self.outputs: list[Outputs] = [self.core.out.take()]

    def give(self, msg: Any, t_s: float) -> None:
        t = VehicleTime(t_s, t_s)
        self.outputs.append(self.core.on_message(msg, t))
        if self.core.cycle_due:
            self.outputs.append(self.core.cycle(t))

    def voyage(self, report_every_s: float, until_s: float, source: str = "AIS_VESSEL"
               ) -> None:
        """Positions at 1 Hz; the vessel heard every `report_every_s`."""
        next_report = 1.0
        t = 0.0
        while t <= until_s:
            self.give(heartbeat(), t)
            self.give(position(t), t)
            if t >= next_report:
                north_m = 400.0 - 3.0 * t
                if source == "AIS_VESSEL":
                    self.give(ais_vessel(north_m), t)
                else:
                    self.outputs.append(self.core.on_contact(
                        self._sample(north_m), t, VehicleTime(t, t), source))
                next_report += report_every_s
            t += 1.0

    @staticmethod
    def _sample(north_m: float) -> AisSample:
        lat = LAT0 + north_m / 111_200.0
        lon = LON0 + 300.0 / (111_200.0 * math.cos(math.radians(LAT0)))
        return AisSample(mmsi=MMSI, lat_deg=lat, lon_deg=lon, cog_enu_rad=-math.pi / 2,
                         speed_mps=3.0, heading_enu_rad=-math.pi / 2, turn_rate_radps=None,
                         length_m=20.0, beam_m=6.0, name="STARVED", callsign="",
                         nav_status=0, tslc_s=0.0)

    def logs(self, kind: str) -> list[dict[str, Any]]:
        return [r.fields for o in self.outputs for r in o.logs if r.kind == kind]

    def notices(self) -> list[str]:
        return [n for o in self.outputs for n in o.notices]


def test_reports_four_times_rarer_than_the_vessel_sends_give_one_notice(tmp_path) -> None:
    c = Core(tmp_path)
    c.voyage(report_every_s=40.0, until_s=200.0)
    starved = c.logs("ais_starved")
    assert len(starved) == 1, starved
    s = starved[0]
    assert (s["mmsi"], s["rule"], s["observed_interval_s"], s["expected_interval_s"],
            s["ais_rate_hz"]) == (MMSI, "interval", 40.0, 10.0, 4.0)
    assert [n for n in c.notices() if "AIS starved" in n] == [f"warning: {s['text']}"]
    assert "4 Hz" in s["text"] and "SRn_ADSB" in s["text"]


def test_reports_at_the_vessel_s_own_rate_give_none(tmp_path) -> None:
    c = Core(tmp_path)
    c.voyage(report_every_s=10.0, until_s=200.0)
    assert len(c.logs("contact")) >= 19
    assert c.logs("ais_starved") == []


def test_a_second_contact_source_is_not_judged_by_the_autopilot_s_stream(tmp_path) -> None:
    c = Core(tmp_path)
    c.voyage(report_every_s=40.0, until_s=200.0, source="NMEA")
    assert len(c.logs("contact")) >= 5
    assert c.logs("ais_starved") == []


def test_the_watch_s_limits_come_from_the_config(tmp_path) -> None:
    c = Core(tmp_path, "ais_watch: {factor: 5.0}")
    c.voyage(report_every_s=40.0, until_s=200.0)
    assert c.logs("ais_starved") == []  # 40 s is not 5 x 10 s
    with pytest.raises(ConfigError, match="ais_watch") as err:
        Core(tmp_path, "ais_watch: {factor: 0.5}")
    assert "factor must be above 1" in str(err.value)
