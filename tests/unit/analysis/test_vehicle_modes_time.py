"""Vehicle identity, firmware, mode names per vehicle type, armed spans, link gaps, vehicle time."""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis.heartbeats import (
    LogEdges,
    armed_spans,
    link_gaps,
    mode_name,
    mode_spans,
)
from papf_companion.analysis.timebase import ClockStep, build_timebase
from papf_companion.analysis.vehicle import decode_sw_version, firmware, identify_vehicle


def _hb(sysid: int, compid: int, mav_type: int, autopilot: int = 3, custom_mode: int = 0,
        base_mode: int = 1, t: float = 0.0, index: int = 0):
    msg = mavlink.MAVLink_heartbeat_message(mav_type, autopilot, base_mode, custom_mode, 4, 3)
    msg._header = mavlink.MAVLink_header(0, 0, 0, 9, 0, sysid, compid)
    msg._timestamp = t
    msg._index = index
    return msg


def test_the_vehicle_is_the_autopilot_not_the_gcs_or_companion() -> None:
    hbs = ([_hb(255, 190, mavlink.MAV_TYPE_GCS, 8)] * 50
           + [_hb(1, 191, mavlink.MAV_TYPE_ONBOARD_CONTROLLER, 8)] * 30
           + [_hb(1, 100, mavlink.MAV_TYPE_CAMERA, 8)] * 30
           + [_hb(1, 1, mavlink.MAV_TYPE_SURFACE_BOAT)] * 10
           + [_hb(1, 1, mavlink.MAV_TYPE_GROUND_ROVER)] * 2)
    v = identify_vehicle(hbs)
    assert v is not None
    assert (v.system, v.component, v.mav_type, v.heartbeats) == (1, 1, 11, 12)
    assert v.types_seen == (10, 11)


def test_no_vehicle_without_an_autopilot_heartbeat() -> None:
    assert identify_vehicle([_hb(255, 190, mavlink.MAV_TYPE_GCS, 8)]) is None
    assert identify_vehicle([]) is None


@pytest.mark.parametrize(("raw", "expected"), [
    (0x04070000, ("4.7.0", "dev")),
    (0x040100FF, ("4.1.0", "official")),
    (0x04010180, ("4.1.1", "beta")),
    (0x030602C0, ("3.6.2", "rc")),
])
def test_sw_version_bytes(raw: int, expected: tuple[str, str]) -> None:
    assert decode_sw_version(raw) == expected


def _text(text: str, sysid: int = 1):
    msg = mavlink.MAVLink_statustext_message(6, text.encode())
    msg._header = mavlink.MAVLink_header(253, 0, 0, 0, 0, sysid, 1)
    return msg


def test_firmware_from_the_banner_when_there_is_no_autopilot_version() -> None:
    v = identify_vehicle([_hb(1, 1, mavlink.MAV_TYPE_SURFACE_BOAT)])
    texts = [_text("AT-0001: ArduRover V9.9.9 not the vehicle", 250),
             _text("ArduRover V4.7.0-dev (90700977)")]
    fw = firmware([], texts, v)
    assert fw == {"name": "ArduRover", "name_source": "STATUSTEXT", "version": "4.7.0",
                  "release": "dev", "git_hash": "90700977",
                  "banner": "ArduRover V4.7.0-dev (90700977)", "source": "STATUSTEXT"}
    sub = firmware([], [_text("ArduSub V4.1.1 BETA5 (66c674c1)")], v)
    assert sub is not None and (sub["version"], sub["release"]) == ("4.1.1", "beta5")
    assert firmware([], [_text("PreArm: Need 3D Fix")], v) is None


def _version(sw: int, sysid: int = 1):
    msg = mavlink.MAVLink_autopilot_version_message(0, sw, 0, 0, 0, [0x39, 0x30, 0x37, 0] * 2,
                                                    [0] * 8, [0] * 8, 0, 0, 0)
    msg._header = mavlink.MAVLink_header(148, 0, 0, 0, 0, sysid, 1)
    return msg


