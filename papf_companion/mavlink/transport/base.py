"""What every link is: the Transport interface, its inbox of received bytes, its errors.

``send`` never blocks and never raises (a frame that cannot be queued is dropped and
counted); ``recv`` returns what arrived since the last call, LinkClosed at the end. The kinds
of link (tcp, udp, serial_port) only say how bytes get in and out.
"""

from __future__ import annotations

import asyncio
from collections import Counter, deque
from collections.abc import Callable

from papf_companion.mavlink.urls import Endpoint

MAX_SEND_BUFFER_BYTES = 16 * 1024
"""Outgoing backlog beyond which new frames are dropped: at 57600 baud this is ~3 s of
traffic, already too old for a guidance target."""
MAX_RECV_BUFFER_BYTES = 1024 * 1024
"""Unread input beyond which datagrams/serial bytes are dropped (TCP pauses reading)."""
CONNECT_TIMEOUT_S = 5.0
SERIAL_READ_BYTES = 4096


class LinkClosed(ConnectionError):  # noqa: N818 - names an event, like EOFError
    """The link is gone: the peer closed it, the device vanished, or ``close()`` was called."""


class TransportError(OSError):
    """The link could not be opened; retrying may help (the peer may not be up yet)."""


class _Inbox:
    """Received chunks waiting for ``recv``, with an end-of-link marker."""

    def __init__(self, max_bytes: int, on_drained: Callable[[], None] | None = None) -> None:
        self._chunks: deque[bytes] = deque()
        self.size = 0
        self.max_bytes = max_bytes
        self._on_drained = on_drained
        self._waiter: asyncio.Future[None] | None = None
        self.closed_reason: str | None = None

    def put(self, data: bytes) -> bool:
        """Queue ``data``; False (dropped) when full or closed."""
        if self.closed_reason is not None or self.size + len(data) > self.max_bytes:
            return False
        self._chunks.append(data)
        self.size += len(data)
        self._wake()
        return True

    def close(self, reason: str) -> None:
        if self.closed_reason is None:
            self.closed_reason = reason
        self._wake()

    def _wake(self) -> None:
        if self._waiter is not None and not self._waiter.done():
            self._waiter.set_result(None)

    async def get(self) -> bytes:
        while not self._chunks:
            if self.closed_reason is not None:
                raise LinkClosed(self.closed_reason)
            self._waiter = asyncio.get_running_loop().create_future()
            try:
                await self._waiter
            finally:
                self._waiter = None
        data = b"".join(self._chunks)
        self._chunks.clear()
        self.size = 0
        if self._on_drained is not None:
            self._on_drained()
        return data


class Transport:
    """Bytes to and from one peer. Subclasses provide ``send`` and ``_shutdown``."""

    def __init__(self, endpoint: Endpoint, max_send_buffer_bytes: int,
                 on_drained: Callable[[], None] | None = None) -> None:
        self.endpoint = endpoint
        self.max_send_buffer_bytes = max_send_buffer_bytes
        self.counters: Counter[str] = Counter()
        """``bytes_in``, ``bytes_out``, ``send_dropped`` / ``send_dropped_bytes``,
        ``recv_dropped_bytes``, ``send_errors``."""
        self._inbox = _Inbox(MAX_RECV_BUFFER_BYTES, on_drained)

    @property
    def peer(self) -> str:
        return str(self.endpoint)

    @property
    def closed(self) -> bool:
        return self._inbox.closed_reason is not None

    async def recv(self) -> bytes:
        """The bytes received since the last call (waits for at least one); LinkClosed at
        the end."""
        return await self._inbox.get()

    def send(self, data: bytes) -> None:
        raise NotImplementedError

    async def close(self) -> None:
        """Close the link; a pending or later ``recv`` raises LinkClosed."""
        self._ended("closed by us")
        self._shutdown()
        await asyncio.sleep(0)  # let the loop run the transport's close callbacks

    def _shutdown(self) -> None:
        raise NotImplementedError

    def _received(self, data: bytes) -> None:
        if self._inbox.put(data):
            self.counters["bytes_in"] += len(data)
        else:
            self.counters["recv_dropped_bytes"] += len(data)

    def _ended(self, reason: str) -> None:
        self._inbox.close(reason)

    def _drop(self, data: bytes) -> None:
        self.counters["send_dropped"] += 1
        self.counters["send_dropped_bytes"] += len(data)
