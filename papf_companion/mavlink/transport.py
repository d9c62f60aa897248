"""The only I/O of the MAVLink layer: bytes to and from the autopilot over asyncio.

One interface for every kind of link: ``await recv()`` for the next bytes (``LinkClosed`` when
the link is gone), ``send()`` which never blocks and never raises (a frame that cannot be
queued is dropped and counted: a stale guidance target is worse than a missing one), and
``await close()``. Reconnecting is the caller's loop around :func:`connect_with_retry`.

- TCP client (ArduPilot SITL, MAVProxy/mavlink-router TCP servers); a dropped connection
  ends the transport.
- UDP in: bind and answer the address the last datagram came from, as pymavlink's ``udpin``.
- UDP out: send to a fixed address from an ephemeral port and receive the replies.
- Serial: pyserial opens and configures the port; reads and writes run on the event loop's
  reader/writer callbacks, never blocking it.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
from collections import Counter, deque
from collections.abc import Callable
from typing import Any

import serial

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


# -- TCP ----------------------------------------------------------------------------------------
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


# -- UDP ----------------------------------------------------------------------------------------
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


# -- serial -------------------------------------------------------------------------------------
class SerialTransport(Transport):
    """A serial port (telemetry radio, USB, UART) read and written from the event loop."""

    def __init__(self, endpoint: Endpoint, max_send_buffer_bytes: int) -> None:
        super().__init__(endpoint, max_send_buffer_bytes)
        self._port: serial.Serial | None = None
        self._fd = -1
        self._out = bytearray()
        self._writing = False
        self._loop: asyncio.AbstractEventLoop | None = None

    def _open(self) -> None:
        self._loop = asyncio.get_running_loop()
        self._port = serial.Serial(self.endpoint.device, self.endpoint.baud, timeout=0,
                                   write_timeout=0, exclusive=True)
        self._fd = self._port.fileno()
        self._loop.add_reader(self._fd, self._on_readable)

    def _on_readable(self) -> None:
        port = self._port
        if port is None:
            return
        try:
            data = port.read(SERIAL_READ_BYTES)
        except (serial.SerialException, OSError) as exc:
            self._fail(f"{self.peer}: device lost ({exc})")
            return
        if data:
            self._received(data)

    def send(self, data: bytes) -> None:
        if self._port is None or self.closed or \
                len(self._out) + len(data) > self.max_send_buffer_bytes:
            self._drop(data)
            return
        self._out += data
        if not self._writing:
            self._flush()

    def _flush(self) -> None:
        # os.write on the non-blocking descriptor pyserial opened: pyserial's own write
        # busy-loops on EAGAIN when write_timeout is 0
        try:
            written = os.write(self._fd, self._out) if self._out else 0
        except BlockingIOError:
            written = 0
        except OSError as exc:
            self._fail(f"{self.peer}: write failed ({exc})")
            return
        self.counters["bytes_out"] += written
        del self._out[:written]
        assert self._loop is not None
        if self._out and not self._writing:
            self._writing = True
            self._loop.add_writer(self._fd, self._flush)
        elif not self._out and self._writing:
            self._writing = False
            self._loop.remove_writer(self._fd)

    def _fail(self, reason: str) -> None:
        self._ended(reason)
        self._shutdown()

    def _shutdown(self) -> None:
        port, self._port = self._port, None
        if port is None:
            return
        if self._loop is not None:
            self._loop.remove_reader(self._fd)
            if self._writing:
                self._loop.remove_writer(self._fd)
        self._writing = False
        self._out.clear()
        with contextlib.suppress(OSError, serial.SerialException):
            port.close()


# -- opening ------------------------------------------------------------------------------------
async def open_transport(endpoint: Endpoint, *,
                         max_send_buffer_bytes: int = MAX_SEND_BUFFER_BYTES) -> Transport:
    """Open the link; TransportError (an OSError) says why it could not be opened."""
    try:
        if endpoint.kind == "tcp":
            tcp = TcpTransport(endpoint, max_send_buffer_bytes)
            await tcp._connect()
            return tcp
        if endpoint.kind in ("udpin", "udpout"):
            udp = UdpTransport(endpoint, max_send_buffer_bytes)
            await udp._open()
            return udp
        if endpoint.kind == "serial":
            port = SerialTransport(endpoint, max_send_buffer_bytes)
            port._open()
            return port
    except TimeoutError:
        raise TransportError(f"cannot open {endpoint}: no answer within "
                             f"{CONNECT_TIMEOUT_S:g} s") from None
    except OSError as exc:  # includes serial.SerialException
        detail = exc.strerror or str(exc) or type(exc).__name__
        raise TransportError(f"cannot open {endpoint}: {detail}") from exc
    raise ValueError(f"endpoint kind '{endpoint.kind}' is not one of tcp, udpin, udpout, "
                     "serial")


class ReconnectBackoff:
    """How long to wait before the next attempt to open one endpoint.

    Refused attempts back off exponentially (``initial_s``, doubling, capped at ``max_s``).
    So do links that open and then close at once (a peer that accepts and hangs up, a router
    whose upstream is down): a session shorter than ``stable_s`` counts as a failure, or the
    service would reconnect hundreds of times a second. A session that lasted resets it.
    ``short_sessions`` counts the consecutive short ones, for a log line with a count.
    """

    def __init__(self, initial_s: float = 0.1, max_s: float = 5.0,
                 stable_s: float = 5.0) -> None:
        for name, value in (("initial_s", initial_s), ("max_s", max_s),
                            ("stable_s", stable_s)):
            if not value > 0:
                raise ValueError(f"{name} must be > 0, got {value!r}")
        self.initial_s = min(initial_s, max_s)
        self.max_s = max_s
        self.stable_s = stable_s
        self.delay_s = 0.0
        self.short_sessions = 0
        self._opened_at_s: float | None = None

    def failed(self) -> float:
        """An attempt was refused: the wait before the next one."""
        self.delay_s = self.initial_s if self.delay_s == 0.0 else min(self.delay_s * 2.0,
                                                                       self.max_s)
        return self.delay_s

    def opened(self, now_s: float) -> None:
        self._opened_at_s = now_s

    def before_open(self, now_s: float) -> float:
        """The wait before opening again, judged by how long the last session lasted."""
        opened = self._opened_at_s
        if opened is None:
            return 0.0
        self._opened_at_s = None
        if now_s - opened >= self.stable_s:
            self.delay_s = 0.0
            self.short_sessions = 0
            return 0.0
        self.short_sessions += 1
        return self.failed()


_BACKOFFS: dict[str, ReconnectBackoff] = {}
"""One back-off per endpoint for callers that do not keep their own: it must outlive the
call, because the session it judges happens between two calls."""


def backoff_for(endpoint: Endpoint) -> ReconnectBackoff:
    return _BACKOFFS.setdefault(str(endpoint), ReconnectBackoff())


async def connect_with_retry(endpoint: Endpoint, stop_event: asyncio.Event,
                             max_backoff_s: float = 2.0, *, initial_backoff_s: float = 0.1,
                             on_error: Callable[[TransportError], None] | None = None,
                             backoff: ReconnectBackoff | None = None,
                             on_short_session: Callable[[int, float], None] | None = None,
                             ) -> Transport | None:
    """Open the link, retrying with exponential backoff until it opens or ``stop_event`` is
    set (then None). The autopilot may boot after us, a router may restart, a USB radio may
    be re-plugged: none of that should need a restart of the service.

    Called again after the link closed, it first waits out the back-off if that session was
    short (see ReconnectBackoff; ``backoff`` defaults to one kept per endpoint), and tells
    ``on_short_session(count, wait_s)`` so the caller can log one line with a count.
    """
    loop = asyncio.get_running_loop()
    policy = backoff if backoff is not None else backoff_for(endpoint)
    wait_s = policy.before_open(loop.time())
    if wait_s > 0:
        if on_short_session is not None:
            on_short_session(policy.short_sessions, wait_s)
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop_event.wait(), wait_s)
    backoff_s = min(initial_backoff_s, max_backoff_s)
    while not stop_event.is_set():
        try:
            transport = await open_transport(endpoint)
        except TransportError as exc:
            if on_error is not None:
                on_error(exc)
        else:
            policy.opened(loop.time())
            return transport
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop_event.wait(), backoff_s)
        backoff_s = min(backoff_s * 2.0, max_backoff_s)
    return None


class RepeatLog:
    """Say a repeating message once, then once per ``every`` repeats with the count.

    ``note(key)`` returns the count to log now (1 the first time, then every ``every``-th),
    or None to stay quiet; ``flush(key)`` returns the repeats not yet reported (say them
    when the repetition ends). So 550 reconnects a second make two lines, not 22,346.
    """

    def __init__(self, every: int = 100) -> None:
        if every < 1:
            raise ValueError(f"every must be >= 1, got {every!r}")
        self.every = every
        self.counts: Counter[str] = Counter()
        self._reported: Counter[str] = Counter()

    def note(self, key: str) -> int | None:
        self.counts[key] += 1
        n = self.counts[key]
        if n == 1 or n % self.every == 0:
            self._reported[key] = n
            return n
        return None

    def flush(self, key: str) -> int:
        """Repeats since the last report (0 if none), and start counting afresh."""
        unreported = self.counts[key] - self._reported[key]
        self.counts[key] = self._reported[key] = 0
        return unreported
