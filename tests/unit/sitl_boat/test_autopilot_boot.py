"""The boot as a real ArduRover boat shows it: INITIALISING, then the boot mode; GPS, home,
EKF origin and position estimate in that order; GPS_RAW_INT, SYS_STATUS and HOME_POSITION
values copied from a real ArduRover 4.7 SITL tlog."""

from __future__ import annotations

import math

from sitl_boat.autopilot import Autopilot, Mode
from sitl_boat.autopilot.estimate import DEFAULT_EKF_SETTLE_S
from sitl_boat.scenario import SensorParams, default_scenario
from sitl_boat.sim import SimOptions, Simulation


def test_boots_in_initialising_then_manual_with_ready_text(harness) -> None:
    h = harness
    h.run(0.5)
    assert {m.get_type() for _, m in h.out} == {"HEARTBEAT"}  # nothing else streams yet
    hb = h.msgs("HEARTBEAT")[-1]
    assert (hb.custom_mode, hb.base_mode, hb.system_status) == (16, 65, 2)
    assert h.set_mode(Mode.HOLD) == 4  # no mode change while booting
    assert h.arm(force=True) == 4
    h.past_init()
    assert h.ap.mode == Mode.MANUAL
    assert "ArduPilot Ready" in h.texts()
    h.clear()
    h.run(1.05)
    hb = h.msgs("HEARTBEAT")[-1]
    assert (hb.custom_mode, hb.base_mode, hb.system_status) == (0, 65, 4)
    assert h.msgs("SYS_STATUS") and h.msgs("ATTITUDE")


def test_default_boot_takes_tens_of_seconds() -> None:
    assert SensorParams().gps_lock_time_s + DEFAULT_EKF_SETTLE_S >= 20.0
    sim = Simulation(default_scenario(), SimOptions(listens=[], speedup=None))
    params = sim.autopilot.params
    assert params.get("SIM_GPS_LOCK_S") + params.get("SIM_EKF_SETTLE_S") == 25.0


def test_gps_raw_int_before_a_fix_matches_the_real_vehicle(harness) -> None:
    h = harness.past_init()
    h.run(0.2)
    gps = h.msgs("GPS_RAW_INT")[-1]
    assert (gps.time_usec, gps.fix_type, gps.lat, gps.lon, gps.satellites_visible,
            gps.cog, gps.vel) == (0, 0, 0, 0, 0, 0, 0)
    assert (gps.eph, gps.epv) == (65535, 65535)
    h.boot()
    h.run(1.1)
    gps = h.msgs("GPS_RAW_INT")[-1]
    assert gps.fix_type == 3 and gps.time_usec > 0 and gps.cog != 65535


def test_global_position_int_has_the_position_from_the_fix_before_the_ekf(make_harness) -> None:
    """The real boat reported lat/lon in GLOBAL_POSITION_INT from its GPS fix (~10 s), some 30 s
    before it could arm: a position is no sign of readiness to arm."""
    h = make_harness(ekf_settle_s=10.0).past_init()
    h.run(0.2)
    gpi = h.msgs("GLOBAL_POSITION_INT")[-1]
    assert (gpi.lat, gpi.lon) == (0, 0)
    h.run_until(lambda: h.ap.est.have_fix, 5.0)
    h.clear()
    h.run(1.1)
    assert not h.ap.est.position_ok
    gpi = h.msgs("GLOBAL_POSITION_INT")[-1]
    frame = h.scenario.frame
    assert abs(gpi.lat * 1e-7 - frame.lat0_deg) < 1e-4
    assert abs(gpi.lon * 1e-7 - frame.lon0_deg) < 1e-4
    assert h.arm() == 0 and h.command(400, 0) == 0  # MANUAL: armable
    assert h.set_mode(Mode.GUIDED) == 0 and h.arm() == 4  # GUIDED: not yet


def test_sys_status_words_are_the_real_vehicles(harness) -> None:
    h = harness.past_init()
    h.run(0.2)
    st = h.msgs("SYS_STATUS")[-1]
    # before the GPS: the real vehicle's three words, except that the pre-arm checks of MANUAL
    # (no GPS or AHRS check in a mode that needs neither) already pass here; the real boat's
    # turned healthy ~23 s after boot, with its AHRS, for a check not emulated
    prearm = 0x10000000
    assert (st.onboard_control_sensors_present, st.onboard_control_sensors_enabled,
            st.onboard_control_sensors_health) == (322034703, 302088207, 51478799 | prearm)
    h.boot()
    h.run(1.1)
    st = h.msgs("SYS_STATUS")[-1]
    assert st.onboard_control_sensors_present == 322034735
    assert st.onboard_control_sensors_health == 322011439  # + GPS, AHRS, pre-arm
    assert st.onboard_control_sensors_enabled == 304185391
    motors = 32768
    assert st.onboard_control_sensors_enabled & motors  # disarmed, still enabled/healthy
    fence = 0x100000
    assert st.onboard_control_sensors_present & fence and \
        st.onboard_control_sensors_health & fence and \
        not st.onboard_control_sensors_enabled & fence
    assert h.set_mode(Mode.GUIDED) == 0 and h.arm() == 0
    h.clear()
    h.run(1.1)
    st = h.msgs("SYS_STATUS")[-1]
    assert (st.onboard_control_sensors_enabled, st.onboard_control_sensors_health) == \
        (320986159, 322034991)  # armed in GUIDED, as logged


def test_home_is_set_at_the_first_fix_then_origin_and_gps_global_origin(harness) -> None:
    h = harness.past_init()
    h.run_until(lambda: h.ap.est.have_fix, 5.0)
    h.run(0.3)
    assert not h.ap.est.position_ok
    homes = h.msgs("HOME_POSITION")
    assert homes and not h.msgs("GPS_GLOBAL_ORIGIN")
    first = homes[0]
    assert all(math.isnan(v) for v in (*first.q, first.x, first.y, first.z))
    h.boot()
    assert h.ap.est.origin is not None
    names = [m.get_type() for _, m in h.out if m.get_type() in
             ("GPS_GLOBAL_ORIGIN", "HOME_POSITION")]
    assert names[-2:] == ["GPS_GLOBAL_ORIGIN", "HOME_POSITION"]
    home = h.msgs("HOME_POSITION")[-1]
    origin = h.msgs("GPS_GLOBAL_ORIGIN")[-1]
    assert all(math.isnan(v) for v in home.q)
    assert not any(math.isnan(v) for v in (home.x, home.y, home.z))
    assert abs(home.x) < 5 and abs(home.y) < 5
    assert home.z == -(home.altitude - origin.altitude) / 1000.0
    h.clear()
    assert h.command(512, 49) == 0
    assert h.msgs("GPS_GLOBAL_ORIGIN")[0].latitude == origin.latitude
    h.clear()
    assert h.command(410) == 0
    assert [m.get_type() for _, m in h.out] == ["COMMAND_ACK", "HOME_POSITION",
                                                "GPS_GLOBAL_ORIGIN"]


def test_boot_times_can_be_changed_with_param_set() -> None:
    sim = Simulation(default_scenario(), SimOptions(listens=[], speedup=None))
    ap = sim.autopilot
    ap.add_link(1)
    assert ap.params.set("SIM_GPS_LOCK_S", 2.0) and ap.params.set("SIM_EKF_SETTLE_S", 1.0)
    while sim.world.time_s < 3.5:
        sim.stepper.frame()
    assert ap.est.position_ok


def test_ekf_settle_default_is_used_by_a_bare_autopilot() -> None:
    ap = Autopilot(default_scenario().frame)
    assert ap.est.settle_s == DEFAULT_EKF_SETTLE_S
