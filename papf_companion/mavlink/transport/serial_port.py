"""Serial link (telemetry radio, USB, UART): pyserial opens and configures the port; reads
and writes run on the event loop's reader/writer callbacks, never blocking it."""

from __future__ import annotations

import asyncio
import contextlib
import os

import serial

from papf_companion.mavlink.transport.base import SERIAL_READ_BYTES, Transport
from papf_companion.mavlink.urls import Endpoint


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
