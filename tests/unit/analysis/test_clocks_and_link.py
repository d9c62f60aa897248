"""The vehicle's clock and the tlog's wall clock checked against each other, end to end.

Each log is built here: 40 s of a boat at 10 samples per second (ATTITUDE and
GLOBAL_POSITION_INT each sample, a heartbeat every tenth), with one clock broken.
"""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from unit.analysis.logbuild import T0_US, boat_log

from papf_companion.analysis.report import human_summary
from papf_companion.analysis.summary import WANTED_TYPES, analyze
from papf_companion.analysis.timebase import build_timebase
from papf_companion.analysis.tlog import scan_tlog_bytes

T0_S = T0_US * 1e-6
LOG_S = 39.9  # first to last sample, on both clocks when neither is broken


def _summary(data: bytes) -> dict:
    return analyze(scan_tlog_bytes(data, WANTED_TYPES), file_name="x.tlog").summary


def _kinds(s: dict) -> dict[str, int | None]:
    return {p["kind"]: p["count"] for p in s["problems"]}


def _timed(boot_ms: list[float], wall_s: list[float]):
    out = []
    for i, (b, w) in enumerate(zip(boot_ms, wall_s, strict=True)):
        msg = mavlink.MAVLink_system_time_message(0, int(b))
        msg._timestamp, msg._index = w, i
        out.append(msg)
    return out


def test_a_clean_log_has_no_clock_problems() -> None:
    s = _summary(boat_log())
    assert s["log"]["duration_s"] == pytest.approx(LOG_S)
    assert s["log"]["vehicle_per_wall"] == pytest.approx(1.0, abs=0.01)
    # to the last heartbeat, placed between the timed samples around it in the log
    assert s["armed"]["total_s"] == pytest.approx(LOG_S - 0.95)
    assert s["link"]["gaps"] == []
    assert not {"vehicle_clock_outliers", "vehicle_clock_jumps", "wall_clock_steps",
                "vehicle_reboots"} & set(_kinds(s))


@pytest.mark.parametrize("at", [0, 1, 150, 398, 399])
def test_one_corrupt_time_boot_ms_is_dropped(at: int) -> None:
    # One ATTITUDE (and its position) saying 4e9 ms (46 days) in a 40 s log.
    spike = boat_log(boot_ms=lambda i: 4_000_000_000 if i == at else 1000 + 100 * i)
    s = _summary(spike)
    assert s["log"]["duration_s"] == pytest.approx(LOG_S, abs=0.11)
    assert s["log"]["reboots"] == 0
    assert s["log"]["vehicle_per_wall"] == pytest.approx(1.0, abs=0.01)
    assert s["armed"]["total_s"] < 40.0 and s["time_in_mode_s"]["GUIDED"] < 40.0
    assert _kinds(s)["vehicle_clock_outliers"] == 2  # the sample's GLOBAL_POSITION_INT, ATTITUDE
    assert "vehicle_reboots" not in _kinds(s)


def test_a_short_backward_glitch_is_dropped_but_a_reboot_is_kept() -> None:
    glitch = boat_log(boot_ms=lambda i: 0 if 200 <= i < 202 else 1000 + 100 * i)
    s = _summary(glitch)
    assert s["log"]["reboots"] == 0 and _kinds(s)["vehicle_clock_outliers"] == 4
    assert s["log"]["duration_s"] == pytest.approx(LOG_S, abs=0.11)
    reboot = boat_log(boot_ms=lambda i: 1000 + 100 * (i if i < 200 else i - 200))
    s = _summary(reboot)
    assert s["log"]["reboots"] == 1 and "vehicle_clock_outliers" not in _kinds(s)
    # The clock carries on over the reboot by the wall time it took (0.1 s).
    assert s["log"]["duration_s"] == pytest.approx(LOG_S, abs=0.01)


def test_a_steady_jump_of_the_vehicle_clock_is_bridged_and_listed() -> None:
    # From sample 200 on, boot time is 40 days ahead; the wall clock runs on at 0.1 s a sample.
    jump = boat_log(boot_ms=lambda i: 1000 + 100 * i + (40 * 86_400_000 if i >= 200 else 0))
    s = _summary(jump)
    assert _kinds(s)["vehicle_clock_jumps"] == 1
    assert s["log"]["duration_s"] == pytest.approx(LOG_S, abs=0.01)
    assert s["armed"]["total_s"] < 40.0 and s["log"]["reboots"] == 0


