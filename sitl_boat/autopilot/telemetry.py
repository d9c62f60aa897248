"""Telemetry messages built from the autopilot's state, in MAVLink units.

This is the edge where SI units become degE7, mm, cm/s and centidegrees. time_boot_ms and
every other timestamp follow simulated time; SYSTEM_TIME's Unix time is 0 until the GPS has a
fix (as ArduPilot's RTC), then the simulated epoch plus simulated time.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot.estimate import EKF_INIT_S
from sitl_boat.autopilot.modes import (
    AUTOPILOT_MODES,
    MANUAL_INPUT_MODES,
    UNSTABILISED_MODES,
    Mode,
)
from sitl_boat.autopilot.navigation import wrap_pi
from sitl_boat.autopilot.streams import (
    AIS_VESSEL,
    ATTITUDE,
    AUTOPILOT_VERSION,
    EKF_STATUS_REPORT,
    GLOBAL_POSITION_INT,
    GPS_GLOBAL_ORIGIN,
    GPS_RAW_INT,
    HEARTBEAT,
    HOME_POSITION,
    LOCAL_POSITION_NED,
    MISSION_CURRENT,
    NAV_CONTROLLER_OUTPUT,
    POSITION_TARGET_GLOBAL_INT,
    SYS_STATUS,
    SYSTEM_TIME,
    VFR_HUD,
)

if TYPE_CHECKING:
    from sitl_boat.autopilot.state import AutopilotSurface as Autopilot

__all__ = ["AIS_VESSEL", "build"]

FIRMWARE_VERSION = (4, 7, 0)
FIRMWARE_TYPE_DEV = 0
FIRMWARE_NAME = "ArduRover V4.7.0-dev (sitl_boat)"

MAV_TYPE_SURFACE_BOAT = 11
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_STATE_CALIBRATING = 2
MAV_STATE_STANDBY = 3
MAV_STATE_ACTIVE = 4

# MAV_MODE_FLAG
FLAG_CUSTOM_MODE_ENABLED = 1
FLAG_GUIDED_ENABLED = 8
FLAG_MANUAL_INPUT_ENABLED = 64
FLAG_SAFETY_ARMED = 128

# MAV_SYS_STATUS_SENSOR
S_GYRO, S_ACCEL, S_MAG, S_BARO, S_GPS = 1, 2, 4, 8, 32
S_LASER_POSITION = 256
S_RATE_CONTROL, S_ATTITUDE_STAB, S_YAW_POSITION = 1024, 2048, 4096
S_XY_POSITION_CONTROL, S_MOTOR_OUTPUTS, S_RC_RECEIVER = 16384, 32768, 65536
S_GEOFENCE, S_AHRS, S_LOGGING = 0x100000, 0x200000, 0x1000000
S_BATTERY, S_PREARM = 0x2000000, 0x10000000
ROVER_MODE_SENSORS = S_RATE_CONTROL | S_ATTITUDE_STAB | S_YAW_POSITION | S_XY_POSITION_CONTROL

# The bit sets an ArduRover 4.7 SITL boat reports (real tlog), before the GPS is detected and
# with the mode-dependent bits clear. Motor outputs are present, enabled and healthy whether
# armed or not; the fence is present and healthy but not enabled; logging is enabled only
# while armed; the health word carries LASER_POSITION although no proximity sensor is present.
SYS_PRESENT = (S_GYRO | S_ACCEL | S_MAG | S_BARO | ROVER_MODE_SENSORS | S_MOTOR_OUTPUTS
               | S_RC_RECEIVER | S_GEOFENCE | S_AHRS | S_LOGGING | S_BATTERY | S_PREARM)
"""322034703"""
SYS_ENABLED = (S_GYRO | S_ACCEL | S_MAG | S_BARO | S_MOTOR_OUTPUTS | S_RC_RECEIVER
               | S_BATTERY)
"""302088207 with the pre-arm bit, which is enabled only while ARMING_CHECK is not 0"""
SYS_HEALTH = (S_GYRO | S_ACCEL | S_MAG | S_BARO | S_LASER_POSITION | S_MOTOR_OUTPUTS
              | S_RC_RECEIVER | S_GEOFENCE | S_LOGGING | S_BATTERY)
"""51478799"""
AHRS_ENABLED_AFTER_S = 20.0
"""The real vehicle flags its AHRS enabled ~20 s after boot (or here when the estimate is good,
if that is sooner)."""

# MAV_PROTOCOL_CAPABILITY bits ArduRover advertises
CAPABILITIES = (1 | 2 | 4 | 8 | 16 | 32 | 64 | 128 | 256 | 1024 | 2048 | 4096 | 8192 | 16384
                | 65536 | 131072)

POSITION_TARGET_TYPE_MASK = 0xF000 | 56 | 448 | 1024 | 2048
"""GCS_MAVLINK_Rover::send_position_target_global_int: only x/y/z are meaningful."""


def time_boot_ms(ap: Autopilot) -> int:
    return int(ap.now_s * 1000.0) & 0xFFFFFFFF


def heartbeat(ap: Autopilot) -> Any:
    mode = ap.mode
    base = FLAG_CUSTOM_MODE_ENABLED
    if mode in MANUAL_INPUT_MODES:
        base |= FLAG_MANUAL_INPUT_ENABLED
    if mode in AUTOPILOT_MODES:
        base |= FLAG_GUIDED_ENABLED
    if ap.armed:
        base |= FLAG_SAFETY_ARMED
    if mode == Mode.INITIALISING:
        status = MAV_STATE_CALIBRATING
    elif mode == Mode.HOLD:
        status = MAV_STATE_STANDBY
    else:
        status = MAV_STATE_ACTIVE
    return mavlink.MAVLink_heartbeat_message(
        MAV_TYPE_SURFACE_BOAT, MAV_AUTOPILOT_ARDUPILOTMEGA, base, int(mode), status, 3)


def sys_status(ap: Autopilot) -> Any:
    """SYS_STATUS with the real vehicle's sensor words (see SYS_PRESENT) plus the bits that
    change: GPS once the receiver has its fix (SITL's GPS is detected just before it),
    AHRS enabled/healthy, logging while armed, the mode's control bits
    (GCS_Rover::update_vehicle_sensor_status_flags) and the pre-arm check bit as
    GCS::update_sensor_status_flags sets it: always present, enabled while ARMING_CHECK is
    not 0, then healthy while armed or while the pre-arm checks passed at their last 1 Hz
    run (so it follows a mode change within a second)."""
    est = ap.est
    present, enabled, health = SYS_PRESENT, SYS_ENABLED, SYS_HEALTH
    if est.have_fix:
        present |= S_GPS
        enabled |= S_GPS
        health |= S_GPS
    if est.position_ok or ap.now_s >= AHRS_ENABLED_AFTER_S:
        enabled |= S_AHRS
    if est.position_ok:
        health |= S_AHRS
    if ap.armed:
        enabled |= S_LOGGING
    if ap.mode not in UNSTABILISED_MODES:
        enabled |= S_RATE_CONTROL | S_ATTITUDE_STAB
        health |= S_RATE_CONTROL | S_ATTITUDE_STAB
    if ap.mode in AUTOPILOT_MODES:
        enabled |= S_YAW_POSITION | S_XY_POSITION_CONTROL
        health |= S_YAW_POSITION | S_XY_POSITION_CONTROL
    if int(ap.params.get("ARMING_CHECK")) != 0:
        enabled |= S_PREARM
        if ap.armed or ap.prearm_ok:
            health |= S_PREARM
    return mavlink.MAVLink_sys_status_message(
        present, enabled, health, 0, 12600, 0, 100, 0, 0, 0, 0, 0, 0)


def gps_raw_int(ap: Autopilot) -> Any:
    """GPS_RAW_INT. Before its first fix the simulated receiver reads as ArduRover's SITL GPS
    does before it is detected: everything 0 (fix_type NO_GPS, time_usec, satellites, cog)
    except eph/epv 65535."""
    gps = ap.est.gps
    if gps is None or gps.fix_type < 3:
        return mavlink.MAVLink_gps_raw_int_message(
            0, 0, 0, 0, 0, 65535, 65535, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    vel = math.hypot(gps.vel_north_mps, gps.vel_east_mps)
    fix = gps.fix_type >= 3
    cog = round(math.degrees(math.atan2(gps.vel_east_mps, gps.vel_north_mps)) * 100) % 36000
    hdop = getattr(gps, "hdop", 99.99)
    vdop = getattr(gps, "vdop", hdop)
    eph_m = getattr(gps, "eph_m", 99.99)
    epv_m = getattr(gps, "epv_m", eph_m)
    return mavlink.MAVLink_gps_raw_int_message(
        int(getattr(gps, "time_s", ap.now_s) * 1e6), int(gps.fix_type),
        round(gps.lat_deg * 1e7) if fix else 0, round(gps.lon_deg * 1e7) if fix else 0,
        round(gps.alt_m * 1000) if fix else 0,
        min(round(hdop * 100), 65535), min(round(vdop * 100), 65535),
        min(round(vel * 100), 65535) if fix else 0, cog if fix and vel > 0.05 else 0,
        int(getattr(gps, "satellites_visible", getattr(gps, "satellites", 0))),
        round(gps.alt_m * 1000) if fix else 0, min(round(eph_m * 1000), 2**32 - 1),
        min(round(epv_m * 1000), 2**32 - 1), min(round(0.1 * 1000), 2**32 - 1), 0, 0)


def _heading_cdeg(rad: float) -> int:
    return round(math.degrees(rad) * 100) % 36000


def global_position_int(ap: Autopilot) -> Any:
    """GLOBAL_POSITION_INT from AP_AHRS::get_location: from the GPS fix on, long before the EKF
    uses the GPS (its DCM fallback; a real boat reported its position from the fix at ~10 s
    and took ~30 s more to arm), zeros before it."""
    est = ap.est
    loc = est.location() if est.position_ok or est.have_fix else None
    home_alt = ap.home.alt_m if ap.home is not None else 0.0
    if loc is None:
        return mavlink.MAVLink_global_position_int_message(
            time_boot_ms(ap), 0, 0, 0, 0, 0, 0, 0, _heading_cdeg(est.heading_rad))
    return mavlink.MAVLink_global_position_int_message(
        time_boot_ms(ap), round(loc.lat_deg * 1e7), round(loc.lon_deg * 1e7),
        round(loc.alt_m * 1000), round((loc.alt_m - home_alt) * 1000),
        round(est.vel_north_mps * 100), round(est.vel_east_mps * 100), 0,
        _heading_cdeg(est.heading_rad))


def local_position_ned(ap: Autopilot) -> Any | None:
    est = ap.est
    origin = est.origin
    if origin is None:
        return None
    return mavlink.MAVLink_local_position_ned_message(
        time_boot_ms(ap), est.y_north_m - origin.y_north_m, est.x_east_m - origin.x_east_m,
        0.0, est.vel_north_mps, est.vel_east_mps, 0.0)


def attitude(ap: Autopilot) -> Any:
    est = ap.est
    return mavlink.MAVLink_attitude_message(
        time_boot_ms(ap), 0.0, 0.0, wrap_pi(est.heading_rad), 0.0, 0.0, est.yaw_rate_radps)


def vfr_hud(ap: Autopilot) -> Any:
    est = ap.est
    speed = est.speed_mps if est.have_fix else 0.0
    alt = est.gps.alt_m if est.gps is not None and est.have_fix else 0.0
    return mavlink.MAVLink_vfr_hud_message(
        speed, speed, round(math.degrees(est.heading_rad)) % 360, ap.throttle_pct, alt, 0.0)


def nav_controller_output(ap: Autopilot) -> Any | None:
    if ap.mode not in AUTOPILOT_MODES:
        return None
    nav = ap.nav
    out = nav.last
    if nav.submode in ("heading", "turn_rate") or out is None:
        # ArduRover 4.7 reports nav_bearing 0 under guided heading / turn-rate control
        return mavlink.MAVLink_nav_controller_output_message(0.0, 0.0, 0, 0, 0, 0.0, 0.0, 0.0)
    nav_bearing = round(math.degrees(wrap_pi(out.heading_rad)))
    wp_bearing = round(math.degrees(wrap_pi(out.wp_bearing_rad)))
    speed_error = out.speed_mps - ap.est.speed_mps
    return mavlink.MAVLink_nav_controller_output_message(
        0.0, 0.0, nav_bearing, wp_bearing, min(round(out.wp_distance_m), 65535), 0.0,
        speed_error, out.crosstrack_m)


def position_target_global_int(ap: Autopilot) -> Any | None:
    nav = ap.nav
    if ap.mode not in AUTOPILOT_MODES or nav.submode not in ("wp", "loiter") or \
            nav.dest is None:
        return None
    loc = ap.est.location_from_local(*nav.dest)
    return mavlink.MAVLink_position_target_global_int_message(
        time_boot_ms(ap), 0, POSITION_TARGET_TYPE_MASK, round(loc.lat_deg * 1e7),
        round(loc.lon_deg * 1e7), loc.alt_m, 0, 0, 0, 0, 0, 0, 0, 0)


def system_time(ap: Autopilot) -> Any:
    unix_us = int((ap.epoch_unix_s + ap.now_s) * 1e6) if ap.est.have_fix else 0
    return mavlink.MAVLink_system_time_message(unix_us, time_boot_ms(ap))


def ekf_status_report(ap: Autopilot) -> Any:
    """Flags per boot phase (Estimator.ekf_flags); variances of the order the real EKF3
    reports in each phase (all well below 1, the level at which GCSs warn)."""
    est = ap.est
    if est.position_ok:
        vel, pos, hgt, mag = 0.0025, 0.0014, 0.002, 0.0019
    elif est.now_s >= EKF_INIT_S:
        vel, pos, hgt, mag = 0.0, 0.0003, 0.012, 0.0
    else:
        vel = pos = hgt = mag = 0.0
    return mavlink.MAVLink_ekf_status_report_message(est.ekf_flags, vel, pos, hgt, mag, 0.0,
                                                     0.0)


def mission_current(ap: Autopilot) -> Any:
    mission = ap.mission
    total = mission.count - 1
    if total <= 0:
        state = 1  # MISSION_STATE_NO_MISSION
    elif ap.auto_complete:
        state = 5  # COMPLETE
    elif ap.mode == Mode.AUTO:
        state = 3  # ACTIVE
    else:
        state = 2  # NOT_STARTED
    return mavlink.MAVLink_mission_current_message(
        mission.current_seq, max(total, 0), state, 1 if ap.mode == Mode.AUTO else 0)


NAN = float("nan")


def home_position(ap: Autopilot) -> Any | None:
    """HOME_POSITION as ArduRover sends it: q all NaN; x/y/z home's NED offset from the EKF
    origin (z = -height above it), NaN while there is no origin yet."""
    home = ap.home
    if home is None:
        return None
    origin = ap.est.origin
    if origin is None:
        x = y = z = NAN
    else:
        x, y = home.y_north_m - origin.y_north_m, home.x_east_m - origin.x_east_m
        z = -(home.alt_m - origin.alt_m)
    return mavlink.MAVLink_home_position_message(
        round(home.lat_deg * 1e7), round(home.lon_deg * 1e7), round(home.alt_m * 1000),
        x, y, z, (NAN, NAN, NAN, NAN), 0.0, 0.0, 0.0, int(ap.now_s * 1e6))


def gps_global_origin(ap: Autopilot) -> Any | None:
    """GPS_GLOBAL_ORIGIN (the EKF origin), or None before the EKF has one."""
    origin = ap.est.origin
    if origin is None:
        return None
    return mavlink.MAVLink_gps_global_origin_message(
        round(origin.lat_deg * 1e7), round(origin.lon_deg * 1e7), round(origin.alt_m * 1000),
        int(ap.now_s * 1e6))


def autopilot_version(ap: Autopilot) -> Any:
    major, minor, patch = FIRMWARE_VERSION
    version = (major << 24) | (minor << 16) | (patch << 8) | FIRMWARE_TYPE_DEV
    return mavlink.MAVLink_autopilot_version_message(
        CAPABILITIES, version, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 0)


def send_banner(ap: Autopilot, link: int) -> None:
    """The STATUSTEXT lines ArduPilot sends when a ground station fetches parameters."""
    for text in (FIRMWARE_NAME, "Frame: BOAT"):
        ap._send(link, mavlink.MAVLink_statustext_message(6, text.encode("ascii")[:50]))


_BUILDERS: dict[int, Callable[[Autopilot], Any]] = {
    HEARTBEAT: heartbeat,
    SYS_STATUS: sys_status,
    SYSTEM_TIME: system_time,
    GPS_RAW_INT: gps_raw_int,
    ATTITUDE: attitude,
    LOCAL_POSITION_NED: local_position_ned,
    GLOBAL_POSITION_INT: global_position_int,
    MISSION_CURRENT: mission_current,
    NAV_CONTROLLER_OUTPUT: nav_controller_output,
    VFR_HUD: vfr_hud,
    POSITION_TARGET_GLOBAL_INT: position_target_global_int,
    AUTOPILOT_VERSION: autopilot_version,
    EKF_STATUS_REPORT: ekf_status_report,
    HOME_POSITION: home_position,
    GPS_GLOBAL_ORIGIN: gps_global_origin,
}


def build(ap: Autopilot, msg_id: int) -> Any | None:
    """The message ``msg_id`` as it would be sent now, or None when it has nothing to say."""
    builder = _BUILDERS.get(msg_id)
    return builder(ap) if builder is not None else None