@pytest.mark.parametrize(("mav_type", "name"), [
    (mavlink.MAV_TYPE_SURFACE_BOAT, "ArduRover"), (mavlink.MAV_TYPE_GROUND_ROVER, "ArduRover"),
    (mavlink.MAV_TYPE_HEXAROTOR, "ArduCopter"), (mavlink.MAV_TYPE_FIXED_WING, "ArduPlane"),
    (mavlink.MAV_TYPE_SUBMARINE, "ArduSub"), (mavlink.MAV_TYPE_GENERIC, None),
])
def test_firmware_name_from_the_vehicle_type_without_a_banner(mav_type: int,
                                                              name: str | None) -> None:
    v = identify_vehicle([_hb(1, 1, mav_type)])
    fw = firmware([_version(0x04070000)], [], v)
    assert fw is not None and (fw["name"], fw["version"], fw["release"]) == (name, "4.7.0", "dev")
    assert fw["name_source"] == ("vehicle type" if name else None)
    px4 = identify_vehicle([_hb(1, 1, mav_type, autopilot=mavlink.MAV_AUTOPILOT_PX4)])
    assert firmware([_version(0x04070000)], [], px4)["name"] is None  # not ArduPilot's names


@pytest.mark.parametrize(("mav_type", "custom_mode", "name"), [
    (mavlink.MAV_TYPE_SURFACE_BOAT, 15, "GUIDED"),
    (mavlink.MAV_TYPE_GROUND_ROVER, 4, "HOLD"),
    (mavlink.MAV_TYPE_QUADROTOR, 15, "AUTOTUNE"),
    (mavlink.MAV_TYPE_QUADROTOR, 5, "LOITER"),
    (mavlink.MAV_TYPE_FIXED_WING, 15, "GUIDED"),
    (mavlink.MAV_TYPE_FIXED_WING, 10, "AUTO"),
    (mavlink.MAV_TYPE_SUBMARINE, 19, "MANUAL"),
    (mavlink.MAV_TYPE_SUBMARINE, 2, "ALT_HOLD"),
])
def test_mode_names_depend_on_the_vehicle_type(mav_type: int, custom_mode: int, name: str) -> None:
    assert mode_name(_hb(1, 1, mav_type, custom_mode=custom_mode)) == name


def test_mode_and_armed_spans() -> None:
    armed = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    plan = [(0, 4, 1), (1, 4, armed), (2, 15, armed), (3, 15, armed), (4, 15, 1), (5, 4, 1)]
    hbs = [_hb(1, 1, 11, custom_mode=m, base_mode=b) for _, m, b in plan]
    t = np.array([p[0] for p in plan], dtype=float) * 10.0
    modes = mode_spans(hbs, t)
    assert [(s.label, s.start_t_s, s.end_t_s) for s in modes] == [
        ("HOLD", 0.0, 20.0), ("GUIDED", 20.0, 50.0), ("HOLD", 50.0, 50.0)]
    spans = armed_spans(hbs, t)
    assert [(s.start_t_s, s.end_t_s, s.duration_s) for s in spans] == [(10.0, 40.0, 30.0)]


def test_link_gaps_beyond_the_usual_interval() -> None:
    wall = [0.0, 1.0, 2.02, 2.98, 4.0, 7.5, 8.5, 9.5]  # 1 Hz with jitter, one 3.5 s silence
    hbs = [_hb(1, 1, 11, t=w, index=i) for i, w in enumerate(wall)]
    link = link_gaps(hbs, np.array(wall) * 2.0, threshold_s=1.0)
    assert link.heartbeat_interval_s == pytest.approx(1.0, abs=0.03)
    assert [(g.start_wall_s, g.wall_s, g.vehicle_s, g.where) for g in link.gaps] == [
        (4.0, 3.5, 7.0, "between")]
    fast = [i * 0.1 for i in range(20)] + [3.2 + i * 0.1 for i in range(5)]  # 10 Hz, 1.3 s hole
    link = link_gaps([_hb(1, 1, 11, t=w, index=i) for i, w in enumerate(fast)], np.array(fast))
    assert len(link.gaps) == 1 and link.gaps[0].wall_s == pytest.approx(1.3)


