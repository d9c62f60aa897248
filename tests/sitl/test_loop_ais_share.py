"""The service copes with its share of the AIS stream when a ground station takes the rest.

ArduPilot's AP_AIS sends each AIS_VESSEL on one link only: one send cursor and one last-send
time per vessel serve every link, so with a ground station also asking for AIS_VESSEL each
client gets part of the stream (sitl_boat/autopilot/ais.py does the same). Here a ground station
asks for AIS_VESSEL at 5 Hz for the whole voyage of three_vessels.yaml, and the service asks
at 10 Hz (`telemetry.ais_rate_hz`): a companion must ask faster than any ground station on
the vehicle, or the ground station takes nearly every report (at equal rates, in this
geometry, the service got one report of two of the three vessels, lost them, and was run
into; docs/deploy.md). The verdict: both clients got part of every vessel's reports, neither
got all of them, and the voyage still passes by truth (goals in order, no collision, limits
kept), with every vessel tracked and judged by the planner, and the service said once that
a vessel's reports reach it far rarer than the vessel sends them (`ais_starved`: even at 10 Hz
one of the three got through twice in the whole voyage). Which link gets which report
depends on the phase of the two AIS streams, so the ground station asks before the clock
starts: the split is then the same in every run.
"""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from sitl.limits import (
    SPEEDUP,
    assert_kept_up,
    assert_reached_in_order,
    assert_safe,
    scenario_goals,
)
from support.loop import SCENARIOS, run_loop, tlog_messages

pytestmark = pytest.mark.sitl

SCENARIO = "three_vessels.yaml"
VESSELS = {235100011: "head_on", 235100012: "crossing_give_way", 235100013: "crossing_stand_on"}
AIS_RATE_HZ = 5.0
"""A ground-station display rate (the service's own default too)."""
MAX_WALL_S = 120.0


class GroundStation:
    """Connected before the service, and never joined to the lockstep: it asks for AIS_VESSEL
    before the clock starts (so its stream's phase is the same in every run) and then only
    reads, so the voyage runs at the service's pace however slowly this test reads."""

    def __init__(self) -> None:
        self.m: Any = None
        self.ais: Counter[int] = Counter()

    def connect(self, sitl: Any) -> None:
        # no heartbeat to wait for: nothing boots before the clock starts
        self.m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sitl.port}", source_system=255,
                                            source_component=190, autoreconnect=False)
        self.m.mav.command_long_send(1, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 301,
                                     1e6 / AIS_RATE_HZ, 0, 0, 0, 0, 0)

    def read(self, sitl: Any, service: Any) -> dict[str, Any]:
        end = time.monotonic() + MAX_WALL_S  # a hang guard, never the verdict
        try:
            while service.poll() is None and time.monotonic() < end:
                msg = self.m.recv_match(blocking=True, timeout=0.2)
                if msg is not None and msg.get_type() == "AIS_VESSEL":
                    self.ais[int(msg.MMSI)] += 1
        finally:
            self.m.close()
        return {"gcs_ais": self.ais}


def test_service_keeps_track_of_every_vessel_with_its_share_of_ais(tmp_path: Path) -> None:
    station = GroundStation()
    # the clock waits for the service to join however long it takes to start (the default
    # budget would let the ground station, connected first, start it alone)
    result = run_loop(tmp_path, SCENARIO, speedup=SPEEDUP, max_wall_s=MAX_WALL_S,
                      before=station.connect, during=station.read,
                      sitl_args=("--lockstep-timeout-s", "60"),
                      overrides={"telemetry": {"ais_rate_hz": 10.0}})
    assert result.service_rc == 0, result.service_stderr
    gcs_ais: Counter[int] = result.extra["gcs_ais"]
    service_ais = Counter(int(m.MMSI) for m in tlog_messages(result.out / "companion.tlog")
                          if m.get_type() == "AIS_VESSEL")
    for mmsi in VESSELS:
        assert gcs_ais[mmsi] > 0, f"the ground station got no report of {mmsi}: {gcs_ais}"
        assert service_ais[mmsi] > 0, f"the service got no report of {mmsi}: {service_ais}"
    # shared, not copied: the ground station took a real part of the stream
    share = sum(service_ais.values()) / (sum(service_ais.values()) + sum(gcs_ais.values()))
    assert 0.2 < share < 0.8, (service_ais, gcs_ais)
    assert_reached_in_order(result, scenario_goals(SCENARIOS / SCENARIO))
    assert_safe(result)
    assert_kept_up(result)
    tracked = {int(e["mmsi"]) for e in result.events_of("contact")}
    assert set(VESSELS) <= tracked, tracked
    # the service noticed it was starved of one vessel: once, naming the one it got least of
    starved = result.events_of("ais_starved")
    assert len(starved) == 1, starved
    least = min(VESSELS, key=lambda m: service_ais[m])
    assert starved[0]["mmsi"] == least and service_ais[least] <= 3, (starved, service_ais)
    assert starved[0]["expected_interval_s"] == 10.0, starved
    assert "SRn_ADSB 0" in starved[0]["text"], starved
    for mmsi in VESSELS:  # each one judged by the planner (its class may change as we alter)
        seen = {enc["situation"] for e in result.events_of("plan")
                for enc in e["encounters"] if enc["id"] == str(mmsi)}
        assert seen, (mmsi, seen)
