"""The service process's link over real loopback sockets, through the fault proxy, to the
scripted fake autopilot (tests/support): back-off, signing, injected frames."""

from __future__ import annotations

import asyncio
import hashlib
import os
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from support.fakeautopilot import FakeAutopilot, Step, ardurover_heartbeat, global_position
from support.faultproxy import TO_SERVICE, TO_VEHICLE, FaultProxy

from papf_companion.service.app import CompanionService
from papf_companion.service.config import load_service_config

PASSPHRASE = "sea-trial-7"
KEY = hashlib.sha256(PASSPHRASE.encode()).digest()


def _service(tmp_path: Path, port: int, connection: str = "") -> CompanionService:
    cfg = tmp_path / "service.yaml"
    cfg.write_text(f"""
connection: {{url: "tcp:127.0.0.1:{port}"{connection}}}
origin: {{lat_deg: 47.0, lon_deg: 8.0}}
goals: {{waypoints: [{{x_m: 0.0, y_m: 500.0}}]}}
logs: {{tlog: false, events: false}}
""")
    return CompanionService(load_service_config(cfg))


def _run_for(svc: CompanionService, wall_s: float) -> None:
    async def main() -> None:
        stop = asyncio.Event()
        task = asyncio.create_task(svc.run(stop))
        await asyncio.sleep(wall_s)
        stop.set()
        await asyncio.wait_for(task, 30.0)
    asyncio.run(main())


def test_a_peer_that_accepts_and_closes_is_not_hammered(tmp_path: Path) -> None:
    """Before: 550 reconnects a second and 22,346 transport events in 20 s."""
    with FakeAutopilot() as fake, FaultProxy(fake.port) as proxy:
        proxy.accept_then_close = True
        svc = _service(tmp_path, proxy.port)
        _run_for(svc, 2.0)
    # 0.1 + 0.2 + 0.4 + 0.8 s of back-off fit into 2 s: at most a handful of connections
    assert 2 <= proxy.stats.connections <= 8, proxy.stats.connections
    assert svc.events.counts.get("transport", 0) <= 2 * 8


def test_the_service_signs_and_ignores_an_unsigned_impostor(tmp_path: Path) -> None:
    key_file = tmp_path / "signing.key"
    key_file.write_text(PASSPHRASE)
    os.chmod(key_file, 0o600)
    steps = [Step(0.1 * i, global_position(1000 + 100 * i)) for i in range(1, 30)]
    with FakeAutopilot(script=steps, signing_key=KEY) as fake, FaultProxy(fake.port) as proxy:
        svc = _service(tmp_path, proxy.port,
                       f", signing_key_file: {key_file}, require_signed: true")

        def impostor() -> None:  # from the vehicle's ids, unsigned: "MANUAL, disarmed"
            time.sleep(1.5)
            frame = ardurover_heartbeat(custom_mode=0, armed=False).pack(
                mavlink.MAVLink(None, 1, 1))
            proxy.inject(TO_SERVICE, frame)

        async def main() -> None:
            stop = asyncio.Event()
            task = asyncio.create_task(svc.run(stop))
            await asyncio.to_thread(impostor)
            end = time.monotonic() + 10.0  # a hang guard: the count decides, not the wait
            while time.monotonic() < end and not svc.codec.counters["bad_signature"]:
                await asyncio.sleep(0.05)
            await asyncio.sleep(0.2)
            stop.set()
            await asyncio.wait_for(task, 30.0)

        asyncio.run(main())
    from_service = [r for r in fake.received if r.msg.get_srcComponent() == 191]
    assert len(from_service) >= 2
    assert all(r.signed for r in from_service)  # signed with the key the fake checks
    assert proxy.stats.injected[TO_SERVICE] == 1
    assert svc.link.mode_name == "GUIDED" and svc.link.armed
    assert svc.codec.counters["bad_signature"] >= 1


def test_the_proxy_drops_duplicates_delays_and_blacks_out(tmp_path: Path) -> None:
    from pymavlink import mavutil

    with FakeAutopilot(heartbeat=False) as fake, FaultProxy(fake.port) as proxy:
        m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{proxy.port}", source_system=200,
                                       autoreconnect=False)

        def burst(n: int) -> None:
            for i in range(n):
                m.mav.named_value_int_send(i, b"n", i)

        def wait_count(n: int) -> int:
            end = time.monotonic() + 5.0
            while time.monotonic() < end and len(fake.of_type("NAMED_VALUE_INT")) < n:
                time.sleep(0.02)
            return len(fake.of_type("NAMED_VALUE_INT"))

        burst(5)
        assert wait_count(5) == 5
        proxy.set_faults(TO_VEHICLE, duplicate=1.0)
        burst(5)
        assert wait_count(15) == 15
        proxy.blackout(True)
        burst(5)
        time.sleep(0.3)
        assert len(fake.of_type("NAMED_VALUE_INT")) == 15
        assert proxy.stats.dropped[TO_VEHICLE] == 5
        proxy.set_faults(TO_VEHICLE, delay_s=0.2)
        burst(2)
        assert wait_count(17) == 17
        m.close()


def test_a_run_of_short_sessions_is_logged_as_a_few_lines_with_a_count(tmp_path: Path) -> None:
    """Before: an `open` and a `closed` event for every reconnect."""
    with FakeAutopilot() as fake, FaultProxy(fake.port) as proxy:
        proxy.accept_then_close = True
        svc = _service(tmp_path, proxy.port)
        _run_for(svc, 2.5)
    assert proxy.stats.connections >= 4, proxy.stats.connections
    # the first open, the first close, the first back-off: then quiet until a 100th repeat
    assert svc.events.counts.get("transport", 0) <= 3, svc.events.counts
    assert svc._repeats.counts["open"] == proxy.stats.connections