def test_a_real_silence_is_no_jump() -> None:
    # Vehicle silent for 30 s on both clocks (a link loss): time goes on, a gap is found.
    lost = boat_log(n=700, vehicle=lambda i: not 200 <= i < 500)
    s = _summary(lost)
    assert "vehicle_clock_jumps" not in _kinds(s) and "wall_clock_steps" not in _kinds(s)
    assert s["log"]["duration_s"] == pytest.approx(69.9)
    [gap] = s["link"]["gaps"]
    assert gap["where"] == "between"
    assert gap["wall_s"] == pytest.approx(31.0)
    # Heartbeats are placed by log position (this one halfway between two samples) except
    # across the silence, where the stamp places them: within a sample of the truth.
    assert gap["vehicle_s"] == pytest.approx(31.0, abs=0.06)


def test_a_ground_station_clock_step_is_no_link_gap() -> None:
    # The tlog stamps step +3600 s from sample 200 on; the vehicle's clock shows 0.1 s.
    stepped = boat_log(wall_s=lambda i: T0_S + 0.1 * i + (3600.0 if i >= 200 else 0.0))
    s = _summary(stepped)
    assert s["link"]["gaps"] == [] and s["link"]["clock_steps_not_gaps"] == 1
    assert _kinds(s)["wall_clock_steps"] == 1
    assert s["log"]["vehicle_per_wall"] == pytest.approx(1.0, abs=0.01)
    assert s["log"]["wall_duration_s"] == pytest.approx(LOG_S + 3600.0)
    assert s["log"]["duration_s"] == pytest.approx(LOG_S)
    text = human_summary(s)
    assert "x0.0" not in text and "link: no gaps" in text
    # Stepped 10 years: the same, and the stamps off by years are not "damage".
    decade = boat_log(wall_s=lambda i: T0_S + 0.1 * i + (3.15e8 if i >= 200 else 0.0))
    s = _summary(decade)
    assert _kinds(s)["wall_clock_steps"] == 1 and "implausible_timestamps" not in _kinds(s)
    assert s["link"]["gaps"] == []


def test_a_few_damaged_stamps_are_not_a_clock_step() -> None:
    # One sample's records stamped 10 years on, the next back to normal.
    odd = boat_log(wall_s=lambda i: T0_S + 0.1 * i + (3.15e8 if i == 200 else 0.0))
    s = _summary(odd)
    assert _kinds(s)["implausible_timestamps"] == 3  # its heartbeat, position and attitude
    assert "wall_clock_steps" not in _kinds(s) and s["link"]["gaps"] == []


def test_stamps_from_1970_are_a_problem() -> None:
    unset = boat_log(wall_s=lambda i: 5.0 + 0.1 * i)  # a ground station that never set its clock
    s = _summary(unset)
    assert _kinds(s)["wall_clock_unset"] == 400 * 2 + 40
    assert "wall_clock_unset" not in _kinds(_summary(boat_log()))


def test_link_lost_for_the_rest_of_the_log() -> None:
    # The vehicle is heard for 20 s; the ground station logs its own heartbeat for 60 s.
    lost = boat_log(n=600, vehicle=lambda i: i < 200, gcs_every=10)
    s = _summary(lost)
    [gap] = s["link"]["gaps"]
    assert gap["where"] == "end" and gap["vehicle_s"] is None
    assert gap["wall_s"] == pytest.approx(59.0 - 19.0)  # last vehicle heartbeat at 19 s
    assert s["link"]["longest_gap_where"] == "end"
    assert "40.0 s after the last heartbeat" in human_summary(s)


def test_link_up_late() -> None:
    late = boat_log(n=300, vehicle=lambda i: i >= 150, gcs_every=10)
    [gap] = _summary(late)["link"]["gaps"]
    assert gap["where"] == "start" and gap["wall_s"] == pytest.approx(15.0)


def test_rate_of_a_fast_simulator_in_bursts() -> None:
    # A 25x simulator logged in bursts: ten samples of 2.5 s vehicle time share one stamp.
    burst = boat_log(n=600, boot_ms=lambda i: 1000 + 2500 * i,
                     wall_s=lambda i: T0_S + 1.0 * (i // 10))
    s = _summary(burst)
    assert s["log"]["vehicle_per_wall"] == pytest.approx(25.0, rel=0.05)
    assert s["log"]["duration_s"] == pytest.approx(599 * 2.5)
    assert not {"vehicle_clock_outliers", "vehicle_clock_jumps", "wall_clock_steps"} \
        & set(_kinds(s))
    assert s["link"]["gaps"] == []


def test_timebase_places_untimed_messages_between_kept_ones() -> None:
    boot = [1000.0 + 100 * i for i in range(50)]
    boot[20] = 9e9
    tb = build_timebase(_timed(boot, [100.0 + 0.1 * i for i in range(50)]), [])
    assert tb.outliers == 1
    t = tb.at_index(np.array([19.0, 20.0, 21.0]))
    assert t == pytest.approx([2.9, 3.0, 3.1])  # the outlier's own time is interpolated
