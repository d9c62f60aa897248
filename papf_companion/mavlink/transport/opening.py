"""Open the right kind of link for an endpoint, and say in one TransportError why not."""

from __future__ import annotations

from papf_companion.mavlink.transport.base import (
    CONNECT_TIMEOUT_S,
    MAX_SEND_BUFFER_BYTES,
    Transport,
    TransportError,
)
from papf_companion.mavlink.transport.serial_port import SerialTransport
from papf_companion.mavlink.transport.tcp import TcpTransport
from papf_companion.mavlink.transport.udp import UdpTransport
from papf_companion.mavlink.urls import Endpoint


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
