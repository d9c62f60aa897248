"""The NMEA AIS feed in the service's shell: read at once when asked (lockstep), handed to
the tracker, rejects logged, and a feed that cannot be opened stops `run` with exit 2."""

from __future__ import annotations

import asyncio
import json
import socket
import subprocess
from pathlib import Path

from pyais.encode import encode_dict
from support.processes import BIN

from papf_companion.estimation.samples import Rejected
from papf_companion.nmea.reader import NmeaAisReader
from papf_companion.service.app import CompanionService
from papf_companion.service.config import load_service_config

LAT0, LON0 = 50.78, -1.2


def _report(mmsi: int) -> bytes:
    fields = {"type": 1, "mmsi": mmsi, "speed": 8.0, "lat": LAT0 + 0.001, "lon": LON0,
              "course": 45.0, "heading": 45}
    return "".join(s + "\r\n" for s in encode_dict(fields, sentence_type="VDM")).encode()


def _config(tmp_path: Path, nmea: str) -> Path:
    path = tmp_path / "service.yaml"
    path.write_text(f"""
connection: {{url: "tcp:127.0.0.1:9"}}
origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}
goals: {{waypoints: [{{x_m: 0.0, y_m: 500.0}}]}}
contacts: {{nmea: "{nmea}"}}
""")
    return path


def test_pump_reads_the_socket_without_the_event_loop(tmp_path: Path) -> None:
    """What was sent before a TIMESYNC request is read at it, not when the loop gets to it."""
    async def run() -> tuple[int, list, list]:
        reader = NmeaAisReader("udp:127.0.0.1:0", now_s=lambda: 7.0)
        await reader.start()
        addr = reader.local_address
        assert addr is not None
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            tx.sendto(_report(235000001), addr)
            tx.sendto(_report(235000002), addr)
        before = reader.drain()  # no await since the send: the loop has not read them
        taken = reader.pump()
        after = reader.drain()
        await reader.close()
        return taken, before, after

    taken, before, after = asyncio.run(run())
    assert before == [] and taken == 2
    assert [(t, s.mmsi) for t, s in after] == [(7.0, 235000001), (7.0, 235000002)]


def test_drained_reports_reach_the_tracker_and_rejects_are_logged(tmp_path: Path) -> None:
    cfg = load_service_config(_config(tmp_path, "udp:127.0.0.1:0"))
    service = CompanionService(cfg, log_dir=tmp_path / "logs")

    async def run() -> None:
        await service.open_nmea()
        reader = service.nmea
        assert reader is not None and reader.local_address is not None
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            tx.sendto(_report(235000001), reader.local_address)
        reader._queue.append((0.0, Rejected("lat_deg", 91.5, "out of range")))
        service.drain_nmea(at_s=0.0)
        await service.close_nmea()

    asyncio.run(run())
    service.close_logs()
    tracker = service.core.sensing.tracker
    assert tracker is not None and [t.mmsi for t in tracker.tracks(0.0)] == [235000001]
    events = [json.loads(line) for line in (tmp_path / "logs" / "events.jsonl").open()]
    rejected = [e for e in events if e["event"] == "rejected"]
    assert [(e["message"], e["field"]) for e in rejected] == [("NMEA", "lat_deg")]
    contact = [e for e in events if e["event"] == "contact"]
    assert [e["mmsi"] for e in contact] == [235000001]
    nmea = [e for e in events if e["event"] == "nmea"]
    assert [e["state"] for e in nmea] == ["open", "closed"]
    assert nmea[1]["position_reports"] == 1


def test_run_exits_2_naming_the_source_when_the_port_is_taken(tmp_path: Path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", 0))
        port = busy.getsockname()[1]
        cfg = _config(tmp_path, f"udp:127.0.0.1:{port}")
        res = subprocess.run([str(BIN / "papf-companion"), "run", "--config", str(cfg),
                              "--quiet"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stderr
    assert f"udp:127.0.0.1:{port}" in res.stderr and "contacts.nmea" in res.stderr
