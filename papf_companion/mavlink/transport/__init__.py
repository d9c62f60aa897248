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

The parts: the interface and its inbox (``base``), one module per kind of link (``tcp``,
``udp``, ``serial_port``), opening one from an endpoint (``opening``) and the reconnect loop
with its back-off and repeat counting (``retry``). Import from here.
"""

from papf_companion.mavlink.transport.base import (
    CONNECT_TIMEOUT_S,
    MAX_RECV_BUFFER_BYTES,
    MAX_SEND_BUFFER_BYTES,
    SERIAL_READ_BYTES,
    LinkClosed,
    Transport,
    TransportError,
)
from papf_companion.mavlink.transport.opening import open_transport
from papf_companion.mavlink.transport.retry import (
    ReconnectBackoff,
    RepeatLog,
    backoff_for,
    connect_with_retry,
)
from papf_companion.mavlink.transport.serial_port import SerialTransport
from papf_companion.mavlink.transport.tcp import TcpTransport
from papf_companion.mavlink.transport.udp import UdpTransport

__all__ = [
    "CONNECT_TIMEOUT_S", "MAX_RECV_BUFFER_BYTES", "MAX_SEND_BUFFER_BYTES", "SERIAL_READ_BYTES",
    "LinkClosed", "ReconnectBackoff", "RepeatLog", "SerialTransport", "TcpTransport",
    "Transport", "TransportError", "UdpTransport", "backoff_for", "connect_with_retry",
    "open_transport",
]