def test_link_gaps_at_the_edges_of_the_log() -> None:
    # The log runs from wall 0 to 100 s; the vehicle is heard from 10 s to 40 s only.
    wall = [10.0 + i for i in range(31)]
    hbs = [_hb(1, 1, 11, t=w, index=5 + i) for i, w in enumerate(wall)]
    edges = LogEdges(0.0, 100.0, 0, 200, 0.0)
    link = link_gaps(hbs, np.array(wall), 1.0, edges)
    assert [(g.where, g.start_wall_s, g.wall_s, g.vehicle_s) for g in link.gaps] == [
        ("start", 0.0, 10.0, None), ("end", 40.0, 60.0, None)]
    # Heard to the last record: no gap at either edge.
    assert link_gaps(hbs, np.array(wall), 1.0, LogEdges(9.5, 40.2, 0, 40, 0.0)).gaps == []


def test_a_wall_clock_step_is_no_link_gap() -> None:
    # 1 Hz heartbeats; the ground station's clock steps +3600 s between the 5th and 6th.
    wall = [float(i) if i < 5 else i + 3600.0 for i in range(10)]
    hbs = [_hb(1, 1, 11, t=w, index=10 * i) for i, w in enumerate(wall)]
    step = ClockStep(prev_index=41, index=49, start_wall_s=4.5, wall_s=3600.5, vehicle_s=0.5,
                     excess_wall_s=3600.0)
    link = link_gaps(hbs, np.arange(10.0), 1.0, None, [step])
    assert link.gaps == [] and link.clock_steps == 1
    # A real silence with the step inside it is still a gap, less the step.
    wall[5:] = [w + 5.0 for w in wall[5:]]
    link = link_gaps([_hb(1, 1, 11, t=w, index=10 * i) for i, w in enumerate(wall)],
                     np.arange(10.0), 1.0, None, [step])
    [gap] = link.gaps
    assert gap.wall_s == pytest.approx(6.0) and gap.clock_step_s == pytest.approx(3600.0)


def _timed(boot_ms: int, wall: float, index: int):
    msg = mavlink.MAVLink_system_time_message(0, boot_ms)
    msg._timestamp, msg._index = wall, index
    return msg


def test_vehicle_time_by_log_position_and_across_a_reboot() -> None:
    # Vehicle at 10x the wall clock; reboot after index 40 (boot time back to 1 s).
    timed = [_timed(5000 + 1000 * i, 100.0 + 0.1 * i, 2 * i) for i in range(21)]
    timed += [_timed(1000 + 1000 * i, 104.0 + 0.1 * i, 50 + 2 * i) for i in range(11)]
    tb = build_timebase(timed, [])
    assert tb.vehicle_clock and tb.reboots == 1
    assert tb.vehicle_per_wall == pytest.approx(10.0)
    t = tb.at_index(np.array([0.0, 1.0, 40.0, 50.0, 70.0]))
    assert t[0] == pytest.approx(5.0)
    assert t[1] == pytest.approx(5.5)  # an untimed message between two timed ones
    assert t[2] == pytest.approx(25.0)
    # 2 s of wall time from the last message before the reboot to the first after it, at 10x
    assert t[3] == pytest.approx(25.0 + 20.0)
    assert t[4] == pytest.approx(45.0 + 10.0)


def test_wall_clock_when_nothing_carries_boot_time() -> None:
    msgs = [_hb(1, 1, 11, t=1000.0 + w, index=i) for i, w in enumerate([0.0, 1.0, 0.5, 3.0])]
    tb = build_timebase([], msgs)
    assert not tb.vehicle_clock
    assert list(tb.at(msgs)) == [0.0, 1.0, 1.0, 3.0]  # never backwards
