"""LinkHub over real loopback sockets: several TCP clients, UDP listen, UDP out, disconnects."""

from __future__ import annotations

import socket
import time

import pytest

from sitl_boat.link import Endpoint, EndpointError, LinkHub, parse_endpoint


def _pump(hub: LinkHub, until, timeout_s: float = 2.0) -> list:
    events = []
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        events.extend(hub.poll(0.02))
        if until(events):
            return events
    raise AssertionError(f"timed out; events so far: {events}")


@pytest.fixture
def hub():
    h = LinkHub([Endpoint("tcp", "127.0.0.1", 0), Endpoint("udp", "127.0.0.1", 0)])
    h.open()
    yield h
    h.close()


def test_parse_endpoint() -> None:
    assert parse_endpoint("tcp:127.0.0.1:5760") == Endpoint("tcp", "127.0.0.1", 5760)
    for bad in ("tcp:127.0.0.1", "serial:/dev/x:1", "udp:127.0.0.1:x", "tcp::5", "udp:h:70000"):
        with pytest.raises(EndpointError):
            parse_endpoint(bad)


def test_two_tcp_clients_are_separate_links_and_disconnect_cleanly(hub) -> None:
    port = hub.bound[0].port
    a = socket.create_connection(("127.0.0.1", port))
    b = socket.create_connection(("127.0.0.1", port))
    events = _pump(hub, lambda ev: sum(e.kind == "open" for e in ev) == 2)
    ids = [e.link for e in events if e.kind == "open"]
    assert len(set(ids)) == 2
    a.sendall(b"hello")
    events = _pump(hub, lambda ev: any(e.kind == "data" for e in ev))
    data_event = next(e for e in events if e.kind == "data")
    assert data_event.data == b"hello"
    for link_id in ids:
        hub.send(link_id, b"x" * 10)
    assert b.recv(10) == b"x" * 10
    a.close()
    events = _pump(hub, lambda ev: any(e.kind == "close" for e in ev))
    closed = [e.link for e in events if e.kind == "close"]
    assert closed == [data_event.link]
    assert len(hub.links) == 1
    hub.send(closed[0], b"ignored")  # sending to a gone link is harmless
    b.close()


def test_udp_listener_answers_each_sender(hub) -> None:
    port = hub.bound[1].port
    s1 = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s2 = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s1.bind(("127.0.0.1", 0))
    s2.bind(("127.0.0.1", 0))
    s1.sendto(b"one", ("127.0.0.1", port))
    s2.sendto(b"two", ("127.0.0.1", port))
    events = _pump(hub, lambda ev: sum(e.kind == "data" for e in ev) == 2)
    by_data = {e.data: e.link for e in events if e.kind == "data"}
    hub.send(by_data[b"two"], b"reply")
    s2.settimeout(2)
    assert s2.recv(100) == b"reply"
    s1.close()
    s2.close()


def test_udp_out_sends_to_a_fixed_address_and_hears_replies() -> None:
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(2)
    hub = LinkHub([], [Endpoint("udp", "127.0.0.1", rx.getsockname()[1])])
    hub.open()
    try:
        events = hub.poll(0)
        (opened,) = [e.link for e in events if e.kind == "open"]
        hub.send(opened, b"telemetry")
        data, addr = rx.recvfrom(100)
        assert data == b"telemetry"
        assert addr[0] == "127.0.0.1"
        rx.sendto(b"command", addr)
        events = _pump(hub, lambda ev: any(e.kind == "data" for e in ev))
        assert [e.data for e in events if e.kind == "data"] == [b"command"]
    finally:
        hub.close()
        rx.close()


def test_a_client_that_does_not_read_only_fills_its_backlog(hub) -> None:
    port = hub.bound[0].port
    c = socket.create_connection(("127.0.0.1", port))
    c.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    events = _pump(hub, lambda ev: any(e.kind == "open" for e in ev))
    link_id = next(e.link for e in events if e.kind == "open")
    chunk = b"y" * 65536
    for _ in range(200):
        hub.send(link_id, chunk)
        hub.poll(0)
    link = hub.links[link_id]
    assert link.bytes_dropped > 0
    c.close()
