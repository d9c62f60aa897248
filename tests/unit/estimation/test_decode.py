"""MAVLink -> SI samples: units, frames, "not available" values and rejections naming the field.

Messages are real pymavlink objects, most of them sent through a MAVLink 2 encoder and parser
so the decoder sees exactly what arrives from the wire.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from papf_companion.estimation.decode import (
    decode_ais_vessel,
    decode_attitude,
    decode_global_position_int,
    decode_global_position_int_heading,
    decode_gps_quality,
    decode_gps_raw_int,
    decode_message,
    decode_vfr_hud,
)
from papf_companion.estimation.samples import (
    AisSample,
    GpsQuality,
    HeadingSample,
    PositionSample,
    Rejected,
)
from sitl_boat.autopilot.ais import vessel_info

F = {name: key for key, e in mav.enums["AIS_FLAGS"].items() for name in [e.name]}
KNOT_MPS = 1852.0 / 3600.0


def wire(msg: Any) -> Any:
    """Encode with MAVLink 2 and parse back, as a receiving link would."""
    link = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    return link.decode(bytearray(msg.pack(link)))


def gpi(lat_e7: int = 507800000, lon_e7: int = -12000000, vx: int = 0, vy: int = 0,
        hdg: int = 0) -> Any:
    return wire(mav.MAVLink_global_position_int_message(1000, lat_e7, lon_e7, 0, 0, vx, vy, 0,
                                                        hdg))


def gps(fix: int = 3, vel: int = 0, cog: int = 0, eph: int = 120, sats: int = 12,
        h_acc: int = 0, lat_e7: int = 507800000, lon_e7: int = -12000000) -> Any:
    return wire(mav.MAVLink_gps_raw_int_message(0, fix, lat_e7, lon_e7, 0, eph, 65535, vel, cog,
                                                sats, 0, h_acc, 0, 0, 0, 0))


def ais(**over: Any) -> Any:
    fields = dict(MMSI=235000001, lat=507800000, lon=-12000000, COG=9000, heading=9000,
                  velocity=250, turn_rate=0, navigational_status=0, type=37, dimension_bow=6,
                  dimension_stern=6, dimension_port=2, dimension_starboard=2,
                  callsign=b"MHDO1", name=b"HEAD ON", tslc=0,
                  flags=F["AIS_FLAGS_VALID_COG"] | F["AIS_FLAGS_VALID_VELOCITY"]
                  | F["AIS_FLAGS_VALID_DIMENSIONS"] | F["AIS_FLAGS_VALID_NAME"]
                  | F["AIS_FLAGS_VALID_CALLSIGN"])
    fields.update(over)
    return wire(mav.MAVLink_ais_vessel_message(**fields))


def rejected(result: object, field: str) -> Rejected:
    assert isinstance(result, Rejected), result
    assert result.field == field, result
    return result


def test_flag_values_come_from_the_dialect() -> None:
    assert F["AIS_FLAGS_VALID_COG"] == 2 and F["AIS_FLAGS_VALID_NAME"] == 4096


# -- GLOBAL_POSITION_INT ----------------------------------------------------------------------

def test_global_position_int_units_and_axes() -> None:
    s = decode_global_position_int(gpi(507812345, -11987654, vx=150, vy=-250))
    assert isinstance(s, PositionSample)
    assert (s.lat_deg, s.lon_deg) == pytest.approx((50.7812345, -1.1987654), abs=1e-12)
    assert (s.vel_north_mps, s.vel_east_mps) == pytest.approx((1.5, -2.5))
    assert s.source == "GLOBAL_POSITION_INT"


@pytest.mark.parametrize(
    ("msg", "field", "words"),
    [
        (gpi(0, 0), "lat", "no position fix"),
        (gpi(950000000, 0), "lat", "outside [-90, 90]"),
        (gpi(10, 1810000001), "lon", "outside [-180, 180]"),
        (gpi(vx=5100), "vx,vy", "plausible"),
        (gpi(vx=4000, vy=4000), "vx,vy", "plausible"),
    ],
)
def test_global_position_int_rejections(msg: Any, field: str, words: str) -> None:
    assert words in rejected(decode_global_position_int(msg), field).reason


@pytest.mark.parametrize(
    ("hdg_cdeg", "enu_rad"),
    [(0, math.pi / 2), (9000, 0.0), (18000, -math.pi / 2), (27000, math.pi), (4500, math.pi / 4)],
)
def test_global_position_int_heading(hdg_cdeg: int, enu_rad: float) -> None:
    s = decode_global_position_int_heading(gpi(hdg=hdg_cdeg))
    assert isinstance(s, HeadingSample) and s.yaw_rate_radps is None
    assert s.heading_enu_rad == pytest.approx(enu_rad, abs=1e-12)
    assert -math.pi < s.heading_enu_rad <= math.pi


def test_global_position_int_heading_unknown() -> None:
    assert "not available" in rejected(decode_global_position_int_heading(gpi(hdg=65535)),
                                       "hdg").reason


# -- GPS_RAW_INT ------------------------------------------------------------------------------

def test_gps_raw_int_velocity_from_speed_and_course() -> None:
    s = decode_gps_raw_int(gps(vel=500, cog=9000, h_acc=2500))
    assert isinstance(s, PositionSample) and s.source == "GPS_RAW_INT"
    assert (s.vel_north_mps, s.vel_east_mps) == pytest.approx((0.0, 5.0), abs=1e-12)
    assert s.pos_std_m == pytest.approx(2.5)
    s = decode_gps_raw_int(gps(vel=200, cog=22500))
    assert (s.vel_north_mps, s.vel_east_mps) == pytest.approx((-math.sqrt(2), -math.sqrt(2)))
    assert s.pos_std_m is None


@pytest.mark.parametrize(
    ("vel", "cog", "expected"),
    [(300, 65535, None), (65535, 9000, None), (0, 65535, (0.0, 0.0))],
)
def test_gps_raw_int_unknown_speed_or_course(vel: int, cog: int, expected: Any) -> None:
    s = decode_gps_raw_int(gps(vel=vel, cog=cog))
    assert isinstance(s, PositionSample)
    got = None if s.vel_north_mps is None else (s.vel_north_mps, s.vel_east_mps)
    assert got == expected
    assert (s.vel_north_mps is None) == (s.vel_east_mps is None)


@pytest.mark.parametrize(
    ("msg", "field"),
    [(gps(fix=2), "fix_type"), (gps(fix=0, lat_e7=0, lon_e7=0), "fix_type"),
     (gps(lat_e7=0, lon_e7=0), "lat"), (gps(vel=6000, cog=0), "vel"),
     (gps(cog=40000, vel=100), "cog")],
)
def test_gps_raw_int_rejections(msg: Any, field: str) -> None:
    rejected(decode_gps_raw_int(msg), field)


def test_gps_quality() -> None:
    assert decode_gps_quality(gps(fix=1, eph=150, sats=7)) == GpsQuality(1, 7, 1.5)
    assert decode_gps_quality(gps(eph=65535, sats=255)) == GpsQuality(3, None, None)


# -- ATTITUDE and VFR_HUD -----------------------------------------------------------------------

@pytest.mark.parametrize(
    ("yaw_ned", "enu"),
    [(0.0, math.pi / 2), (math.pi / 2, 0.0), (-math.pi / 2, math.pi), (math.pi, -math.pi / 2),
     (-3 * math.pi / 4, -3 * math.pi / 4), (math.pi / 4, math.pi / 4)],
)
def test_attitude_yaw_to_enu(yaw_ned: float, enu: float) -> None:
    s = decode_attitude(wire(mav.MAVLink_attitude_message(0, 0.0, 0.0, yaw_ned, 0.0, 0.0, 0.2)))
    assert isinstance(s, HeadingSample) and s.source == "ATTITUDE"
    assert math.remainder(s.heading_enu_rad - enu, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)
    # Turning clockwise (NED yaw rate > 0) is a negative ENU rate.
    assert s.yaw_rate_radps == pytest.approx(-0.2, abs=1e-6)


@pytest.mark.parametrize(
    ("yaw", "yawspeed", "field"),
    [(math.nan, 0.0, "yaw"), (math.inf, 0.0, "yaw"), (4.0, 0.0, "yaw"),
     (0.0, math.nan, "yawspeed"), (0.0, 40.0, "yawspeed")],
)
def test_attitude_rejections(yaw: float, yawspeed: float, field: str) -> None:
    msg = wire(mav.MAVLink_attitude_message(0, 0.0, 0.0, yaw, 0.0, 0.0, yawspeed))
    rejected(decode_attitude(msg), field)


def test_vfr_hud_heading() -> None:
    s = decode_vfr_hud(wire(mav.MAVLink_vfr_hud_message(0.0, 1.0, 180, 20, 0.0, 0.0)))
    assert isinstance(s, HeadingSample) and s.source == "VFR_HUD"
    assert s.heading_enu_rad == pytest.approx(-math.pi / 2)
    rejected(decode_vfr_hud(wire(mav.MAVLink_vfr_hud_message(0, 0, 400, 0, 0, 0))), "heading")


def test_wrong_messages_are_rejected_not_raised() -> None:
    heartbeat = wire(mav.MAVLink_heartbeat_message(11, 3, 0, 0, 0, 3))
    assert rejected(decode_attitude(heartbeat), "mavpackettype").value == "HEARTBEAT"
    assert rejected(decode_ais_vessel("not a message"), "message").value == "str"
    assert decode_message(heartbeat) == ()


def test_decode_message_dispatch() -> None:
    kinds = [type(s).__name__ for s in decode_message(gpi(vx=100, hdg=9000))]
    assert kinds == ["PositionSample", "HeadingSample"]
    kinds = [type(s).__name__ for s in decode_message(gps(fix=1))]
    assert kinds == ["GpsQuality", "Rejected"]


# -- AIS_VESSEL -----------------------------------------------------------------------------------

def test_ais_vessel_fields() -> None:
    s = decode_ais_vessel(ais(turn_rate=-50, flags=F["AIS_FLAGS_VALID_COG"]
                              | F["AIS_FLAGS_VALID_VELOCITY"] | F["AIS_FLAGS_VALID_TURN_RATE"]
                              | F["AIS_FLAGS_VALID_DIMENSIONS"] | F["AIS_FLAGS_VALID_NAME"]
                              | F["AIS_FLAGS_POSITION_ACCURACY"], navigational_status=7,
                              tslc=12, callsign=b"X"))
    assert isinstance(s, AisSample)
    assert s.mmsi == 235000001
    assert (s.lat_deg, s.lon_deg) == pytest.approx((50.78, -1.2))
    assert s.cog_enu_rad == pytest.approx(0.0) and s.heading_enu_rad == pytest.approx(0.0)
    assert s.speed_mps == pytest.approx(2.5)
    assert s.turn_rate_radps == pytest.approx(math.radians(0.5))  # 0.5 deg/s to port
    assert (s.length_m, s.beam_m) == (12.0, 4.0)
    assert (s.name, s.callsign) == ("HEAD ON", "")  # callsign flag not set
    assert (s.nav_status, s.tslc_s, s.vessel_type, s.position_accurate) == (7, 12.0, 37, True)


@pytest.mark.parametrize(
    ("over", "attr", "expected"),
    [
        ({"COG": 36000}, "cog_enu_rad", None),
        ({"flags": F["AIS_FLAGS_VALID_VELOCITY"]}, "cog_enu_rad", None),
        ({"heading": 36000}, "heading_enu_rad", None),
        ({"heading": 51100}, "heading_enu_rad", None),
        ({"flags": F["AIS_FLAGS_VALID_COG"]}, "speed_mps", None),
        ({"flags": F["AIS_FLAGS_VALID_TURN_RATE"] | F["AIS_FLAGS_TURN_RATE_SIGN_ONLY"],
          "turn_rate": 1}, "turn_rate_radps", None),
        ({"flags": F["AIS_FLAGS_VALID_TURN_RATE"], "turn_rate": -128}, "turn_rate_radps", None),
        ({"flags": 0, "turn_rate": 30}, "turn_rate_radps", None),
        ({"flags": F["AIS_FLAGS_VALID_NAME"]}, "length_m", None),
        ({"flags": F["AIS_FLAGS_VALID_DIMENSIONS"], "dimension_port": 0,
          "dimension_starboard": 0}, "beam_m", None),
        ({"flags": 0}, "name", ""),
        ({"name": b"TUG@@@@", "flags": F["AIS_FLAGS_VALID_NAME"]}, "name", "TUG"),
        ({"navigational_status": 40}, "nav_status", 15),
    ],
)
def test_ais_not_available_values(over: dict[str, Any], attr: str, expected: Any) -> None:
    s = decode_ais_vessel(ais(**over))
    assert isinstance(s, AisSample), s
    assert getattr(s, attr) == expected


@pytest.mark.parametrize(
    ("over", "field", "words"),
    [
        ({"lat": 910000000}, "lat", "not available"),
        ({"lon": 1810000000}, "lon", "not available"),
        ({"lat": 0, "lon": 0}, "lat", "no position fix"),
        ({"MMSI": 0}, "MMSI", "MMSI"),
        ({"velocity": 4500}, "velocity", "not rescaled"),
        ({"flags": F["AIS_FLAGS_VALID_VELOCITY"] | F["AIS_FLAGS_HIGH_VELOCITY"],
          "velocity": 5257}, "velocity", "high-velocity"),
    ],
)
def test_ais_rejections(over: dict[str, Any], field: str, words: str) -> None:
    assert words in rejected(decode_ais_vessel(ais(**over)), field).reason


def test_ardupilot_style_ais_vessel_round_trip() -> None:
    """A report quantised and packed the way ArduPilot's AP_AIS does decodes to the truth."""
    report = SimpleNamespace(
        mmsi=211000042, lat_deg=54.3612345, lon_deg=10.1798765, cog_rad=math.radians(200.0),
        sog_mps=3.0, heading_rad=math.radians(203.0), turn_rate_radps=math.radians(1.0),
        length_m=25.0, beam_m=7.0, name="Ferry down", callsign="DFER", nav_status=0,
        ship_type=60,
    )
    msg = wire(vessel_info(report, now_s=100.0).message(now_s=104.0))
    s = decode_ais_vessel(msg)
    assert isinstance(s, AisSample)
    assert s.mmsi == 211000042
    assert s.lat_deg == pytest.approx(54.3612345, abs=1 / 600000)  # 1/10000 minute of arc
    assert s.lon_deg == pytest.approx(10.1798765, abs=1 / 600000)
    assert s.speed_mps == pytest.approx(3.0, abs=0.06 * KNOT_MPS)
    assert s.cog_enu_rad == pytest.approx(math.radians(90.0 - 200.0), abs=math.radians(0.06))
    assert s.heading_enu_rad == pytest.approx(math.radians(90.0 - 203.0), abs=1e-9)
    # 1 deg/s to starboard (clockwise, AIS +) is a negative ENU rate; AIS ROT is coarse.
    assert s.turn_rate_radps is not None
    assert s.turn_rate_radps == pytest.approx(-math.radians(1.0), rel=0.05)
    assert (s.length_m, s.beam_m) == pytest.approx((25.0, 7.0), abs=1.0)  # whole-metre halves
    assert (s.name, s.callsign, s.vessel_type, s.tslc_s) == ("FERRY DOWN", "DFER", 60, 4.0)


