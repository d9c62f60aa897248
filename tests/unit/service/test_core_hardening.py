"""The guidance core's hardening wiring, alone: an outage's HOLD withdrawn once its cause has
cleared, an autopilot restart told apart from an operator, bad-data totals, an override."""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from unit.service.test_guidance_core import Driver, attitude, heartbeat, position

from papf_companion.service.core import VehicleTime

HOLD = mavlink.ROVER_MODE_HOLD


def blackout(d: Driver, until_s: float, newest_s: float) -> None:
    """Nothing arrives: only the timers run (every 0.1 s of vehicle time)."""
    while d.t_s < until_s:
        d.t_s = round(d.t_s + 0.1, 3)
        d.outputs.append(d.core.tick(VehicleTime(d.t_s, newest_s)))


def resume(d: Driver, n: int, north0_m: float) -> None:
    t0 = d.t_s
    for i in range(n):
        d.t_s = round(t0 + 0.2 * (i + 1), 3)
        d.give(heartbeat())
        d.give(attitude(d.t_s))
        d.give(position(d.t_s, north0_m + 0.4 * i))
        d.outputs.append(d.core.tick(d.time()))


def _after(d: Driver, start: int) -> list[Any]:
    return [m for o in d.outputs[start:] for m in o.messages
            if m.get_type() == "COMMAND_LONG" and m.command == mavlink.MAV_CMD_DO_SET_MODE
            and int(m.param2) == HOLD]


def test_a_hold_asked_for_in_an_outage_is_withdrawn_once_the_cause_clears(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    assert d.core.status.engaged
    last = d.t_s
    blackout(d, last + 4.5, last)  # past the link timeout (3 s): the link is lost
    assert d.mode_requests(HOLD), "no HOLD asked for in the outage"
    assert [e for e in d.logs("link") if e.get("state") == "lost"]
    mark = len(d.outputs)
    resume(d, 15, 4.0)
    assert not _after(d, mark), "the HOLD was delivered after the outage"
    withdrawn = [e for e in d.logs("request") if e.get("state") == "withdrawn"]
    assert withdrawn and withdrawn[0]["mode"] == "HOLD", d.logs("request")
    assert d.core.status.engaged, "guidance did not resume"
    assert mavlink.MAV_CMD_DO_SET_MODE not in d.core.link.pending_commands


def test_a_short_outage_s_hold_is_withdrawn_before_its_resend(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    last = d.t_s
    blackout(d, last + 2.3, last)  # stale position (HOLD), link not yet lost
    assert d.mode_requests(HOLD)
    assert not [e for e in d.logs("link") if e.get("state") == "lost"]
    mark = len(d.outputs)
    resume(d, 15, 4.0)
    assert not _after(d, mark)
    assert [e for e in d.logs("request") if e.get("state") == "withdrawn"]
    assert d.core.status.engaged


def test_a_hold_still_needed_after_the_outage_is_asked_for_again(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    last = d.t_s
    blackout(d, last + 4.5, last)
    mark = len(d.outputs)
    for _ in range(10):  # heartbeats return, positions do not: the cause remains
        d.t_s = round(d.t_s + 0.2, 3)
        d.give(heartbeat())
        d.outputs.append(d.core.tick(d.time()))
    assert _after(d, mark), "the HOLD still needed was not asked for again"
    assert not [e for e in d.logs("request") if e.get("state") == "withdrawn"]


def test_a_hold_the_vehicle_acknowledged_stands(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    last = d.t_s
    blackout(d, last + 2.3, last)
    assert d.mode_requests(HOLD)
    ack = mavlink.MAVLink_command_ack_message(mavlink.MAV_CMD_DO_SET_MODE,
                                              mavlink.MAV_RESULT_ACCEPTED)
    ack.pack(mavlink.MAVLink(None, 1, 1))
    d.give(ack)
    resume(d, 5, 4.0)
    assert not [e for e in d.logs("request") if e.get("state") == "withdrawn"]
