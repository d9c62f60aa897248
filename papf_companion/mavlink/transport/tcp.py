"""TCP client link (ArduPilot SITL, MAVProxy/mavlink-router TCP servers): a dropped
connection ends the transport; a full inbox pauses reading rather than losing bytes."""

from __future__ import annotations

import asyncio

from papf_companion.mavlink.transport.base import (
    CONNECT_TIMEOUT_S,
    MAX_RECV_BUFFER_BYTES,
    Transport,
)
from papf_companion.mavlink.urls import Endpoint


class _TcpProtocol(asyncio.Protocol):
    def __init__(self, owner: TcpTransport) -> None:
        self.owner = owner

    def data_received(self, data: bytes) -> None:
        self.owner._received(data)
        self.owner._maybe_pause()

    def connection_lost(self, exc: Exception | None) -> None:
        reason = f"{self.owner.peer}: connection closed by the peer" if exc is None else \
            f"{self.owner.peer}: connection lost ({exc})"
        self.owner._ended(reason)


class TcpTransport(Transport):
    """A TCP client connection; the peer closing it ends the transport."""

    def __init__(self, endpoint: Endpoint, max_send_buffer_bytes: int) -> None:
        super().__init__(endpoint, max_send_buffer_bytes, self._maybe_resume)
        self._transport: asyncio.Transport | None = None
        self._paused = False

    async def _connect(self) -> None:
        loop = asyncio.get_running_loop()
        transport, _ = await asyncio.wait_for(
            loop.create_connection(lambda: _TcpProtocol(self), self.endpoint.host,
                                   self.endpoint.port),
            CONNECT_TIMEOUT_S)
        self._transport = transport

    def _maybe_pause(self) -> None:
        # backpressure instead of loss: a TCP stream must not have holes
        if not self._paused and self._transport is not None and \
                self._inbox.size >= MAX_RECV_BUFFER_BYTES // 2:
            self._paused = True
            self._transport.pause_reading()

    def _maybe_resume(self) -> None:
        if self._paused and self._transport is not None and not self._transport.is_closing():
            self._paused = False
            self._transport.resume_reading()

    def send(self, data: bytes) -> None:
        t = self._transport
        if t is None or t.is_closing() or self.closed or \
                t.get_write_buffer_size() + len(data) > self.max_send_buffer_bytes:
            self._drop(data)
            return
        t.write(data)
        self.counters["bytes_out"] += len(data)

    def _shutdown(self) -> None:
        if self._transport is not None:
            self._transport.close()
