"""UDP links: ``udpin`` binds and answers the address the last datagram came from (as
pymavlink's ``udpin``); ``udpout`` sends to a fixed address from an ephemeral port."""

from __future__ import annotations

import asyncio
from typing import Any

from papf_companion.mavlink.transport.base import Transport
from papf_companion.mavlink.urls import Endpoint


class _UdpProtocol(asyncio.DatagramProtocol):
    def __init__(self, owner: UdpTransport) -> None:
        self.owner = owner

    def datagram_received(self, data: bytes, addr: Any) -> None:
        self.owner._datagram(data, addr)

    def error_received(self, exc: Exception) -> None:
        # e.g. ICMP port unreachable while the autopilot is not up yet: not fatal for UDP
        self.owner.counters["send_errors"] += 1

    def connection_lost(self, exc: Exception | None) -> None:
        self.owner._ended(f"{self.owner.peer}: socket closed")


class UdpTransport(Transport):
    """``udpin`` answers the last sender; ``udpout`` talks to its fixed address."""

    def __init__(self, endpoint: Endpoint, max_send_buffer_bytes: int) -> None:
        super().__init__(endpoint, max_send_buffer_bytes)
        self._transport: asyncio.DatagramTransport | None = None
        self.remote: tuple[Any, ...] | None = None
        """Where replies go: the last sender (udpin) or the fixed address (udpout)."""

    async def _open(self) -> None:
        loop = asyncio.get_running_loop()
        address = (self.endpoint.host, self.endpoint.port)
        if self.endpoint.kind == "udpin":
            transport, _ = await loop.create_datagram_endpoint(
                lambda: _UdpProtocol(self), local_addr=address)
        else:
            transport, _ = await loop.create_datagram_endpoint(
                lambda: _UdpProtocol(self), remote_addr=address)
            self.remote = transport.get_extra_info("peername")
        self._transport = transport

    @property
    def local_address(self) -> tuple[Any, ...] | None:
        """The bound address (the real port when udpin was given port 0)."""
        if self._transport is None:
            return None
        return self._transport.get_extra_info("sockname")

    @property
    def peer(self) -> str:
        if self.endpoint.kind == "udpin" and self.remote is not None:
            return f"{self.endpoint} (last heard {self.remote[0]}:{self.remote[1]})"
        return str(self.endpoint)

    def _datagram(self, data: bytes, addr: Any) -> None:
        if self.endpoint.kind == "udpin":
            self.remote = addr
        self._received(data)

    def send(self, data: bytes) -> None:
        t = self._transport
        if t is None or t.is_closing() or self.closed or self.remote is None or \
                t.get_write_buffer_size() + len(data) > self.max_send_buffer_bytes:
            self._drop(data)
            return
        if self.endpoint.kind == "udpin":
            t.sendto(data, self.remote)
        else:
            t.sendto(data)
        self.counters["bytes_out"] += len(data)

    def _shutdown(self) -> None:
        if self._transport is not None:
            self._transport.close()
