"""The service avoiding traffic it knows only from NMEA AIS, in lockstep with sitl-boat.

sitl-boat sends its traffic as AIVDM datagrams (`--nmea-out`) and no AIS_VESSEL (the service
asks for none: `telemetry.ais: false`, and ArduRover's ADSB stream is off by default); the
service listens with `contacts.nmea`. The verdict is the simulator's truth log: the goal
reached, no collision, every vessel kept beyond its limit. The datagrams are not part of the
lockstep handshake, so the service reads its UDP socket at each TIMESYNC request (the
simulator sent them before it); a second run with every core busy must be the same voyage,
byte for byte.
"""

from __future__ import annotations

import hashlib
import socket
from pathlib import Path
from typing import Any

import pytest
from sitl.limits import assert_kept_up, assert_reached_in_order, assert_safe, scenario_goals
from sitl.test_determinism import cpu_burners
from support.loop import SCENARIOS, LoopResult, run_loop, tlog_messages

pytestmark = pytest.mark.sitl

SCENARIO = "three_vessels.yaml"
TRAFFIC = {235100011, 235100012, 235100013}
MAX_WALL_S = 180.0  # generous for a loaded machine


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def nmea_voyage(tmp: Path) -> LoopResult:
    port = free_udp_port()
    overrides: dict[str, Any] = {"contacts": {"nmea": f"udp:127.0.0.1:{port}"},
                                 "telemetry": {"ais": False}}
    result = run_loop(tmp, SCENARIO, overrides=overrides, max_wall_s=MAX_WALL_S,
                      sitl_args=("--nmea-out", f"udp:127.0.0.1:{port}"))
    assert result.service_rc == 0, result.service_stderr
    return result


def test_traffic_known_only_from_nmea_is_avoided_and_the_voyage_is_load_independent(
        tmp_path: Path) -> None:
    idle = nmea_voyage(tmp_path / "idle")
    assert_reached_in_order(idle, scenario_goals(SCENARIOS / SCENARIO))
    assert_safe(idle)
    assert_kept_up(idle)
    # the traffic came from NMEA only
    kinds = {m.get_type() for m in tlog_messages(idle.out / "companion.tlog")}
    assert "AIS_VESSEL" not in kinds
    assert {e["mmsi"] for e in idle.events_of("contact")} == TRAFFIC
    closed = [e for e in idle.events_of("nmea") if e.get("state") == "closed"]
    assert len(closed) == 1, idle.events_of("nmea")
    assert closed[0]["position_reports"] >= 10 * len(TRAFFIC)
    assert closed[0].get("bad_checksum", 0) == 0
    assert not [e for e in idle.events_of("rejected") if e.get("message") == "NMEA"]
    # the planner saw them: the encounters it planned around name the vessels
    planned = {str(enc.get("id")) for e in idle.events_of("plan")
               for enc in e.get("encounters") or ()}
    assert {str(m) for m in TRAFFIC} <= planned, sorted(planned)[:10]

    with cpu_burners() as pids:
        assert pids
        loaded = nmea_voyage(tmp_path / "loaded")
    digest = [hashlib.sha256((r.out / "truth.jsonl").read_bytes()).hexdigest()
              for r in (idle, loaded)]
    assert digest[0] == digest[1], "the same voyage differed under load"
