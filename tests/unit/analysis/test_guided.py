"""Guided targets read as ArduRover reads them; tracking error and response delay."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis import guided as gd


def _att(yaw_ned_deg: float, thrust: float, mask: int = 39):
    half = math.radians(yaw_ned_deg) / 2.0
    q = [math.cos(half), 0.0, 0.0, math.sin(half)]
    return mavlink.MAVLink_set_attitude_target_message(0, 1, 1, mask, q, 0, 0, 0, thrust)


def _vel(vn: float, ve: float, mask: int = 3527, yaw: float = 0.0, frame: int = 6):
    return mavlink.MAVLink_set_position_target_global_int_message(
        0, 1, 1, frame, mask, 0, 0, 0, vn, ve, 0, 0, 0, 0, yaw, 0)


def _read(msgs: list, wp_speed: float | None = 2.0) -> list[gd.Target]:
    by_type: dict[str, list] = {}
    for m in msgs:
        by_type.setdefault(m.get_type(), []).append(m)
    times = {k: np.arange(len(v), dtype=float) for k, v in by_type.items()}
    return gd.read_targets(by_type, times, lambda t: wp_speed)


def test_attitude_target_heading_from_quaternion_and_speed_from_thrust() -> None:
    [east] = _read([_att(90.0, 0.6)], wp_speed=5.0)
    assert east.kind == "attitude"
    assert east.heading_enu_rad == pytest.approx(0.0, abs=1e-6)  # compass 90 = ENU 0
    assert east.speed_mps == pytest.approx(3.0, rel=1e-6)
    [sw] = _read([_att(225.0, -2.0)])
    assert sw.heading_enu_rad == pytest.approx(math.radians(-135.0), abs=1e-6)
    assert sw.speed_mps == pytest.approx(-2.0)  # thrust clamped to -1, x WP_SPEED 2
    [no_wp] = _read([_att(0.0, 0.5)], wp_speed=None)
    assert no_wp.speed_mps is None and no_wp.heading_enu_rad == pytest.approx(math.pi / 2)


def test_attitude_target_masks() -> None:
    rate, no_throttle, ignored = _read([_att(10, 0.5, mask=3 | 32), _att(10, 0.5, mask=39 | 64),
                                        _att(10, 0.5, mask=39 | 128)])
    assert rate.kind == "turn_rate" and rate.heading_enu_rad is None
    assert no_throttle.speed_mps is None and no_throttle.heading_enu_rad is not None
    assert ignored.kind == "dropped"


def test_velocity_targets() -> None:
    south, capped, yawed, reverse, no_acc, pos = _read([
        _vel(-1.0, 0.0), _vel(3.0, 4.0), _vel(1.5, 0.0, mask=2503, yaw=math.pi / 2),
        _vel(-1.5, 0.0, mask=2503, yaw=0.0), _vel(1.0, 0.0, mask=3527 & ~192),
        _vel(0.0, 0.0, mask=3580)])
    assert south.kind == "velocity"
    assert south.heading_enu_rad == pytest.approx(-math.pi / 2)
    assert south.speed_mps == pytest.approx(1.0)
    assert capped.speed_mps == pytest.approx(2.0)  # |v| = 5 capped at WP_SPEED
    assert capped.heading_enu_rad == pytest.approx(math.atan2(3.0, 4.0))
    assert yawed.kind == "velocity_yaw" and yawed.heading_enu_rad == pytest.approx(0.0, abs=1e-9)
    assert reverse.speed_mps == pytest.approx(-1.5)  # the sign of vx is the direction
    assert no_acc.kind == "dropped"  # "set ACC_IGNORE in mask"
    assert pos.kind == "position" and pos.heading_enu_rad is None


def test_holds_end_at_the_timeout_the_next_target_or_leaving_guided() -> None:
    targets = [gd.Target(0.0, "attitude", 0.0, 1.0), gd.Target(1.0, "attitude", 0.0, 1.0),
               gd.Target(2.0, "attitude", 1.0, 1.0), gd.Target(10.0, "attitude", 1.0, 1.0),
               gd.Target(20.0, "attitude", 1.0, 1.0)]

    def guided_until(t: float) -> float | None:
        return 21.0 if t < 21.0 else None

    h = gd.holds(targets, lambda tg: tg.heading_enu_rad, 3.0, guided_until, 0.01, True)
    assert [(x.start_t_s, x.end_t_s, x.value) for x in h] == [
        (0.0, 2.0, 0.0), (2.0, 5.0, 1.0), (10.0, 13.0, 1.0), (20.0, 21.0, 1.0)]
    s = gd.holds(targets, lambda tg: tg.speed_mps, 3.0, guided_until, 0.01, False)
    assert [(x.start_t_s, x.end_t_s) for x in s] == [(0.0, 5.0), (10.0, 13.0), (20.0, 21.0)]
    assert gd.holds(targets, lambda tg: tg.heading_enu_rad, 3.0, lambda t: None, 0.01,
                    True) == []


def test_delay_and_error_of_a_known_response() -> None:
    # Commanded 0 -> 1 rad at t = 10 s; the vehicle starts turning 0.5 s later and approaches
    # the command exponentially with a 1 s time constant.
    t = np.arange(0.0, 30.0, 0.05)
    v = np.where(t < 10.5, 0.0, 1.0 - np.exp(-(t - 10.5) / 1.0))
    holds = [gd.Hold(0.0, 10.0, 0.0), gd.Hold(10.0, 30.0, 1.0)]
    out = gd.compare(holds, t, v, True, math.radians(10.0), 1.0, "rad")
    assert out is not None
    r = out["response"]
    assert (r["steps"], r["responded"], r["reached"]) == (1, 1, 1)
    # 10 % of the step after 0.5 + ln(1/0.9) s; within 10 % after 0.5 + ln(10) s
    assert r["delay_s"]["median"] == pytest.approx(0.5 + math.log(1 / 0.9), abs=0.06)
    assert r["reach_s"]["median"] == pytest.approx(0.5 + math.log(10.0), abs=0.06)
    e = out["error"]
    expected = np.where(t < 10.0, v, v - 1.0)
    assert e["max_abs_rad"] == pytest.approx(np.abs(expected).max())
    assert e["mean_rad"] == pytest.approx(expected.mean(), rel=0.02)


def test_a_drifting_command_is_not_a_step() -> None:
    t = np.arange(0.0, 20.0, 0.1)
    v = np.zeros_like(t)
    holds = [gd.Hold(i * 1.0, (i + 1) * 1.0, math.radians(2.0 * i)) for i in range(20)]
    out = gd.compare(holds, t, v, True, math.radians(10.0), 1.0, "rad")
    assert out is not None and out["response"]["steps"] == 0


def test_wrap_around_north() -> None:
    t = np.arange(0.0, 5.0, 0.1)
    v = np.full_like(t, math.radians(179.0))
    out = gd.compare([gd.Hold(0.0, 5.0, math.radians(-179.0))], t, v, True, 1.0, 180 / math.pi,
                     "deg")
    assert out is not None
    assert out["error"]["max_abs_deg"] == pytest.approx(2.0)
    assert out["error"]["mean_deg"] == pytest.approx(-2.0)


def test_nav_bearing_or_target_bearing() -> None:
    def nco(nav: int, target: int):
        return mavlink.MAVLink_nav_controller_output_message(0, 0, nav, target, 0, 0, 0, 0)

    assert gd.nav_heading_field([nco(0, 90)] * 19 + [nco(5, 90)]) == "target_bearing"
    assert gd.nav_heading_field([nco(90, 90)] * 5) == "nav_bearing"


def _smooth(delay_s: float, period_s: float = 20.0) -> tuple[list[gd.Hold], np.ndarray, np.ndarray]:
    """A heading command weaving +-30 deg in 0.1 s holds (never a 10 deg step), followed by a
    vehicle `delay_s` behind it, sampled at 20 Hz."""
    def command(t: np.ndarray) -> np.ndarray:
        return np.radians(30.0) * np.sin(2 * math.pi * t / period_s)

    starts = np.arange(0.0, 60.0, 0.1)
    holds = [gd.Hold(float(a), float(a + 0.1), float(command(np.array([a]))[0])) for a in starts]
    t = np.arange(0.0, 60.0, 0.05)
    held = command(np.floor(t / 0.1) * 0.1)  # the command as held, then delayed
    return holds, t, np.interp(t - delay_s, t, held, left=held[0])


def test_lag_of_a_smooth_command_without_steps() -> None:
    holds, t, v = _smooth(0.8)
    out = gd.compare(holds, t, v, True, math.radians(10.0), 180 / math.pi, "deg")
    assert out is not None
    r = out["response"]
    assert r["steps"] == 0 and r["delay_s"] is None  # nothing for the step method
    assert r["lag_method"] == "least-error shift"
    assert r["lag_s"] == pytest.approx(0.8, abs=0.03)


def test_no_lag_from_a_command_that_does_not_change_or_a_lag_beyond_reach() -> None:
    t = np.arange(0.0, 30.0, 0.05)
    flat = gd.compare([gd.Hold(0.0, 30.0, 0.5)], t, np.full_like(t, 0.4), True,
                      math.radians(10.0), 1.0, "rad")
    assert flat is not None and flat["response"]["lag_s"] is None
    assert flat["response"]["lag_method"] is None
    holds, t, v = _smooth(7.0, period_s=40.0)
    assert gd.best_shift(holds, t, v, True, math.radians(10.0)) is None


def test_the_step_method_is_named_when_there_are_steps() -> None:
    t = np.arange(0.0, 30.0, 0.05)
    v = np.where(t < 10.5, 0.0, 1.0 - np.exp(-(t - 10.5) / 1.0))
    out = gd.compare([gd.Hold(0.0, 10.0, 0.0), gd.Hold(10.0, 30.0, 1.0)], t, v, True,
                     math.radians(10.0), 1.0, "rad")
    assert out is not None
    r = out["response"]
    assert r["lag_method"] == "step onsets" and r["lag_s"] == r["delay_s"]["median"]


def test_quaternion_yaw_is_pymavlinks() -> None:
    from pymavlink import quaternion

    from papf_companion.analysis.guided import quaternion_yaw

    rng = np.random.default_rng(4)
    for q in rng.normal(size=(200, 4)):
        expected = float(quaternion.Quaternion(list(q / np.linalg.norm(q))).euler[2])
        assert quaternion_yaw(*q) == pytest.approx(expected, abs=1e-9)
