"""The simulator's sockets: a multi-client TCP server, UDP listeners and fixed UDP outputs.

This is the only module that opens sockets. Every connected client (a TCP connection, a UDP
sender heard by a listener, or a fixed ``--out`` address) is one *link* with its own MAVLink
codec, so each has its own parser state and sequence numbers as on a multi-port autopilot.
Everything is non-blocking and driven by :meth:`LinkHub.poll`; it never raises on a client
misbehaving or vanishing, it reports the link as closed.
"""

from __future__ import annotations

import contextlib
import selectors
import socket
from collections.abc import Iterable
from dataclasses import dataclass

from sitl_boat.autopilot.codec import MavCodec

MAX_OUTPUT_BUFFER_BYTES = 4 * 1024 * 1024
"""A TCP client that stops reading loses new frames beyond this backlog (like a full UART)."""
MAX_UDP_PEERS = 16
RECV_BYTES = 65536


class EndpointError(ValueError):
    """A malformed --listen/--out address."""


@dataclass(frozen=True, slots=True)
class Endpoint:
    """``tcp:HOST:PORT`` or ``udp:HOST:PORT``."""

    kind: str
    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.kind}:{self.host}:{self.port}"


def parse_endpoint(text: str) -> Endpoint:
    """Parse ``tcp:HOST:PORT`` / ``udp:HOST:PORT`` (PORT 0 picks a free port)."""
    parts = text.split(":")
    if len(parts) != 3 or parts[0] not in ("tcp", "udp"):
        raise EndpointError(f"'{text}' is not KIND:HOST:PORT; write e.g. tcp:127.0.0.1:5760 "
                            "or udp:127.0.0.1:14550")
    kind, host, port_text = parts
    try:
        port = int(port_text)
    except ValueError:
        raise EndpointError(f"'{text}': port '{port_text}' is not a number") from None
    if not 0 <= port <= 65535:
        raise EndpointError(f"'{text}': port {port} is outside 0..65535")
    if not host:
        raise EndpointError(f"'{text}': empty host; use 127.0.0.1 for loopback")
    return Endpoint(kind, host, port)


@dataclass(frozen=True, slots=True)
class LinkEvent:
    """``kind`` is "open", "data" or "close"; ``data`` is set for "data"."""

    kind: str
    link: int
    data: bytes = b""


class Link:
    """One client: a codec plus a way to send bytes to it."""

    def __init__(self, link_id: int, name: str) -> None:
        self.id = link_id
        self.name = name
        self.codec = MavCodec()
        self.closed = False
        self.bytes_out = 0
        self.bytes_dropped = 0

    def send(self, data: bytes) -> None:
        raise NotImplementedError

    def close(self) -> None:
        self.closed = True


class TcpLink(Link):
    def __init__(self, link_id: int, sock: socket.socket, peer: str,
                 hub: LinkHub) -> None:
        super().__init__(link_id, f"tcp:{peer}")
        self.sock = sock
        self.hub = hub
        self.outbuf = bytearray()

    def send(self, data: bytes) -> None:
        if self.closed:
            return
        if self.outbuf:
            if len(self.outbuf) + len(data) > MAX_OUTPUT_BUFFER_BYTES:
                self.bytes_dropped += len(data)
                return
            self.outbuf += data
            return
        try:
            sent = self.sock.send(data)
        except (BlockingIOError, InterruptedError):
            sent = 0
        except OSError:
            self.hub._drop(self)
            return
        self.bytes_out += sent
        if sent < len(data):
            self.outbuf += data[sent:]
            self.hub._want_write(self, True)

    def flush(self) -> None:
        if not self.outbuf or self.closed:
            return
        try:
            sent = self.sock.send(self.outbuf)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            self.hub._drop(self)
            return
        self.bytes_out += sent
        del self.outbuf[:sent]
        if not self.outbuf:
            self.hub._want_write(self, False)

    def close(self) -> None:
        if not self.closed:
            super().close()
            with contextlib.suppress(OSError):
                self.sock.close()


