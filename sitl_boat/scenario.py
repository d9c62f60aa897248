"""The YAML scenario file, validated once at load into frozen dataclasses.

Every mistake in a file is a :class:`ScenarioError` whose message names the file and line, the
key path (``traffic[1].speed_mps``), the bad value, what is allowed and how to fix it, so a user
never has to read these modules to correct a scenario. Degrees appear only here, at the YAML edge;
everything handed on is in radians and metres (local ENU about ``home``).

See docs/sitl_boat_world.md for the file format, key by key. The parts: reading the YAML with
line numbers and checking values (sitl_boat.scenario_check), the obstacles, chart and traffic
sections (sitl_boat.scenario_objects); this module holds the Scenario and the other sections.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from sitl_boat.dynamics import BoatParams
from sitl_boat.environment import EnvironmentParams
from sitl_boat.geodesy import LocalFrame
from sitl_boat.scenario_check import Checker, ScenarioError, load_yaml
from sitl_boat.scenario_objects import (
    CIRCLE_QUAD_SEGMENTS,
    read_chart_obstacles,
    read_obstacles,
    read_traffic,
    unique_names,
)
from sitl_boat.traffic import VesselSpec
from sitl_boat.truth import Obstacle, TruthConfig

__all__ = ["CIRCLE_QUAD_SEGMENTS", "DEFAULT_HOME", "Home", "Scenario", "ScenarioError",
           "SensorParams", "Start", "default_scenario", "load_scenario", "scenario_from_dict"]

_PARAM_NAME = re.compile(r"^[A-Z][A-Z0-9_]{0,15}$")


@dataclass(frozen=True, slots=True)
class Home:
    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0
    heading_deg: float = 0.0


@dataclass(frozen=True, slots=True)
class Start:
    """Initial own-ship pose in local metres (lat/lon in the file is converted at load)."""

    x_m: float = 0.0
    y_m: float = 0.0
    heading_rad: float = 0.0
    speed_mps: float = 0.0


@dataclass(frozen=True, slots=True)
class SensorParams:
    """GPS receiver behaviour other than its noise (noise lives in EnvironmentParams)."""

    gps_lock_time_s: float = 10.0
    """Simulated seconds from start until the GPS reports a 3-D fix (ArduRover's SITL: ~10)."""
    gps_rate_hz: float = 5.0
    """How often a new GPS / compass sample is drawn."""


@dataclass(frozen=True, slots=True)
class Scenario:
    name: str
    home: Home
    start: Start
    obstacles: tuple[Obstacle, ...] = ()
    traffic: tuple[VesselSpec, ...] = ()
    environment: EnvironmentParams = field(default_factory=EnvironmentParams)
    sensors: SensorParams = field(default_factory=SensorParams)
    boat: BoatParams = field(default_factory=BoatParams)
    params: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    """Autopilot parameter overrides (e.g. WP_SPEED), passed through unvalidated by name."""
    truth: TruthConfig = field(default_factory=TruthConfig)
    nmea_out: str | None = None
    """`udp:HOST:PORT`: also send the traffic's AIS reports there as NMEA AIVDM."""
    source: str = "<default>"
    """The file it came from."""

    @property
    def seed(self) -> int:
        return self.environment.seed

    @property
    def frame(self) -> LocalFrame:
        """The local frame about home (built once per home point: its fit takes ~3 ms)."""
        return _frame_for(self.home.lat_deg, self.home.lon_deg, self.home.alt_m)


@functools.lru_cache(maxsize=32)
def _frame_for(lat_deg: float, lon_deg: float, alt_m: float) -> LocalFrame:
    return LocalFrame(lat_deg, lon_deg, alt_m)


DEFAULT_HOME = Home(lat_deg=50.7800, lon_deg=-1.2000, alt_m=0.0, heading_deg=0.0)
"""Open water in the Solent between Cowes and Portsmouth."""


def default_scenario() -> Scenario:
    """Open water, no obstacles, no traffic, calm, default boat."""
    return Scenario(name="default", home=DEFAULT_HOME,
                    start=Start(heading_rad=math.radians(DEFAULT_HOME.heading_deg)))


# --------------------------------------------------------------------------------------------
# Sections (obstacles, chart and traffic: sitl_boat.scenario_objects)
# --------------------------------------------------------------------------------------------

_TOP_KEYS = {
    "name": "scenario name", "description": "free text", "home": "home point",
    "start": "own-ship start", "obstacles": "static obstacles", "traffic": "AIS vessels",
    "environment": "current, wind, noise", "sensors": "GPS lock and rate",
    "boat": "BoatParams overrides", "params": "autopilot parameters", "truth": "truth log",
    "task": "the companion's goals (read by papf-companion demo; the simulator ignores it)",
    "chart": "a GeoJSON chart of further obstacles",
    "channels": "narrow channels for the companion's rule 9 (the simulator ignores them)",
    "nmea_out": "udp:HOST:PORT for the traffic as NMEA AIVDM",
}


def _home(chk: Checker, raw: Any) -> Home:
    if raw is None:
        raise chk.fail("home", "required section is missing",
                       "add 'home: {lat_deg: .., lon_deg: .., alt_m: 0, heading_deg: 0}'")
    d = chk.mapping(raw, "home", {"lat_deg": "", "lon_deg": "", "alt_m": "", "heading_deg": ""})
    return Home(
        lat_deg=chk.number(d, "lat_deg", "home", lo=-89.0, hi=89.0, unit="degrees north"),
        lon_deg=chk.number(d, "lon_deg", "home", lo=-180.0, hi=180.0, unit="degrees east"),
        alt_m=chk.number(d, "alt_m", "home", lo=-500.0, hi=9000.0, unit="m above WGS84",
                         default=0.0),
        heading_deg=chk.number(d, "heading_deg", "home", lo=0.0, hi=360.0, hi_open=True,
                               unit="degrees, compass", default=0.0),
    )


def _start(chk: Checker, raw: Any, home: Home, frame: LocalFrame) -> Start:
    d = chk.mapping(raw, "start", {"x_m": "", "y_m": "", "lat_deg": "", "lon_deg": "",
                                   "heading_deg": "", "speed_mps": ""})
    has_xy = "x_m" in d or "y_m" in d
    has_ll = "lat_deg" in d or "lon_deg" in d
    if has_xy and has_ll:
        raise chk.fail("start", "gives both x_m/y_m and lat_deg/lon_deg",
                       "give the start either in local metres or in lat/lon, not both")
    if has_ll:
        lat = chk.number(d, "lat_deg", "start", lo=-90.0, hi=90.0, unit="degrees north")
        lon = chk.number(d, "lon_deg", "start", lo=-180.0, hi=180.0, unit="degrees east")
        x, y = frame.to_local_xy(lat, lon)
    else:
        x = chk.number(d, "x_m", "start", lo=-1e5, hi=1e5, unit="m east of home", default=0.0)
        y = chk.number(d, "y_m", "start", lo=-1e5, hi=1e5, unit="m north of home", default=0.0)
    hdg = chk.number(d, "heading_deg", "start", lo=0.0, hi=360.0, hi_open=True,
                     unit="degrees, compass", default=home.heading_deg)
    speed = chk.number(d, "speed_mps", "start", lo=0.0, hi=20.0, unit="m/s", default=0.0)
    return Start(x_m=x, y_m=y, heading_rad=math.radians(hdg), speed_mps=speed)


def _environment(chk: Checker, raw: Any) -> EnvironmentParams:
    p = "environment"
    d = chk.mapping(raw, p, {
        "current_east_mps": "", "current_north_mps": "", "current_variation_mps": "",
        "current_variation_period_s": "", "wind": "", "gps_noise_std_m": "",
        "gps_walk_std_mps": "", "gps_walk_max_m": "", "gps_vel_noise_std_mps": "",
        "compass_noise_std_deg": "", "seed": ""})
    wind = chk.mapping(d.get("wind"), f"{p}.wind", {"speed_mps": "", "from_deg": ""})
    dflt = EnvironmentParams()
    env = EnvironmentParams(
        current_east_mps=chk.number(d, "current_east_mps", p, lo=-5.0, hi=5.0, unit="m/s",
                                    default=0.0),
        current_north_mps=chk.number(d, "current_north_mps", p, lo=-5.0, hi=5.0, unit="m/s",
                                     default=0.0),
        current_variation_mps=chk.number(d, "current_variation_mps", p, lo=0.0, hi=5.0,
                                         unit="m/s", default=0.0),
        current_variation_period_s=chk.number(d, "current_variation_period_s", p, lo=1.0,
                                              hi=1e6, unit="s",
                                              default=dflt.current_variation_period_s),
        wind_speed_mps=chk.number(wind, "speed_mps", f"{p}.wind", lo=0.0, hi=60.0, unit="m/s",
                                  default=0.0),
        wind_from_deg=chk.number(wind, "from_deg", f"{p}.wind", lo=0.0, hi=360.0, hi_open=True,
                                 unit="degrees, compass, direction the wind blows from",
                                 default=0.0),
        gps_pos_noise_std_m=chk.number(d, "gps_noise_std_m", p, lo=0.0, hi=50.0, unit="m",
                                       default=dflt.gps_pos_noise_std_m),
        gps_pos_walk_std_mps=chk.number(d, "gps_walk_std_mps", p, lo=0.0, hi=5.0,
                                        unit="m/sqrt(s)", default=dflt.gps_pos_walk_std_mps),
        gps_pos_walk_max_m=chk.number(d, "gps_walk_max_m", p, lo=0.0, hi=100.0, unit="m",
                                      default=dflt.gps_pos_walk_max_m),
        gps_vel_noise_std_mps=chk.number(d, "gps_vel_noise_std_mps", p, lo=0.0, hi=5.0,
                                         unit="m/s", default=dflt.gps_vel_noise_std_mps),
        compass_noise_std_deg=chk.number(d, "compass_noise_std_deg", p, lo=0.0, hi=30.0,
                                         unit="degrees", default=dflt.compass_noise_std_deg),
        seed=chk.integer(d, "seed", p, lo=0, hi=2**63 - 1, default=0, what="a seed >= 0"),
    )
    return env


def _sensors(chk: Checker, raw: Any) -> SensorParams:
    p = "sensors"
    d = chk.mapping(raw, p, {"gps_lock_time_s": "", "gps_rate_hz": ""})
    dflt = SensorParams()
    return SensorParams(
        gps_lock_time_s=chk.number(d, "gps_lock_time_s", p, lo=0.0, hi=3600.0, unit="s",
                                   default=dflt.gps_lock_time_s),
        gps_rate_hz=chk.number(d, "gps_rate_hz", p, lo=0.0, lo_open=True, hi=50.0, unit="Hz",
                               default=dflt.gps_rate_hz),
    )


# YAML key -> (BoatParams field, lo, hi, unit, to_si)
_BOAT_KEYS: dict[str, tuple[str, float, float, str, float]] = {
    "top_speed_mps": ("top_speed_mps", 0.1, 20.0, "m/s", 1.0),
    "max_accel_mps2": ("max_accel_mps2", 0.01, 5.0, "m/s^2", 1.0),
    "linear_drag_fraction": ("linear_drag_fraction", 0.0, 1.0, "fraction", 1.0),
    "reverse_thrust_ratio": ("reverse_thrust_ratio", 0.0, 1.0, "fraction", 1.0),
    "max_turn_rate_degps": ("max_turn_rate_radps", 1.0, 180.0, "degrees/s", math.pi / 180.0),
    "yaw_time_constant_s": ("yaw_time_constant_s", 0.05, 20.0, "s", 1.0),
    "steer_full_speed_mps": ("steer_full_speed_mps", 0.05, 20.0, "m/s", 1.0),
    "sway_drift_coeff_s": ("sway_drift_coeff_s", 0.0, 2.0, "s", 1.0),
    "sway_time_constant_s": ("sway_time_constant_s", 0.05, 20.0, "s", 1.0),
    "wind_drift_coeff": ("wind_drift_coeff", 0.0, 0.2, "fraction of wind speed", 1.0),
    "length_m": ("length_m", 0.2, 50.0, "m", 1.0),
    "beam_m": ("beam_m", 0.1, 20.0, "m", 1.0),
}


def _boat(chk: Checker, raw: Any) -> BoatParams:
    d = chk.mapping(raw, "boat", dict.fromkeys(_BOAT_KEYS, ""))
    kwargs = {}
    for key, (fld, lo, hi, unit, to_si) in _BOAT_KEYS.items():
        if key in d:
            kwargs[fld] = chk.number(d, key, "boat", lo=lo, hi=hi, unit=unit) * to_si
    return BoatParams(**kwargs)


def _params(chk: Checker, raw: Any) -> Mapping[str, float]:
    if raw is None:
        return MappingProxyType({})
    if not isinstance(raw, dict):
        raise chk.fail("params", f"expected a mapping NAME: value, got {raw!r}",
                       "write e.g. 'params: {WP_SPEED: 2.0}'")
    out: dict[str, float] = {}
    for key in raw:
        if not isinstance(key, str) or not _PARAM_NAME.match(key):
            raise chk.fail(f"params.{key}", f"{key!r} is not a parameter name",
                           "use the autopilot's upper-case name of at most 16 characters, "
                           "e.g. WP_SPEED")
        out[key] = chk.number(raw, key, "params", lo=-1e7, hi=1e7, unit="parameter units")
    return MappingProxyType(out)


def _truth(chk: Checker, raw: Any) -> TruthConfig:
    d = chk.mapping(raw, "truth", {"rate_hz": "", "near_miss_m": "", "check_rate_hz": ""})
    dflt = TruthConfig()
    near = chk.number(d, "near_miss_m", "truth", lo=0.0, hi=1000.0, unit="m",
                      default=dflt.near_miss_m)
    return TruthConfig(
        rate_hz=chk.number(d, "rate_hz", "truth", lo=0.0, lo_open=True, hi=100.0, unit="Hz",
                           default=dflt.rate_hz),
        near_miss_m=near,
        check_rate_hz=chk.number(d, "check_rate_hz", "truth", lo=0.0, lo_open=True, hi=100.0,
                                 unit="Hz", default=dflt.check_rate_hz),
        exact_within_m=max(dflt.exact_within_m, near + dflt.hysteresis_m + 10.0),
    )


# --------------------------------------------------------------------------------------------
# Entry points
# --------------------------------------------------------------------------------------------

def _nmea_out(chk: Checker, raw: Any) -> str | None:
    if raw is None:
        return None
    from sitl_boat.link import EndpointError, parse_endpoint

    try:
        ep = parse_endpoint(str(raw)) if isinstance(raw, str) else None
    except EndpointError as exc:
        raise chk.fail("nmea_out", str(exc), "write e.g. 'nmea_out: udp:127.0.0.1:10110'") \
            from None
    if ep is None or ep.kind != "udp":
        raise chk.fail("nmea_out", f"expected udp:HOST:PORT, got {raw!r}",
                       "write e.g. 'nmea_out: udp:127.0.0.1:10110'")
    return str(raw)


def scenario_from_dict(data: Any, source: str = "<dict>",
                       lines: Mapping[str, int] | None = None) -> Scenario:
    """Validate already-parsed scenario data (what the YAML file holds)."""
    chk = Checker(source, lines or {})
    d = chk.mapping(data, "", _TOP_KEYS)
    home = _home(chk, d.get("home"))
    frame = _frame_for(home.lat_deg, home.lon_deg, home.alt_m)
    env = _environment(chk, d.get("environment"))
    try:
        boat = _boat(chk, d.get("boat"))
    except ValueError as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise chk.fail("boat", str(exc), "adjust the boat parameters") from None
    return Scenario(
        name=chk.string(d, "name", "", max_len=100, default=Path(source).stem),
        home=home,
        start=_start(chk, d.get("start"), home, frame),
        obstacles=unique_names(chk, read_obstacles(chk, d.get("obstacles"), frame)
                               + read_chart_obstacles(chk, d.get("chart"), frame, source)),
        traffic=read_traffic(chk, d.get("traffic"), frame),
        environment=env,
        sensors=_sensors(chk, d.get("sensors")),
        boat=boat,
        params=_params(chk, d.get("params")),
        truth=_truth(chk, d.get("truth")),
        nmea_out=_nmea_out(chk, d.get("nmea_out")),
        source=source,
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file."""
    p = Path(path)
    source = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read the scenario file ({exc.strerror}). "
                            f"Fix: check the path.") from None
    data, lines = load_yaml(text, source)
    return scenario_from_dict(data, source, lines)
