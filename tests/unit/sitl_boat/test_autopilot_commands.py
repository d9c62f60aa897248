"""Every COMMAND_LONG / COMMAND_INT gets exactly one COMMAND_ACK (the harness asserts it)."""

from __future__ import annotations

import pytest

from sitl_boat.autopilot import Mode

ACCEPTED, DENIED, UNSUPPORTED, FAILED = 0, 2, 3, 4


@pytest.mark.parametrize("use_int", [False, True])
def test_unsupported_commands_are_acked_unsupported(harness, use_int: bool) -> None:
    h = harness.boot()
    for command in (115, 213, 183, 206, 246, 31000, 0, 65535):
        assert h.command(command, 0, 0, use_int=use_int) == UNSUPPORTED, command


@pytest.mark.parametrize("use_int", [False, True])
def test_supported_commands_ack(harness, use_int: bool) -> None:
    h = harness.boot()
    assert h.command(176, 1, 15, use_int=use_int) == ACCEPTED
    assert h.command(178, 1, 1.5, use_int=use_int) == ACCEPTED
    assert h.command(178, 2, 1.5, use_int=use_int) == DENIED  # climb speed
    assert h.command(194, 0, use_int=use_int) == ACCEPTED
    assert h.command(410, use_int=use_int) == ACCEPTED
    assert h.command(512, 242, use_int=use_int) == ACCEPTED
    assert h.command(512, 148, use_int=use_int) == ACCEPTED
    assert h.command(512, 12345, use_int=use_int) == FAILED
    assert h.command(511, 33, 100000, use_int=use_int) == ACCEPTED
    assert h.command(511, 12345, 100000, use_int=use_int) == DENIED
    assert h.command(510, 33, use_int=use_int) == ACCEPTED
    assert h.command(520, use_int=use_int) == ACCEPTED
    assert h.command(300, 0, 0, use_int=use_int) == FAILED  # no mission
    assert h.command(300, 1, 0, use_int=use_int) == DENIED
    assert h.command(20, use_int=use_int) == ACCEPTED
    assert h.ap.mode == Mode.RTL
    assert h.command(224, 5, use_int=use_int) == FAILED  # no such mission item


def test_request_message_replies_follow_the_ack(harness) -> None:
    h = harness.boot()
    h.clear()
    assert h.command(512, 242) == ACCEPTED
    assert [m.get_type() for _, m in h.out] == ["COMMAND_ACK", "HOME_POSITION"]
    home = h.msgs("HOME_POSITION")[0]
    assert home.latitude == round(h.ap.home.lat_deg * 1e7)
    h.clear()
    assert h.command(512, 148) == ACCEPTED
    version = h.msgs("AUTOPILOT_VERSION")[0]
    assert version.flight_sw_version >> 24 == 4
    assert version.capabilities & 8  # COMMAND_INT
    h.clear()
    assert h.command(510, 30) == ACCEPTED
    assert h.msgs("MESSAGE_INTERVAL")[0].interval_us == 1_000_000


def test_home_position_unavailable_before_position(harness) -> None:
    h = harness
    h.run(0.2)
    assert h.command(410) == FAILED


def test_do_reposition_command_int(harness) -> None:
    h = harness.ready_guided()
    lat, lon = h.scenario.frame.lat_lon(20.0, 0.0)
    assert h.command(192, -1, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), 0,
                     use_int=True) == ACCEPTED
    assert h.ap.nav.submode == "wp"
    assert h.ap.nav.dest[0] == pytest.approx(20.0, abs=0.01)
    assert h.set_mode(Mode.HOLD) == ACCEPTED
    assert h.command(192, -1, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), 0,
                     use_int=True) == DENIED
    assert h.command(192, -1, 1, 0, 0, round(lat * 1e7), round(lon * 1e7), 0,
                     use_int=True) == ACCEPTED
    assert h.ap.mode == Mode.GUIDED


def test_commands_for_another_system_are_ignored(harness) -> None:
    h = harness.boot()
    h.clear()
    h.send(h.gcs.command_long_encode(7, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0))
    h.send(h.gcs.command_long_encode(1, 55, 400, 0, 1, 0, 0, 0, 0, 0, 0))
    assert h.out == []
    assert h.ap.counters.not_for_us == 2
    assert not h.ap.armed


def test_ack_goes_to_the_link_it_came_from(harness) -> None:
    h = harness.boot()
    h.ap.add_link(2)
    h.clear()
    h.send(h.gcs.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0), link=2)
    acks = [(link, m) for link, m in h.out if m.get_type() == "COMMAND_ACK"]
    assert [link for link, _ in acks] == [2]
