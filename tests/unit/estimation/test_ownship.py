"""Own-ship filter: convergence, jump gating and relocation, dead reckoning and staleness,
bad samples, source fallback, and heading across +-pi. Samples come from real pymavlink
messages built from a known truth track."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from papf_companion.estimation.decode import (
    decode_attitude,
    decode_global_position_int,
    decode_global_position_int_heading,
    decode_gps_raw_int,
    decode_vfr_hud,
)
from papf_companion.estimation.ownship import OwnShipFilter, OwnShipFilterParams
from papf_companion.estimation.samples import (
    GpsQuality,
    HeadingSample,
    PositionSample,
    Rejected,
)
from papf_companion.geodesy import LocalFrame

FRAME = LocalFrame(50.78, -1.2)
SPEED_MPS = 2.0
COURSE_ENU_RAD = math.radians(30.0)
VX, VY = SPEED_MPS * math.cos(COURSE_ENU_RAD), SPEED_MPS * math.sin(COURSE_ENU_RAD)
RATE_HZ = 5.0


def truth(t_s: float, offset_m: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float]:
    return 100.0 + VX * t_s + offset_m[0], -50.0 + VY * t_s + offset_m[1]


def gpi_msg(x_m: float, y_m: float, vx_mps: float, vy_mps: float) -> mav.MAVLink_message:
    lat, lon = FRAME.to_geodetic(x_m, y_m)
    return mav.MAVLink_global_position_int_message(
        0, round(lat * 1e7), round(lon * 1e7), 0, 0, round(vy_mps * 100), round(vx_mps * 100),
        0, 0)


def position(x_m: float, y_m: float, vx_mps: float = VX, vy_mps: float = VY) -> PositionSample:
    s = decode_global_position_int(gpi_msg(x_m, y_m, vx_mps, vy_mps))
    assert isinstance(s, PositionSample)
    return s


def heading(enu_rad: float, rate_radps: float = 0.0) -> HeadingSample:
    yaw_ned = math.remainder(math.pi / 2 - enu_rad, 2 * math.pi)
    s = decode_attitude(mav.MAVLink_attitude_message(0, 0.0, 0.0, yaw_ned,
                                                     0.0, 0.0, -rate_radps))
    assert isinstance(s, HeadingSample)
    return s


def times(start_s: float, end_s: float) -> Iterator[float]:
    n = round((end_s - start_s) * RATE_HZ)
    for i in range(n):
        yield start_s + i / RATE_HZ


def run(f: OwnShipFilter, start_s: float, end_s: float, rng: np.random.Generator | None = None,
        offset_m: tuple[float, float] = (0.0, 0.0)) -> None:
    """Feed noisy (or exact) truth fixes and headings at RATE_HZ."""
    for t in times(start_s, end_s):
        x, y = truth(t, offset_m)
        vx, vy = VX, VY
        if rng is not None:
            x, y = x + rng.normal(0, 1.5), y + rng.normal(0, 1.5)
            vx, vy = vx + rng.normal(0, 0.3), vy + rng.normal(0, 0.3)
        assert f.update_position(position(x, y, vx, vy), t).accepted
        f.update_heading(heading(COURSE_ENU_RAD), t)


def test_no_estimate_before_the_first_fix() -> None:
    f = OwnShipFilter(FRAME)
    assert f.estimate(0.0) is None
    f.update_heading(heading(0.0), 0.0)
    assert f.estimate(0.1) is None


def test_converges_on_a_straight_noisy_track() -> None:
    f = OwnShipFilter(FRAME)
    rng = np.random.default_rng(42)
    pos_err, vel_err = [], []
    for t in times(0.0, 60.0):
        x, y = truth(t)
        f.update_position(position(x + rng.normal(0, 1.5), y + rng.normal(0, 1.5),
                                   VX + rng.normal(0, 0.3), VY + rng.normal(0, 0.3)), t)
        f.update_heading(heading(COURSE_ENU_RAD + rng.normal(0, 0.02)), t)
        if t >= 20.0:
            est = f.estimate(t)
            assert est is not None and est.valid, est
            pos_err.append(math.hypot(est.x_m - x, est.y_m - y))
            vel_err.append(math.hypot(est.vx_mps - VX, est.vy_mps - VY))
    assert np.sqrt(np.mean(np.square(pos_err))) < 1.0  # raw fixes: 1.5 m per axis
    assert np.sqrt(np.mean(np.square(vel_err))) < 0.25  # raw velocity: 0.42 m/s RMS
    est = f.estimate(60.0)
    assert est is not None
    assert est.speed_mps == pytest.approx(SPEED_MPS, abs=0.4)  # one instant: ~3 sigma
    assert est.course_enu_rad == pytest.approx(COURSE_ENU_RAD, abs=0.2)
    assert est.heading_enu_rad == pytest.approx(COURSE_ENU_RAD, abs=0.03)
    assert est.pos_std_m < 1.5
    assert est.reason == "ok"


def test_rejects_a_200_m_jump_then_resets_after_consistent_jumps() -> None:
    f = OwnShipFilter(FRAME)
    run(f, 0.0, 10.0)
    x, y = truth(10.0, (200.0, 0.0))
    result = f.update_position(position(x, y), 10.0)
    assert not result.accepted and not result.ignored
    assert "jump" in result.reason and "200 m" in result.reason
    est = f.estimate(10.0)
    assert est is not None
    assert math.hypot(est.x_m - truth(10.0)[0], est.y_m - truth(10.0)[1]) < 0.5
    run(f, 10.2, 12.0)  # back on the truth: accepted, the streak starts afresh
    needed = OwnShipFilterParams().reset_after_rejections
    results = []
    for t in list(times(12.0, 20.0))[:needed]:
        results.append(f.update_position(position(*truth(t, (200.0, 0.0))), t))
        f.update_heading(heading(COURSE_ENU_RAD), t)
    assert [r.accepted for r in results] == [False] * (needed - 1) + [True]
    assert results[-1].reset and "re-initialised" in results[-1].reason
    assert f.rejected_jumps == 1 + needed and f.resets == 1  # the lone jump, then the run
    t_last = 12.0 + (needed - 1) / RATE_HZ
    est = f.estimate(t_last)
    assert est is not None and est.valid
    assert (est.x_m, est.y_m) == pytest.approx(truth(t_last, (200.0, 0.0)), abs=0.05)
    # After the relocation the filter tracks the new place.
    run(f, t_last + 0.2, t_last + 3.0, offset_m=(200.0, 0.0))


def test_scattered_glitches_never_relocate() -> None:
    f = OwnShipFilter(FRAME)
    run(f, 0.0, 5.0)
    for i, t in enumerate(times(5.0, 9.0)):
        offset = (200.0, 0.0) if i % 2 == 0 else (0.0, -300.0)
        result = f.update_position(position(*truth(t, offset)), t)
        assert not result.accepted and not result.reset
    assert f.resets == 0


def test_dead_reckons_through_a_dropout_then_goes_invalid() -> None:
    f = OwnShipFilter(FRAME)
    run(f, 0.0, 20.0)
    last = 20.0 - 1 / RATE_HZ
    for t in times(20.0, 23.0):  # headings keep coming; GPS stops
        f.update_heading(heading(COURSE_ENU_RAD), t)
    est = f.estimate(last + 1.5)
    assert est is not None and est.valid, est.reason
    assert est.position_age_s == pytest.approx(1.5)
    assert (est.x_m, est.y_m) == pytest.approx(truth(last + 1.5), abs=0.1)
    est = f.estimate(last + 2.1)
    assert est is not None and not est.valid
    assert "position stale" in est.reason and "heading" not in est.reason
    # The prediction stops at the dead-reckoning limit instead of running away.
    far = f.estimate(last + 60.0)
    assert far is not None and (far.x_m, far.y_m) == pytest.approx(truth(last + 2.0), abs=0.1)
    # A fix after 1.5 s of silence passes the gate: the dead-reckoned estimate was right.
    f2 = OwnShipFilter(FRAME)
    run(f2, 0.0, 20.0)
    assert f2.update_position(position(*truth(last + 1.5)), last + 1.5).accepted


def test_heading_staleness_and_no_heading() -> None:
    f = OwnShipFilter(FRAME)
    f.update_position(position(*truth(0.0)), 0.0)
    est = f.estimate(0.0)
    assert est is not None and not est.valid and "no heading" in est.reason
    assert est.heading_age_s == math.inf
    f.update_heading(heading(1.0), 0.0)
    f.update_position(position(*truth(1.0)), 1.0)
    f.update_position(position(*truth(2.0)), 2.0)
    f.update_position(position(*truth(2.5)), 2.5)
    est = f.estimate(2.5)
    assert est is not None and not est.valid and "heading stale" in est.reason


@pytest.mark.parametrize(
    ("sample", "field"),
    [
        (PositionSample(math.nan, -1.2, 0.0, 0.0, "GLOBAL_POSITION_INT"), "lat_deg"),
        (PositionSample(50.78, math.inf, 0.0, 0.0, "GLOBAL_POSITION_INT"), "lon_deg"),
        (PositionSample(50.78, -1.2, math.nan, 0.0, "GLOBAL_POSITION_INT"), "vel_north_mps"),
        (PositionSample(95.0, -1.2, 0.0, 0.0, "GLOBAL_POSITION_INT"), "lat_deg"),
        (PositionSample(50.78, 190.0, 0.0, 0.0, "GLOBAL_POSITION_INT"), "lon_deg"),
        (PositionSample(50.78, -1.2, 1.0, None, "GLOBAL_POSITION_INT"), "vel_east_mps"),
    ],
)
def test_bad_position_samples_name_the_field(sample: PositionSample, field: str) -> None:
    f = OwnShipFilter(FRAME)
    result = f.update_position(sample, 1.0)
    assert not result.accepted and field in result.reason
    assert f.estimate(1.0) is None


def test_bad_heading_and_time() -> None:
    f = OwnShipFilter(FRAME)
    r = f.update_heading(HeadingSample(math.nan, None, "ATTITUDE"), 1.0)
    assert not r.accepted and "heading_enu_rad" in r.reason
    r = f.update_position(position(0.0, 0.0), math.nan)
    assert not r.accepted and "t_s" in r.reason


def test_nan_from_the_wire_never_reaches_the_filter() -> None:
    msg = mav.MAVLink_attitude_message(0, 0.0, 0.0, math.nan, 0.0, 0.0, 0.0)
    rejected = decode_attitude(msg)
    assert isinstance(rejected, Rejected) and rejected.field == "yaw"


def test_duplicate_and_out_of_order_timestamps_are_ignored() -> None:
    f = OwnShipFilter(FRAME)
    run(f, 0.0, 5.0)
    before = f.estimate(4.8)
    wild = position(*truth(4.8, (3.0, 3.0)))
    for t in (4.8, 3.0):
        r = f.update_position(wild, t)
        assert not r.accepted and r.ignored and "not newer" in r.reason
        r = f.update_heading(heading(0.0), t)
        assert not r.accepted and r.ignored and "not newer" in r.reason
    assert f.estimate(4.8) == before


def test_gps_raw_int_is_only_a_fallback() -> None:
    f = OwnShipFilter(FRAME)
    run(f, 0.0, 5.0)

    def raw(t: float) -> PositionSample:
        x, y = truth(t)
        lat, lon = FRAME.to_geodetic(x, y)
        cog = round((90.0 - math.degrees(COURSE_ENU_RAD)) * 100)
        s = decode_gps_raw_int(mav.MAVLink_gps_raw_int_message(
            0, 3, round(lat * 1e7), round(lon * 1e7), 0, 100, 65535, 200, cog, 10))
        assert isinstance(s, PositionSample)
        return s

    r = f.update_position(raw(5.0), 5.0)
    assert not r.accepted and r.ignored and "GLOBAL_POSITION_INT is live" in r.reason
    # GLOBAL_POSITION_INT goes quiet (last at 4.8 s): GPS_RAW_INT takes over after 1.5 s.
    assert not f.update_position(raw(6.0), 6.0).accepted
    assert f.update_position(raw(6.4), 6.4).accepted
    est = f.estimate(6.4)
    assert est is not None and est.valid
    assert (est.x_m, est.y_m) == pytest.approx(truth(6.4), abs=0.1)


def test_hdop_scales_the_position_noise() -> None:
    moved = {}
    for hdop in (1.0, 5.0):
        f = OwnShipFilter(FRAME)
        f.update_quality(GpsQuality(3, 10, 1.0), 0.0)
        run(f, 0.0, 5.0)
        f.update_quality(GpsQuality(3, 10, hdop), 5.0)
        before = f.estimate(5.0)
        assert before is not None
        x, y = truth(5.0)
        assert f.update_position(position(x + 3.0, y), 5.0).accepted
        after = f.estimate(5.0)
        assert after is not None
        moved[hdop] = after.x_m - before.x_m
    assert 0.0 < moved[5.0] < 0.25 * moved[1.0]


def test_lost_gps_fix_invalidates_after_the_limit() -> None:
    f = OwnShipFilter(FRAME)
    run(f, 0.0, 3.0)
    f.update_quality(GpsQuality(1, 3, None), 3.0)
    run(f, 3.0, 6.0)  # the autopilot's EKF keeps publishing positions
    est = f.estimate(5.8)
    assert est is not None and not est.valid and "no 3D fix" in est.reason
    f.update_quality(GpsQuality(3, 9, 0.9), 6.0)
    est = f.estimate(6.0)
    assert est is not None and est.valid


def wrapped_error(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2 * math.pi))


@pytest.mark.parametrize("source", ["ATTITUDE", "GLOBAL_POSITION_INT", "VFR_HUD"])
def test_heading_wraps_across_pi_without_a_spin(source: str) -> None:
    """Turning left through west (ENU +-pi): the estimate follows, never swinging the long way."""
    f = OwnShipFilter(FRAME)
    f.update_position(position(0.0, 0.0, 0.0, 0.0), 0.0)
    rng = np.random.default_rng(5)
    rate = math.radians(10.0)
    start = math.radians(160.0)
    for i in range(int(6.0 * RATE_HZ)):
        t = i / RATE_HZ
        h = math.remainder(start + rate * t, 2 * math.pi)
        measured = h + rng.normal(0.0, math.radians(1.0))  # straddles +-pi near the crossing
        compass = (90.0 - math.degrees(measured)) % 360.0
        if source == "ATTITUDE":
            sample = heading(measured, rate)
        elif source == "GLOBAL_POSITION_INT":
            sample = decode_global_position_int_heading(mav.MAVLink_global_position_int_message(
                0, 0, 0, 0, 0, 0, 0, 0, round(compass * 100) % 36000))
        else:
            sample = decode_vfr_hud(mav.MAVLink_vfr_hud_message(0, 0, round(compass) % 360, 0,
                                                                0, 0))
        assert isinstance(sample, HeadingSample)
        assert f.update_heading(sample, t).accepted
        f.update_position(position(0.0, 0.0, 0.0, 0.0), t + 1e-3)
        est = f.estimate(t + 1e-3)
        assert est is not None
        assert -math.pi < est.heading_enu_rad <= math.pi
        assert abs(est.heading_enu_rad) > math.radians(120.0)  # never through east
        if t >= 2.0:
            assert wrapped_error(est.heading_enu_rad, h) < math.radians(3.0)
            # Measured (ATTITUDE) or learnt from noisy headings: never kicked by the wrap.
            tolerance = math.radians(3.0 if source == "ATTITUDE" else 6.0)
            assert est.yaw_rate_radps == pytest.approx(rate, abs=tolerance)
        else:
            assert wrapped_error(est.heading_enu_rad, h) < math.radians(12.0)


@pytest.mark.parametrize("source", ["ATTITUDE", "VFR_HUD"])
def test_steady_heading_due_west_stays_west(source: str) -> None:
    """Noisy headings about +-pi land on both sides of the wrap; the estimate must not average
    them towards east (0) or swing."""
    f = OwnShipFilter(FRAME)
    f.update_position(position(0.0, 0.0, 0.0, 0.0), 0.0)
    rng = np.random.default_rng(11)
    for i in range(int(8.0 * RATE_HZ)):
        t = i / RATE_HZ
        measured = math.pi + rng.normal(0.0, math.radians(1.5))
        if source == "ATTITUDE":
            sample = heading(measured, 0.0)
        else:
            compass = round((90.0 - math.degrees(measured)) % 360.0) % 360
            sample = decode_vfr_hud(mav.MAVLink_vfr_hud_message(0, 0, compass, 0, 0, 0))
        assert isinstance(sample, HeadingSample)
        f.update_heading(sample, t)
        f.update_position(position(0.0, 0.0, 0.0, 0.0), t + 1e-3)
        est = f.estimate(t + 1e-3)
        assert est is not None
        assert wrapped_error(est.heading_enu_rad, math.pi) < math.radians(4.0)
        assert abs(est.yaw_rate_radps) < math.radians(5.0)


def test_params_validate() -> None:
    with pytest.raises(ValueError, match="pos_std_m"):
        OwnShipFilterParams(pos_std_m=-1.0)
    with pytest.raises(ValueError, match="gate_chi2"):
        OwnShipFilterParams(gate_chi2=math.nan)
    with pytest.raises(ValueError, match="reset_after_rejections"):
        OwnShipFilterParams(reset_after_rejections=0)


def test_one_future_stamped_fix_does_not_freeze_the_estimate() -> None:
    """A fix stamped 2**31 ms ahead is rejected; the later, real fixes still steer."""
    f = OwnShipFilter(FRAME)
    run(f, 0.0, 10.0)
    far = 10.0 + 2**31 / 1000.0
    wrong = f.update_position(position(*truth(10.0, (500.0, 0.0))), far)
    assert not wrong.accepted and "rejected" in wrong.reason
    assert f.rejected_times == 1
    run(f, 10.0, 15.0)  # asserts every later fix is accepted
    est = f.estimate(15.0)
    assert est is not None and est.valid, est.reason
    assert est.pos_std_m < 5.0
    assert (est.x_m, est.y_m) == pytest.approx(truth(15.0), abs=1.0)


def test_a_confirmed_reboot_restarts_the_filter() -> None:
    f = OwnShipFilter(FRAME)
    run(f, 500.0, 510.0)
    results = [f.update_position(position(*truth(t)), t) for t in (1.0, 1.2, 1.4, 1.6)]
    assert [r.accepted for r in results] == [False, False, True, True]
    assert f.times.reboots == 1
    est = f.estimate(1.6)
    assert est is not None and est.position_age_s == pytest.approx(0.0)