class UdpPeerLink(Link):
    """A sender heard by a UDP listener; replies go back to its address."""

    def __init__(self, link_id: int, sock: socket.socket, addr: tuple[str, int]) -> None:
        super().__init__(link_id, f"udp:{addr[0]}:{addr[1]}")
        self.sock = sock
        self.addr = addr

    def send(self, data: bytes) -> None:
        if self.closed:
            return
        try:
            self.sock.sendto(data, self.addr)
            self.bytes_out += len(data)
        except (BlockingIOError, InterruptedError):
            self.bytes_dropped += len(data)
        except OSError:
            self.bytes_dropped += len(data)  # e.g. ICMP port unreachable: the peer may return


class UdpOutLink(Link):
    """A fixed destination (``--out``); whatever comes back on its socket is input."""

    def __init__(self, link_id: int, sock: socket.socket, endpoint: Endpoint) -> None:
        super().__init__(link_id, f"out:{endpoint}")
        self.sock = sock
        self.addr = (endpoint.host, endpoint.port)

    def send(self, data: bytes) -> None:
        try:
            self.sock.sendto(data, self.addr)
            self.bytes_out += len(data)
        except OSError:
            self.bytes_dropped += len(data)

    def close(self) -> None:
        super().close()
        with contextlib.suppress(OSError):
            self.sock.close()


