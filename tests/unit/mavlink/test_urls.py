"""Connection URLs: the MAVProxy/pymavlink forms, canonical text, clear errors."""

from __future__ import annotations

import pytest

from papf_companion.mavlink.urls import Endpoint, parse_url


@pytest.mark.parametrize(("text", "expected"), [
    ("tcp:127.0.0.1:5760", Endpoint("tcp", host="127.0.0.1", port=5760)),
    ("udpin:0.0.0.0:14550", Endpoint("udpin", host="0.0.0.0", port=14550)),
    ("udp:127.0.0.1:14550", Endpoint("udpin", host="127.0.0.1", port=14550)),
    ("udpout:192.168.2.1:14555", Endpoint("udpout", host="192.168.2.1", port=14555)),
    ("tcp:[::1]:5762", Endpoint("tcp", host="::1", port=5762)),
    ("/dev/ttyUSB0:57600", Endpoint("serial", device="/dev/ttyUSB0", baud=57600)),
    ("/dev/ttyUSB0", Endpoint("serial", device="/dev/ttyUSB0", baud=57600)),
    ("/dev/ttyAMA0,921600", Endpoint("serial", device="/dev/ttyAMA0", baud=921600)),
    ("serial:/dev/ttyACM0:115200", Endpoint("serial", device="/dev/ttyACM0", baud=115200)),
    ("COM3:57600", Endpoint("serial", device="COM3", baud=57600)),
    ("/dev/serial/by-path/pci-0000:00:14.0-usb-0:1:1.0-port0:115200",
     Endpoint("serial", device="/dev/serial/by-path/pci-0000:00:14.0-usb-0:1:1.0-port0",
              baud=115200)),
])
def test_accepted_forms_and_canonical_round_trip(text: str, expected: Endpoint) -> None:
    endpoint = parse_url(text)
    assert endpoint == expected
    assert parse_url(str(endpoint)) == endpoint


def test_canonical_text() -> None:
    assert str(parse_url("udp:127.0.0.1:14550")) == "udpin:127.0.0.1:14550"
    assert str(parse_url("/dev/ttyUSB0")) == "/dev/ttyUSB0:57600"
    assert str(parse_url("tcp:[::1]:5760")) == "tcp:[::1]:5760"


@pytest.mark.parametrize(("text", "problem"), [
    ("tcp:127.0.0.1", "missing ':PORT'"),
    ("tcp::5760", "missing host"),
    ("tcp:localhost:70000", "port 70000 is outside 1..65535"),
    ("udpout:localhost:0", "port 0 is outside 1..65535"),
    ("tcp:localhost:57x0", "port '57x0' is not a whole number"),
    ("tcp:::1:5760", "IPv6 address in brackets"),
    ("ftp:host:21", "unknown kind 'ftp'"),
    ("", "empty"),
    ("/dev/ttyUSB0:0", "baud 0 is outside"),
    ("COM3:fast", "baud 'fast' is not a whole number"),
    ("serial:ttyUSB0", "neither a /dev path nor COMn"),
])
def test_bad_urls_name_the_url_the_problem_and_the_forms(text: str, problem: str) -> None:
    with pytest.raises(ValueError) as info:
        parse_url(text)
    message = str(info.value)
    assert f"'{text}'" in message
    assert problem in message
    assert "tcp:HOST:PORT" in message and "/dev/DEVICE[:BAUD]" in message


def test_udpin_may_bind_any_free_port() -> None:
    assert parse_url("udpin:127.0.0.1:0").port == 0
