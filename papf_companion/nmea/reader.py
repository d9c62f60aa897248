"""An asyncio reader for an NMEA AIS feed: UDP datagrams or a serial port, decoded as they come.

Each decoded sample is dated with the caller's clock (`now_s`, the service's vehicle-time
clock) when its sentence arrives and queued; the service takes them with `drain()` once a
guidance cycle (or awaits them one by one with `async for`). The queue is bounded: when the
consumer stalls, the oldest samples go first (counted as `queue_dropped`), since a newer
report of the same vessel supersedes them. A serial device that vanishes (a USB receiver
unplugged) is reopened every `reopen_s` until `close()`.
"""

from __future__ import annotations

import asyncio
import contextlib
import socket
from collections import deque
from collections.abc import AsyncIterator, Callable
from typing import Any

import serial

from papf_companion.estimation.samples import AisSample, Rejected
from papf_companion.nmea.decode import NmeaAisDecoder
from papf_companion.nmea.source import NmeaEndpoint, parse_nmea_url

SERIAL_READ_BYTES = 4096
QUEUE_MAX = 2000
REOPEN_S = 2.0

Item = tuple[float, AisSample | Rejected]
"""(arrival time on the caller's clock, sample or the reason it was rejected)."""


class NmeaSourceError(OSError):
    """The feed could not be opened (port in use, no such device); the message says which."""


class _Udp(asyncio.DatagramProtocol):
    def __init__(self, owner: NmeaAisReader) -> None:
        self.owner = owner

    def datagram_received(self, data: bytes, addr: Any) -> None:
        self.owner._received(data, datagram=True)


class NmeaAisReader:
    """`NmeaAisReader(url_or_endpoint, now_s=clock, own_mmsi=None)`; `await start()`, then
    `drain()` every cycle (or `async for t_s, sample in reader`); `await close()` at the end."""

    def __init__(self, source: str | NmeaEndpoint, *, now_s: Callable[[], float],
                 own_mmsi: int | None = None, queue_max: int = QUEUE_MAX,
                 reopen_s: float = REOPEN_S) -> None:
        self.endpoint = parse_nmea_url(source) if isinstance(source, str) else source
        self.decoder = NmeaAisDecoder(own_mmsi)
        self._now_s = now_s
        self._queue: deque[Item] = deque()
        self._queue_max = queue_max
        self._reopen_s = reopen_s
        self._wake = asyncio.Event()
        self._udp: asyncio.DatagramTransport | None = None
        self._sock: socket.socket | None = None
        self._serial: serial.Serial | None = None
        self._fd = -1
        self._loop: asyncio.AbstractEventLoop | None = None
        self._reopen_task: asyncio.Task[None] | None = None
        self._closed = False
        self.last_error = ""

    @property
    def counters(self) -> dict[str, int]:
        """The decoder's counters plus `queue_dropped`, `bytes_in` and `reopen_failures`."""
        return dict(self.decoder.counters)

    @property
    def local_address(self) -> tuple[str, int] | None:
        """The bound UDP address (to learn the port when bound to port 0)."""
        if self._udp is None:
            return None
        host, port = self._udp.get_extra_info("sockname")[:2]
        return str(host), int(port)

    # -- lifecycle ---------------------------------------------------------------------------
    async def start(self) -> None:
        """Bind the UDP port or open the serial device; NmeaSourceError says why not."""
        self._loop = asyncio.get_running_loop()
        ep = self.endpoint
        try:
            if ep.kind == "udp":
                family = socket.AF_INET6 if ":" in ep.host else socket.AF_INET
                sock = socket.socket(family, socket.SOCK_DGRAM)
                try:
                    sock.bind((ep.host, ep.port))
                    sock.setblocking(False)
                except OSError:
                    sock.close()
                    raise
                transport, _ = await self._loop.create_datagram_endpoint(
                    lambda: _Udp(self), sock=sock)
                self._udp = transport  # type: ignore[assignment]
                self._sock = sock  # kept for pump()
            else:
                self._open_serial()
        except (OSError, serial.SerialException) as exc:
            detail = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
            raise NmeaSourceError(f"cannot open NMEA source {ep}: {detail}") from exc

    def _open_serial(self) -> None:
        assert self._loop is not None
        port = serial.Serial(self.endpoint.device, self.endpoint.baud, timeout=0,
                             exclusive=True)
        self._serial = port
        self._fd = port.fileno()
        self._loop.add_reader(self._fd, self._on_readable)

    async def close(self) -> None:
        self._closed = True
        if self._reopen_task is not None:
            self._reopen_task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._reopen_task
        if self._udp is not None:
            self._udp.close()
            self._udp = None
            self._sock = None
        self._close_serial()
        self._wake.set()

    def _close_serial(self) -> None:
        port, self._serial = self._serial, None
        if port is None:
            return
        if self._loop is not None:
            self._loop.remove_reader(self._fd)
        with contextlib.suppress(OSError, serial.SerialException):
            port.close()

    async def _reopen(self) -> None:
        while not self._closed:
            await asyncio.sleep(self._reopen_s)
            try:
                self._open_serial()
                return
            except (OSError, serial.SerialException) as exc:
                self.last_error = str(exc)
                self.decoder.counters["reopen_failures"] += 1

    # -- input -------------------------------------------------------------------------------
    def _on_readable(self) -> None:
        port = self._serial
        if port is None:
            return
        try:
            data = port.read(SERIAL_READ_BYTES)
        except (OSError, serial.SerialException) as exc:
            self.last_error = f"{self.endpoint}: device lost ({exc})"
            self._close_serial()
            if not self._closed:
                self._reopen_task = asyncio.get_running_loop().create_task(self._reopen())
            return
        if data:
            self._received(data, datagram=False)

    def _received(self, data: bytes, *, datagram: bool) -> None:
        now = self._now_s()
        self.decoder.counters["bytes_in"] += len(data)
        samples = self.decoder.feed(data, now)
        if datagram:  # a datagram ends its last sentence even without a newline
            samples += self.decoder.flush(now)
        for sample in samples:
            if len(self._queue) >= self._queue_max:
                self._queue.popleft()
                self.decoder.counters["queue_dropped"] += 1
            self._queue.append((now, sample))
        if samples:
            self._wake.set()

    def pump(self) -> int:
        """Read what the source already holds, now, without waiting for the event loop to
        call back (never blocks); returns the datagrams (or serial reads) taken.

        A lockstep simulator sends its NMEA datagrams before the TIMESYNC request that ends
        its frame, and loopback UDP is in our socket when `sendto` returns: pumping at that
        request makes what the service knows at each frame independent of which socket the
        event loop happens to serve first.
        """
        taken = 0
        sock = self._sock
        if sock is not None:
            while True:
                try:
                    data = sock.recv(65536)
                except (BlockingIOError, InterruptedError):
                    break
                except OSError as exc:  # e.g. ICMP errors reported on the socket
                    self.last_error = str(exc)
                    break
                self._received(data, datagram=True)
                taken += 1
        elif self._serial is not None:
            before = self.decoder.counters["bytes_in"]
            self._on_readable()
            taken += int(self.decoder.counters["bytes_in"] != before)
        return taken

    # -- output ------------------------------------------------------------------------------
    def drain(self) -> list[Item]:
        """Everything decoded since the last call, oldest first (never blocks)."""
        out = list(self._queue)
        self._queue.clear()
        self._wake.clear()
        return out

    async def __aiter__(self) -> AsyncIterator[Item]:
        while not self._closed or self._queue:
            if not self._queue:
                self._wake.clear()
                await self._wake.wait()
                continue
            yield self._queue.popleft()