class LinkHub:
    """All listeners and links, multiplexed with one selector."""

    def __init__(self, listens: Iterable[Endpoint], outs: Iterable[Endpoint] = ()) -> None:
        self._listen_eps = list(listens)
        self._out_eps = list(outs)
        self._sel = selectors.DefaultSelector()
        self.links: dict[int, Link] = {}
        self._next_id = 0
        self._servers: list[socket.socket] = []
        self._udp_listeners: dict[socket.socket, dict[tuple[str, int], UdpPeerLink]] = {}
        self._pending: list[LinkEvent] = []
        self.bound: list[Endpoint] = []
        self.out_endpoints: list[Endpoint] = []

    def _new_id(self) -> int:
        self._next_id += 1
        return self._next_id

    def open(self) -> None:
        """Bind every listener and create the outputs (raises OSError if a port is taken)."""
        for ep in self._listen_eps:
            family = socket.AF_INET6 if ":" in ep.host else socket.AF_INET
            if ep.kind == "tcp":
                sock = socket.socket(family, socket.SOCK_STREAM)
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                sock.bind((ep.host, ep.port))
                sock.listen(8)
                sock.setblocking(False)
                self._servers.append(sock)
                self._sel.register(sock, selectors.EVENT_READ, ("accept", None))
            else:
                sock = socket.socket(family, socket.SOCK_DGRAM)
                sock.bind((ep.host, ep.port))
                sock.setblocking(False)
                self._udp_listeners[sock] = {}
                self._sel.register(sock, selectors.EVENT_READ, ("udp", None))
            self.bound.append(Endpoint(ep.kind, ep.host, sock.getsockname()[1]))
        for ep in self._out_eps:
            family = socket.AF_INET6 if ":" in ep.host else socket.AF_INET
            sock = socket.socket(family, socket.SOCK_DGRAM)
            loopback = ep.host in ("127.0.0.1", "localhost", "::1") or ep.host.startswith("127.")
            sock.bind(("127.0.0.1" if loopback and family == socket.AF_INET else
                       ("::1" if loopback else ""), 0))
            sock.setblocking(False)
            link = UdpOutLink(self._new_id(), sock, ep)
            self.links[link.id] = link
            self._sel.register(sock, selectors.EVENT_READ, ("out", link))
            self._pending.append(LinkEvent("open", link.id))
            self.out_endpoints.append(ep)

    def poll(self, timeout_s: float) -> list[LinkEvent]:
        """Wait up to ``timeout_s`` for input; return what arrived (never blocks if 0)."""
        events, self._pending = self._pending, []
        try:
            ready = self._sel.select(max(timeout_s, 0.0))
        except InterruptedError:
            ready = []
        for key, mask in ready:
            what, obj = key.data
            if what == "accept":
                self._accept(key.fileobj)  # type: ignore[arg-type]
            elif what == "tcp":
                link: TcpLink = obj
                if mask & selectors.EVENT_WRITE:
                    link.flush()
                if mask & selectors.EVENT_READ and not link.closed:
                    self._read_tcp(link, events)
            elif what == "udp":
                self._read_udp(key.fileobj, events)  # type: ignore[arg-type]
            elif what == "out":
                self._read_out(obj, events)
        events.extend(self._pending)
        self._pending = []
        return events

    def _accept(self, server: socket.socket) -> None:
        while True:
            try:
                conn, addr = server.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            conn.setblocking(False)
            with contextlib.suppress(OSError):
                conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            link = TcpLink(self._new_id(), conn, f"{addr[0]}:{addr[1]}", self)
            self.links[link.id] = link
            self._sel.register(conn, selectors.EVENT_READ, ("tcp", link))
            self._pending.append(LinkEvent("open", link.id))

    def _read_tcp(self, link: TcpLink, events: list[LinkEvent]) -> None:
        try:
            data = link.sock.recv(RECV_BYTES)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            data = b""
        if data:
            events.append(LinkEvent("data", link.id, data))
        else:
            self._drop(link)

    def _read_udp(self, sock: socket.socket, events: list[LinkEvent]) -> None:
        peers = self._udp_listeners[sock]
        for _ in range(64):
            try:
                data, addr = sock.recvfrom(RECV_BYTES)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            addr = (addr[0], addr[1])
            link = peers.get(addr)
            if link is None:
                if len(peers) >= MAX_UDP_PEERS:
                    continue
                link = UdpPeerLink(self._new_id(), sock, addr)
                peers[addr] = link
                self.links[link.id] = link
                events.append(LinkEvent("open", link.id))
            events.append(LinkEvent("data", link.id, data))

    def _read_out(self, link: UdpOutLink, events: list[LinkEvent]) -> None:
        for _ in range(64):
            try:
                data, _addr = link.sock.recvfrom(RECV_BYTES)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return  # e.g. connection refused: nobody listens at the --out address yet
            events.append(LinkEvent("data", link.id, data))

    def _want_write(self, link: TcpLink, on: bool) -> None:
        if link.closed:
            return
        mask = selectors.EVENT_READ | (selectors.EVENT_WRITE if on else 0)
        with contextlib.suppress(KeyError, ValueError, OSError):
            self._sel.modify(link.sock, mask, ("tcp", link))

    def _drop(self, link: Link) -> None:
        if link.closed:
            return
        if isinstance(link, TcpLink):
            with contextlib.suppress(KeyError, ValueError, OSError):
                self._sel.unregister(link.sock)
        link.close()
        self.links.pop(link.id, None)
        self._pending.append(LinkEvent("close", link.id))

    def send(self, link_id: int, data: bytes) -> None:
        link = self.links.get(link_id)
        if link is not None:
            link.send(data)

    def flush(self, timeout_s: float = 1.0) -> None:
        """Try to drain TCP backlogs (used at shutdown)."""
        pending = [lk for lk in self.links.values() if isinstance(lk, TcpLink) and lk.outbuf]
        if not pending:
            return
        sel = selectors.DefaultSelector()
        for lk in pending:
            sel.register(lk.sock, selectors.EVENT_WRITE, lk)
        try:
            remaining = [lk for lk in pending if lk.outbuf]
            while remaining:
                ready = sel.select(timeout_s)
                if not ready:
                    break
                for key, _ in ready:
                    lk = key.data
                    lk.flush()
                    if not lk.outbuf or lk.closed:
                        sel.unregister(key.fileobj)
                remaining = [lk for lk in pending if lk.outbuf and not lk.closed]
        finally:
            sel.close()

    def close(self) -> None:
        for link in list(self.links.values()):
            if isinstance(link, TcpLink | UdpOutLink):
                with contextlib.suppress(KeyError, ValueError, OSError):
                    self._sel.unregister(link.sock)
            link.close()
        self.links.clear()
        for sock in [*self._servers, *self._udp_listeners]:
            with contextlib.suppress(KeyError, ValueError, OSError):
                self._sel.unregister(sock)
            sock.close()
        self._servers.clear()
        self._udp_listeners.clear()
        self._sel.close()

