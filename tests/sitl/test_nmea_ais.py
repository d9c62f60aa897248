"""AIS over NMEA end to end: `sitl-boat --nmea-out` -> NmeaAisReader -> samples that match the
simulator's true traffic.

The simulator runs in lockstep with a joined MAVLink client (so vehicle time advances only as
the test reads); its AIS receiver's reports go out as AIVDM datagrams to the reader, which
runs on its own event loop in a thread, as it would in the service.
"""

from __future__ import annotations

import asyncio
import json
import math
import threading
from pathlib import Path

import pytest
from support.mavclient import connect

from papf_companion.estimation.samples import AisSample
from papf_companion.nmea.reader import NmeaAisReader

pytestmark = pytest.mark.sitl

SCENARIO = Path(__file__).with_name("scenarios") / "three_vessels.yaml"
TRAFFIC = {235100011: ("HEAD ON", 12.0, 4.0), 235100012: ("FROM STARBOARD", 15.0, 5.0),
           235100013: ("FROM PORT", 12.0, 4.0)}
RUN_S = 45.0
GUARD_S = 60.0
EARTH_M_PER_DEG = 111_195.0


class ReaderThread(threading.Thread):
    """An NmeaAisReader on 127.0.0.1 (free port), its samples dated by the test's vehicle
    time, collected until stopped."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.vehicle_s = 0.0
        self.items: list = []
        self.counters: dict[str, int] = {}
        self.port = 0
        self.ready = threading.Event()
        self.stop = threading.Event()

    def run(self) -> None:
        asyncio.run(self._main())

    async def _main(self) -> None:
        reader = NmeaAisReader("udp:127.0.0.1:0", now_s=lambda: self.vehicle_s)
        await reader.start()
        self.port = reader.local_address[1]  # type: ignore[index]
        self.ready.set()
        while not self.stop.is_set():
            await asyncio.sleep(0.02)
            self.items += reader.drain()
        await asyncio.sleep(0.2)  # the last datagrams
        self.items += reader.drain()
        self.counters = reader.counters
        await reader.close()


def _truth_tracks(path: Path) -> dict[int, list[tuple[float, float, float, float, float]]]:
    """mmsi -> [(t_s, lat, lon, heading_deg, speed_mps)] from the truth log's state lines."""
    out: dict[int, list] = {}
    for line in path.read_text().splitlines():
        rec = json.loads(line)
        for v in rec.get("vessels", ()):
            out.setdefault(v["mmsi"], []).append(
                (rec["t_s"], v["lat_deg"], v["lon_deg"], v["heading_deg"], v["speed_mps"]))
    return out


def test_sitl_boat_nmea_traffic_decodes_to_the_true_vessels(sitl_factory, vehicle,
                                                            tmp_path: Path):
    reader = ReaderThread()
    reader.start()
    assert reader.ready.wait(GUARD_S)
    truth = tmp_path / "truth.jsonl"
    sitl = sitl_factory("--lockstep", "--scenario", str(SCENARIO), "--truth", str(truth),
                        "--duration-s", str(RUN_S), "--nmea-out",
                        f"udp:127.0.0.1:{reader.port}")
    assert f"nmea-out:udp:127.0.0.1:{reader.port}" in sitl.ready_line
    m = connect(sitl.port, lockstep=True, timeout_s=GUARD_S)
    m.mav.request_data_stream_send(1, 1, 0, 10, 1)

    def clock(_msg, now_ms: int) -> None:
        reader.vehicle_s = max(reader.vehicle_s, now_ms / 1000.0)

    # read (and so advance) to the end of the run, where the simulator exits by itself
    vehicle.read_until(m, lambda _, now: now >= (RUN_S - 0.5) * 1000, clock)
    while sitl.proc.poll() is None:
        m.recv_match(blocking=True, timeout=0.1)
    m.close()
    assert sitl.proc.wait(GUARD_S) == 0
    reader.stop.set()
    reader.join(GUARD_S)

    samples = [s for _, s in reader.items]
    assert all(isinstance(s, AisSample) for s in samples), samples
    by_mmsi: dict[int, list[AisSample]] = {}
    for s in samples:
        by_mmsi.setdefault(s.mmsi, []).append(s)
    assert set(by_mmsi) == set(TRAFFIC)
    # every 10 s under way, from the first report at t = 0: at least 4 reports in 45 s each
    assert all(len(v) >= 4 for v in by_mmsi.values()), {k: len(v) for k, v in by_mmsi.items()}
    assert reader.counters.get("bad_checksum", 0) == 0
    assert reader.counters.get("fragments_dropped", 0) == 0
    assert reader.counters["static_reports"] >= 2 * len(TRAFFIC)  # first report and at 30 s

    tracks = _truth_tracks(truth)
    for mmsi, reports in by_mmsi.items():
        name, length, beam = TRAFFIC[mmsi]
        true = tracks[mmsi]
        for i, s in enumerate(reports):
            # the first report comes before its static data; all later ones carry it
            # AIS carries whole metres from the reference point (the hull centre here) to
            # bow, stern, port and starboard: 15 x 5 m goes out as 8 + 8 by 2 + 2
            if i > 0:
                assert (s.name, s.length_m, s.beam_m) == \
                    (name, 2.0 * round(length / 2), 2.0 * round(beam / 2))
            cos_lat = math.cos(math.radians(s.lat_deg))
            # the report's position lies on the vessel's true track (truth at 4 Hz, 2 m/s:
            # 0.5 m apart; AIS resolution 0.19 m)
            dist = min(math.hypot((s.lat_deg - lat) * EARTH_M_PER_DEG,
                                  (s.lon_deg - lon) * EARTH_M_PER_DEG * cos_lat)
                       for _, lat, lon, _, _ in true)
            assert dist < 1.0, (mmsi, i, dist)
            speed = true[-1][4]
            assert s.speed_mps == pytest.approx(speed, abs=0.06)  # 0.1 kn steps
            heading_compass = true[-1][3] % 360.0
            cog_compass = (90.0 - math.degrees(s.cog_enu_rad)) % 360.0
            assert min(abs(cog_compass - heading_compass),
                       360 - abs(cog_compass - heading_compass)) < 0.2
