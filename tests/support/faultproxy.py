"""A fault-injecting MAVLink proxy on loopback TCP, between the service and the vehicle.

The service connects to the proxy's port; the proxy connects on to the real (or fake)
autopilot and passes every MAVLink frame through, frame by frame, after applying the faults
currently set for that direction: drop, delay, duplicate, corrupt a byte, inject extra
frames, or a blackout (nothing passes either way). The faults can be changed while it runs,
so a test can open and close an outage at the moment it chooses. It can also play a peer that
accepts and then closes at once (`accept_then_close`). Random faults draw from a seeded
generator, so a run is repeatable.

It runs its own asyncio loop in a thread: sync tests and subprocess-based tests use it alike.
"""

from __future__ import annotations

import asyncio
import random
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

TO_VEHICLE = "to_vehicle"
TO_SERVICE = "to_service"


@dataclass
class Faults:
    """What happens to the frames going one way (probabilities per frame)."""

    drop: float = 0.0
    duplicate: float = 0.0
    corrupt: float = 0.0
    delay_s: float = 0.0
    blackout: bool = False
    mutate: Callable[[bytes], bytes | None] | None = None
    """Rewrite a frame (None drops it): e.g. re-stamp a message."""


@dataclass
class ProxyStats:
    passed: dict[str, int] = field(default_factory=lambda: {TO_VEHICLE: 0, TO_SERVICE: 0})
    dropped: dict[str, int] = field(default_factory=lambda: {TO_VEHICLE: 0, TO_SERVICE: 0})
    injected: dict[str, int] = field(default_factory=lambda: {TO_VEHICLE: 0, TO_SERVICE: 0})
    connections: int = 0


def split_frames(buf: bytearray) -> list[bytes]:
    """Take whole MAVLink 1/2 frames off the front of buf (junk before a start byte too)."""
    out: list[bytes] = []
    while buf:
        start = buf[0]
        if start == 0xFD:
            if len(buf) < 10:
                break
            size = 12 + buf[1] + (13 if buf[2] & 0x01 else 0)
        elif start == 0xFE:
            if len(buf) < 6:
                break
            size = 8 + buf[1]
        else:  # junk: pass it on as it is, one run up to the next start byte
            n = 1
            while n < len(buf) and buf[n] not in (0xFD, 0xFE):
                n += 1
            out.append(bytes(buf[:n]))
            del buf[:n]
            continue
        if len(buf) < size:
            break
        out.append(bytes(buf[:size]))
        del buf[:size]
    return out


class FaultProxy:
    """`with FaultProxy(upstream_port) as proxy:` then point the service at `proxy.port`."""

    def __init__(self, upstream_port: int, *, seed: int = 1,
                 upstream_host: str = "127.0.0.1") -> None:
        self.upstream = (upstream_host, upstream_port)
        self.faults = {TO_VEHICLE: Faults(), TO_SERVICE: Faults()}
        self.stats = ProxyStats()
        self.accept_then_close = False
        self.port = 0
        self._rng = random.Random(seed)
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, daemon=True)
        self._server: asyncio.base_events.Server | None = None
        self._writers: dict[str, list[asyncio.StreamWriter]] = {TO_VEHICLE: [],
                                                                 TO_SERVICE: []}
        self._lock = threading.Lock()

    # -- control (any thread) ---------------------------------------------------------------
    def start(self) -> FaultProxy:
        self._thread.start()
        asyncio.run_coroutine_threadsafe(self._listen(), self._loop).result(10)
        return self

    def stop(self) -> None:
        async def close() -> None:
            if self._server is not None:
                self._server.close()
            for writers in self._writers.values():
                for w in writers:
                    w.close()
        asyncio.run_coroutine_threadsafe(close(), self._loop).result(10)
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(10)

    def __enter__(self) -> FaultProxy:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def set_faults(self, direction: str, **kwargs: object) -> None:
        """Replace the faults of one direction (TO_VEHICLE or TO_SERVICE)."""
        with self._lock:
            self.faults[direction] = Faults(**kwargs)  # type: ignore[arg-type]

    def blackout(self, on: bool) -> None:
        """Nothing passes either way while on (the link is silent, the sockets stay up)."""
        with self._lock:
            for f in self.faults.values():
                f.blackout = on

    def inject(self, direction: str, frame: bytes) -> None:
        """Send one extra frame (raw bytes) to every connected peer in that direction."""
        def send() -> None:
            for w in self._writers[direction]:
                w.write(frame)
            self.stats.injected[direction] += 1
        self._loop.call_soon_threadsafe(send)

    # -- the proxy (its own loop) --------------------------------------------------------------
    async def _listen(self) -> None:
        self._server = await asyncio.start_server(self._client, "127.0.0.1", 0)
        self.port = self._server.sockets[0].getsockname()[1]

    async def _client(self, reader: asyncio.StreamReader,
                      writer: asyncio.StreamWriter) -> None:
        self.stats.connections += 1
        if self.accept_then_close:
            writer.close()
            return
        try:
            up_reader, up_writer = await asyncio.open_connection(*self.upstream)
        except OSError:
            writer.close()
            return
        self._writers[TO_VEHICLE].append(up_writer)
        self._writers[TO_SERVICE].append(writer)
        try:
            await asyncio.gather(self._pump(reader, up_writer, TO_VEHICLE),
                                 self._pump(up_reader, writer, TO_SERVICE))
        finally:
            self._writers[TO_VEHICLE].remove(up_writer)
            self._writers[TO_SERVICE].remove(writer)
            for w in (writer, up_writer):
                w.close()

    async def _pump(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter,
                    direction: str) -> None:
        buf = bytearray()
        while True:
            try:
                data = await reader.read(65536)
            except (ConnectionError, OSError):
                data = b""
            if not data:
                writer.close()
                return
            buf += data
            for frame in split_frames(buf):
                self._forward(frame, writer, direction)

    def _forward(self, frame: bytes, writer: asyncio.StreamWriter, direction: str) -> None:
        with self._lock:
            f = self.faults[direction]
        rng = self._rng
        if f.blackout or (f.drop and rng.random() < f.drop):
            self.stats.dropped[direction] += 1
            return
        if f.mutate is not None:
            mutated = f.mutate(frame)
            if mutated is None:
                self.stats.dropped[direction] += 1
                return
            frame = mutated
        if f.corrupt and rng.random() < f.corrupt and len(frame) > 2:
            i = rng.randrange(1, len(frame))
            frame = frame[:i] + bytes([frame[i] ^ 0x5A]) + frame[i + 1:]
        copies = 2 if f.duplicate and rng.random() < f.duplicate else 1
        self.stats.passed[direction] += 1
        for _ in range(copies):
            if f.delay_s > 0:
                self._loop.call_later(f.delay_s, _write, writer, frame)
            else:
                writer.write(frame)


def _write(writer: asyncio.StreamWriter, frame: bytes) -> None:
    if not writer.is_closing():
        writer.write(frame)
