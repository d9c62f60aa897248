"""The asyncio NMEA reader on UDP (loopback) and on a serial device (a pseudo-terminal)."""

from __future__ import annotations

import asyncio
import os
import socket

import pytest
from pyais.encode import encode_dict

from papf_companion.estimation.samples import AisSample
from papf_companion.nmea.reader import NmeaAisReader, NmeaSourceError
from papf_companion.nmea.source import parse_nmea_url


def _report(mmsi: int) -> bytes:
    fields = {"type": 1, "mmsi": mmsi, "speed": 8.0, "lat": 50.7, "lon": -1.25,
              "course": 45.0, "heading": 45}
    return "".join(s + "\r\n" for s in encode_dict(fields, sentence_type="VDM")).encode()


def test_source_urls():
    assert str(parse_nmea_url("udp:0.0.0.0:10110")) == "udp:0.0.0.0:10110"
    assert parse_nmea_url("/dev/ttyUSB0").baud == 38400
    assert parse_nmea_url("serial:/dev/ttyAMA1:4800").baud == 4800
    # /dev/serial/by-path names contain ':' themselves: only a numeric tail is a baud
    assert parse_nmea_url("/dev/serial/by-path/pci-0:1.2").device == "/dev/serial/by-path/pci-0:1.2"
    for bad in ("", "tcp:1.2.3.4:10110", "udp:10110", "udp:0.0.0.0:99999", "COM3"):
        with pytest.raises(ValueError, match="accepted forms"):
            parse_nmea_url(bad)


def test_udp_datagrams_are_decoded_and_dated_with_the_callers_clock():
    async def run() -> list:
        clock = [100.0]
        reader = NmeaAisReader("udp:127.0.0.1:0", now_s=lambda: clock[0], own_mmsi=235000009)
        await reader.start()
        addr = reader.local_address
        assert addr is not None
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            tx.sendto(_report(235000001), addr)
            tx.sendto(_report(235000009), addr)  # the own ship: ignored
            tx.sendto(_report(235000002).rstrip(), addr)  # no line end: still a sentence
            for _ in range(100):
                await asyncio.sleep(0.01)
                if reader.counters.get("sentences", 0) >= 3:
                    break
            clock[0] = 101.0
            tx.sendto(_report(235000003), addr)
            got = []
            async for item in reader:
                got.append(item)
                if len(got) == 3:
                    break
        await reader.close()
        assert reader.counters["own_ship"] == 1
        return got

    got = asyncio.run(run())
    assert [s.mmsi for _, s in got] == [235000001, 235000002, 235000003]
    assert all(isinstance(s, AisSample) for _, s in got)
    assert [t for t, _ in got] == [100.0, 100.0, 101.0]


def test_port_in_use_is_a_clear_error():
    async def run() -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
            busy.bind(("127.0.0.1", 0))
            port = busy.getsockname()[1]
            reader = NmeaAisReader(f"udp:127.0.0.1:{port}", now_s=lambda: 0.0)
            with pytest.raises(NmeaSourceError, match=f"udp:127.0.0.1:{port}"):
                await reader.start()

    asyncio.run(run())


def test_serial_device_lines_split_across_reads():
    async def run() -> list:
        master, slave = os.openpty()
        reader = NmeaAisReader(f"{os.ttyname(slave)}:38400", now_s=lambda: 5.0)
        await reader.start()
        data = _report(235000004) + _report(235000005)
        for i in range(0, len(data), 11):
            os.write(master, data[i:i + 11])
            await asyncio.sleep(0.002)
        for _ in range(200):
            await asyncio.sleep(0.01)
            if reader.counters.get("position_reports", 0) >= 2:
                break
        got = reader.drain()
        await reader.close()
        os.close(master)
        os.close(slave)
        return got

    got = asyncio.run(run())
    assert [s.mmsi for _, s in got] == [235000004, 235000005]


def test_missing_serial_device_is_a_clear_error():
    async def run() -> None:
        reader = NmeaAisReader("/dev/no-such-ais-receiver", now_s=lambda: 0.0)
        with pytest.raises(NmeaSourceError, match="no-such-ais-receiver"):
            await reader.start()

    asyncio.run(run())


def test_queue_keeps_the_newest_when_the_consumer_stalls():
    async def run() -> tuple[list, dict]:
        reader = NmeaAisReader("udp:127.0.0.1:0", now_s=lambda: 0.0, queue_max=2)
        await reader.start()
        addr = reader.local_address
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            for i in range(4):
                tx.sendto(_report(235000010 + i), addr)
            for _ in range(100):
                await asyncio.sleep(0.01)
                if reader.counters.get("sentences", 0) >= 4:
                    break
        got = reader.drain()
        await reader.close()
        return got, reader.counters

    got, counters = asyncio.run(run())
    assert [s.mmsi for _, s in got] == [235000012, 235000013]
    assert counters["queue_dropped"] == 2