def test_real_ardurover_ais_from_the_tlog() -> None:
    """Fields as ArduPilot's SIM_AIS + AP_AIS sent them (flags 20 and 2068, from the tlog)."""
    s = decode_ais_vessel(wire(mav.MAVLink_ais_vessel_message(
        844760827, 507618980, -10924866, 0, 22500, 354, 0, 0, 0, 0, 0, 0, 0, b"", b"", 0, 20)))
    assert isinstance(s, AisSample)
    assert s.cog_enu_rad is None and s.speed_mps == pytest.approx(3.54)
    assert s.heading_enu_rad == pytest.approx(math.radians(90 - 225))
    assert s.length_m is None and s.turn_rate_radps == 0.0
    s = decode_ais_vessel(wire(mav.MAVLink_ais_vessel_message(
        771412888, 507691947, -10799816, 0, 5000, 97, 0, 0, 70, 431, 511, 17, 0, b"D", b"", 0,
        2068)))
    assert isinstance(s, AisSample)
    assert s.length_m is None and s.callsign == "D" and s.name == ""


@pytest.mark.parametrize(
    ("over", "field"),
    [
        ({"dimension_bow": 65535}, "dimension_bow"),
        ({"dimension_stern": 512}, "dimension_stern"),
        ({"dimension_port": 64}, "dimension_port"),
        ({"dimension_starboard": 255}, "dimension_starboard"),
    ],
)
def test_ais_dimensions_beyond_what_ais_can_carry_are_rejected(over: dict[str, Any],
                                                               field: str) -> None:
    """65535 m made a 131 km contact: AIS carries <= 511 m fore/aft, <= 63 m abeam."""
    r = rejected(decode_ais_vessel(ais(**over)), field)
    assert "outside" in r.reason


def test_the_largest_ais_dimensions_are_still_accepted() -> None:
    s = decode_ais_vessel(ais(dimension_bow=511, dimension_stern=511, dimension_port=63,
                              dimension_starboard=63))
    assert isinstance(s, AisSample) and (s.length_m, s.beam_m) == (1022.0, 126.0)


def test_home_position_is_range_checked() -> None:
    from papf_companion.estimation.decode import decode_home_position

    def home(lat_e7: int, lon_e7: int) -> Any:
        return wire(mav.MAVLink_home_position_message(lat_e7, lon_e7, 0, 0, 0, 0,
                                                      [1, 0, 0, 0], 0, 0, 0))

    assert decode_home_position(home(507800000, -12000000)) == pytest.approx((50.78, -1.2))
    rejected(decode_home_position(home(950000000, 0)), "latitude")
    rejected(decode_home_position(home(0, 0)), "latitude")
