"""Transports on real loopback sockets and a real pseudo-terminal."""

from __future__ import annotations

import asyncio
import contextlib
import os
import socket
from collections.abc import Awaitable
from pathlib import Path
from typing import Any, TypeVar

import pytest

from papf_companion.mavlink.transport import (
    LinkClosed,
    Transport,
    TransportError,
    connect_with_retry,
    open_transport,
)
from papf_companion.mavlink.urls import parse_url

T = TypeVar("T")
FRAME = bytes(range(256)) * 4


def run(coro: Awaitable[T], timeout_s: float = 5.0) -> T:
    async def guarded() -> T:
        return await asyncio.wait_for(coro, timeout_s)
    return asyncio.run(guarded())


async def recv_exactly(transport: Transport, size: int) -> bytes:
    data = b""
    while len(data) < size:
        data += await transport.recv()
    return data


def free_port(kind: int = socket.SOCK_STREAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


# -- TCP ----------------------------------------------------------------------------------------
async def _echo_server(port: int = 0) -> asyncio.Server:
    async def handle(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        while data := await reader.read(65536):
            if data.endswith(b"BYE"):
                break
            writer.write(data)
            await writer.drain()
        writer.close()
    return await asyncio.start_server(handle, "127.0.0.1", port)


def test_tcp_round_trip_then_peer_close() -> None:
    async def scenario() -> None:
        server = await _echo_server()
        port = server.sockets[0].getsockname()[1]
        transport = await open_transport(parse_url(f"tcp:127.0.0.1:{port}"))
        assert transport.peer == f"tcp:127.0.0.1:{port}"
        transport.send(FRAME)
        assert await recv_exactly(transport, len(FRAME)) == FRAME
        transport.send(b"BYE")
        with pytest.raises(LinkClosed, match="closed by the peer"):
            while True:
                await transport.recv()
        assert transport.closed
        transport.send(b"late")
        assert transport.counters["send_dropped"] == 1
        assert transport.counters["bytes_out"] == len(FRAME) + 3
        await transport.close()
        server.close()
        await server.wait_closed()
    run(scenario())


def test_tcp_refused_is_a_transport_error_naming_the_url() -> None:
    port = free_port()
    with pytest.raises(TransportError, match=f"cannot open tcp:127.0.0.1:{port}"):
        run(open_transport(parse_url(f"tcp:127.0.0.1:{port}")))


def test_reconnects_when_the_server_comes_back() -> None:
    async def scenario() -> None:
        server = await _echo_server()
        port = server.sockets[0].getsockname()[1]
        endpoint = parse_url(f"tcp:127.0.0.1:{port}")
        stop = asyncio.Event()
        first = await connect_with_retry(endpoint, stop)
        assert first is not None
        server.close()
        first.send(b"BYE")  # the server's handler closes this connection
        with pytest.raises(LinkClosed):
            while True:
                await first.recv()
        await server.wait_closed()
        errors: list[TransportError] = []
        retry = asyncio.create_task(connect_with_retry(endpoint, stop, max_backoff_s=0.2,
                                                       on_error=errors.append))
        await asyncio.sleep(0.4)
        assert not retry.done() and errors  # refused a few times meanwhile
        server = await _echo_server(port)
        second = await retry
        assert second is not None
        second.send(b"again")
        assert await recv_exactly(second, 5) == b"again"
        await second.close()
        server.close()
        await server.wait_closed()
    run(scenario())


def test_retry_gives_up_when_told_to_stop() -> None:
    async def scenario() -> None:
        stop = asyncio.Event()
        endpoint = parse_url(f"tcp:127.0.0.1:{free_port()}")
        task = asyncio.create_task(connect_with_retry(endpoint, stop))
        await asyncio.sleep(0.2)
        stop.set()
        assert await asyncio.wait_for(task, 1.0) is None
    run(scenario())


# -- UDP ----------------------------------------------------------------------------------------
def test_udpin_answers_the_last_sender() -> None:
    async def scenario() -> None:
        loop = asyncio.get_running_loop()
        transport = await open_transport(parse_url("udpin:127.0.0.1:0"))
        transport.send(b"nobody yet")
        assert transport.counters["send_dropped"] == 1
        port = transport.local_address[1]
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as a, \
                socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as b:
            for s in (a, b):
                s.setblocking(False)
                s.bind(("127.0.0.1", 0))
            a.sendto(b"from a", ("127.0.0.1", port))
            assert await transport.recv() == b"from a"
            transport.send(b"to a")
            assert await loop.sock_recv(a, 100) == b"to a"
            b.sendto(b"from b", ("127.0.0.1", port))
            assert await transport.recv() == b"from b"
            assert f"{b.getsockname()[1]}" in transport.peer
            transport.send(b"to b")
            assert await loop.sock_recv(b, 100) == b"to b"
        await transport.close()
    run(scenario())


def test_udpout_sends_to_its_address_and_hears_replies() -> None:
    async def scenario() -> None:
        loop = asyncio.get_running_loop()
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as vehicle:
            vehicle.setblocking(False)
            vehicle.bind(("127.0.0.1", 0))
            port = vehicle.getsockname()[1]
            transport = await open_transport(parse_url(f"udpout:127.0.0.1:{port}"))
            transport.send(b"hello")
            data, addr = await loop.sock_recvfrom(vehicle, 100)
            assert data == b"hello"
            vehicle.sendto(b"reply", addr)
            assert await transport.recv() == b"reply"
            await transport.close()
    run(scenario())


def test_close_wakes_a_waiting_recv() -> None:
    async def scenario() -> None:
        transport = await open_transport(parse_url("udpin:127.0.0.1:0"))
        waiting = asyncio.create_task(transport.recv())
        await asyncio.sleep(0.01)
        await transport.close()
        with pytest.raises(LinkClosed, match="closed by us"):
            await waiting
    run(scenario())


# -- serial (a pseudo-terminal pair) -------------------------------------------------------------
@pytest.fixture
def pty() -> Any:
    master, slave = os.openpty()
    name = os.ttyname(slave)
    os.set_blocking(master, False)
    state = {"master": master}
    yield name, state
    os.close(slave)
    if state["master"] is not None:
        os.close(state["master"])


async def _read_master(master: int, size: int) -> bytes:
    data = b""
    while len(data) < size:
        try:
            data += os.read(master, 65536)
        except BlockingIOError:
            await asyncio.sleep(0.005)
    return data


def test_serial_both_ways_then_device_gone(pty: Any) -> None:
    name, state = pty

    async def scenario() -> None:
        transport = await open_transport(parse_url(f"{name}:115200"))
        assert transport.peer == f"{name}:115200"
        os.write(state["master"], FRAME)
        assert await recv_exactly(transport, len(FRAME)) == FRAME
        transport.send(FRAME[:300])
        assert await _read_master(state["master"], 300) == FRAME[:300]
        os.close(state["master"])
        state["master"] = None
        with pytest.raises(LinkClosed, match="device lost"):
            while True:
                await transport.recv()
        await transport.close()
    run(scenario())


def test_serial_send_never_blocks_and_drops_beyond_the_backlog(pty: Any) -> None:
    name, state = pty

    async def scenario() -> None:
        transport = await open_transport(parse_url(name), max_send_buffer_bytes=8192)
        total = 0
        for _ in range(200):  # nobody reads the other end
            transport.send(FRAME)
            total += len(FRAME)
        assert transport.counters["send_dropped"] > 0
        queued = total - transport.counters["send_dropped_bytes"]
        assert transport.counters["bytes_out"] <= queued <= \
            transport.counters["bytes_out"] + 8192
        drained = await _read_master(state["master"], transport.counters["bytes_out"])
        assert drained.startswith(FRAME)
        await transport.close()
    run(scenario())


def test_missing_serial_device_is_a_transport_error() -> None:
    with pytest.raises(TransportError, match="cannot open /dev/no-such-tty:57600"):
        run(open_transport(parse_url("/dev/no-such-tty")))


def test_serial_device_that_appears_later_is_opened(pty: Any, tmp_path: Path) -> None:
    """A USB radio plugged in after start-up: its device node appears, the retry opens it."""
    name, state = pty
    radio = tmp_path / "ttyRADIO"

    async def scenario() -> None:
        stop = asyncio.Event()
        errors: list[TransportError] = []
        task = asyncio.create_task(connect_with_retry(parse_url(f"{radio}:57600"), stop,
                                                      max_backoff_s=0.1,
                                                      on_error=errors.append))
        await asyncio.sleep(0.3)
        assert not task.done() and errors
        radio.symlink_to(name)
        transport = await task
        assert transport is not None
        os.write(state["master"], b"\xfe\x09")
        assert await recv_exactly(transport, 2) == b"\xfe\x09"
        await transport.close()
    run(scenario())


# -- back-off after a peer that accepts and closes at once -------------------------------------
def test_a_peer_that_accepts_and_closes_is_backed_off_not_hammered() -> None:
    """Before: 550 reconnects a second. Now the waits double up to the cap."""
    from papf_companion.mavlink.transport import ReconnectBackoff

    async def scenario() -> tuple[int, list[tuple[int, float]]]:
        accepted = 0

        async def hang_up(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
            nonlocal accepted
            accepted += 1
            writer.close()

        server = await asyncio.start_server(hang_up, "127.0.0.1", 0)
        endpoint = parse_url(f"tcp:127.0.0.1:{server.sockets[0].getsockname()[1]}")
        stop = asyncio.Event()
        policy = ReconnectBackoff(initial_s=0.1, max_s=0.4, stable_s=5.0)
        shorts: list[tuple[int, float]] = []

        async def service_loop() -> None:  # what the service's I/O loop does
            while not stop.is_set():
                t = await connect_with_retry(endpoint, stop, backoff=policy,
                                             on_short_session=lambda n, w: shorts.append((n, w)))
                if t is None:
                    return
                with contextlib.suppress(LinkClosed):
                    while True:
                        await t.recv()
                await t.close()

        task = asyncio.create_task(service_loop())
        await asyncio.sleep(1.5)
        stop.set()
        await asyncio.wait_for(task, 2.0)
        server.close()
        await server.wait_closed()
        return accepted, shorts

    accepted, shorts = run(scenario())
    # waits 0.1, 0.2, 0.4, 0.4, ... : at most 1 + 1.5 s / 0.1 s would need no back-off at all
    assert 2 <= accepted <= 6
    assert [w for _, w in shorts[:4]] == pytest.approx([0.1, 0.2, 0.4, 0.4][:len(shorts[:4])])
    assert [n for n, _ in shorts] == list(range(1, len(shorts) + 1))


def test_a_session_that_lasted_resets_the_back_off() -> None:
    from papf_companion.mavlink.transport import ReconnectBackoff

    b = ReconnectBackoff(initial_s=0.1, max_s=1.0, stable_s=5.0)
    b.opened(0.0)
    assert b.before_open(0.01) == pytest.approx(0.1)
    b.opened(1.0)
    assert b.before_open(1.01) == pytest.approx(0.2)
    b.opened(2.0)
    assert b.before_open(20.0) == 0.0 and b.short_sessions == 0


def test_repeat_log_says_a_repetition_once_with_a_count() -> None:
    from papf_companion.mavlink.transport import RepeatLog

    log = RepeatLog(every=100)
    said = [n for n in (log.note("closed") for _ in range(250)) if n is not None]
    assert said == [1, 100, 200]
    assert log.flush("closed") == 50 and log.note("closed") == 1
