"""The service copes with its share of the AIS stream when a ground station takes the rest.

ArduPilot's AP_AIS sends each AIS_VESSEL on one link only: one send cursor and one last-send
time per vessel serve every link, so with a ground station also asking for AIS_VESSEL each
client gets part of the stream (sitl_boat/autopilot/ais.py does the same). Here a ground station
joins the lockstep and asks for AIS_VESSEL at the service's own rate for the whole voyage of
three_vessels.yaml. The verdict: both clients got part of every vessel's reports, neither got
all of them, and the voyage still passes by truth (goals in order, no collision, limits kept),
with every vessel tracked and classified as when the service has the stream to itself.
"""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from sitl.limits import (
    SPEEDUP,
    assert_kept_up,
    assert_reached_in_order,
    assert_safe,
    scenario_goals,
)
from support.loop import SCENARIOS, gcs, run_loop, tlog_messages
from support.mavclient import join_lockstep, wait_for

pytestmark = pytest.mark.sitl

SCENARIO = "three_vessels.yaml"
VESSELS = {235100011: "head_on", 235100012: "crossing_give_way", 235100013: "crossing_stand_on"}
AIS_RATE_HZ = 5.0
"""A ground-station display rate (the service asks for 5 Hz, its default)."""
MAX_WALL_S = 120.0


def ground_station_taking_ais(sitl: Any, service: Any) -> dict[str, Any]:
    # join only once the service is on the link (its heartbeat, forwarded by the simulator,
    # shows it), so the ground station cannot run the clock through the boot alone
    m = gcs(sitl.port, lockstep=False)
    wait_for(m, lambda hb: hb.get_srcComponent() == 191, "HEARTBEAT", MAX_WALL_S)
    join_lockstep(m)  # from here the simulation waits for it as for the service
    m.mav.command_long_send(1, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 301,
                            1e6 / AIS_RATE_HZ, 0, 0, 0, 0, 0)
    got: Counter[int] = Counter()
    end = time.monotonic() + MAX_WALL_S
    try:
        while service.poll() is None and time.monotonic() < end:
            msg = m.recv_match(blocking=True, timeout=0.2)
            if msg is not None and msg.get_type() == "AIS_VESSEL":
                got[int(msg.MMSI)] += 1
    finally:
        m.close()
    return {"gcs_ais": got}


def test_service_keeps_track_of_every_vessel_with_its_share_of_ais(tmp_path: Path) -> None:
    result = run_loop(tmp_path, SCENARIO, speedup=SPEEDUP, max_wall_s=MAX_WALL_S,
                      during=ground_station_taking_ais)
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
    for mmsi, situation in VESSELS.items():
        seen = {enc["situation"] for e in result.events_of("plan")
                for enc in e["encounters"] if enc["id"] == str(mmsi)}
        assert situation in seen, (mmsi, seen)
