"""The service configuration (config/service.yaml): validated once, at load, into frozen types.

Every problem is a ConfigError naming the file, the key path, its line and the fix, so
`papf-companion check-config FILE` and `papf-companion run` fail the same way (exit 2).
Relative paths in the file (`chart.file`, `logs.dir`) are relative to the file's own folder,
so a config and its chart can move together. docs/deploy.md documents every key.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shapely.geometry import Polygon

from papf_companion.chart.geojson import Area, GeoJsonOptions
from papf_companion.config.errors import ConfigError
from papf_companion.config.scenario import planner_params
from papf_companion.config.yamlio import Section, load_yaml
from papf_companion.hull import Hull
from papf_companion.mavlink.signing import SigningSetup
from papf_companion.planning import PlannerParams, Variant

COMMAND_KINDS = ("attitude", "velocity")
"""`attitude`: SET_ATTITUDE_TARGET (heading quaternion + thrust = speed / WP_SPEED);
`velocity`: SET_POSITION_TARGET_GLOBAL_INT velocity + yaw."""
ENGAGEMENTS = ("wait", "takeover")
GUIDANCE_MODES = ("steer", "shadow")
"""steer: the service commands the vehicle; shadow: it plans, logs and tells the operator, but
never sends a target, a mode change or an arm command (first sea trials)."""
HOLD_CHOICES = ("hold", "none")
GOAL_SOURCES = ("config", "mission")
LIMIT_M = 1e6


@dataclass(frozen=True)
class ConnectionConfig:
    url: str = "tcp:127.0.0.1:5760"
    source_system: int = 1
    source_component: int = 191
    heartbeat_rate_hz: float = 1.0
    link_timeout_s: float = 3.0
    command_timeout_s: float = 1.0
    command_retries: int = 3
    signing_key_file: Path | None = None
    """MAVLink 2 signing key (64 hex digits or a MAVProxy passphrase; mode 600)."""
    signing_link_id: int = 0
    require_signed: bool = False
    """Ignore unsigned or wrongly signed frames from the vehicle (needs the key file)."""
    signing: SigningSetup | None = field(default=None, repr=False, compare=False)
    """The key read at load time, with the timestamp start; None without signing."""
    autopilot_component: int | None = 1
    """The autopilot's component id (ArduPilot: 1); None takes any component."""
    autopilot_any_firmware: bool = False
    """Take a non-ArduPilot autopilot (any MAV_AUTOPILOT but INVALID)."""

    @property
    def autopilot_ids(self) -> frozenset[int] | None:
        from papf_companion.mavlink.vehicle import ARDUPILOT_IDS

        return None if self.autopilot_any_firmware else ARDUPILOT_IDS


@dataclass(frozen=True)
class ClockConfig:
    time_scale: float = 1.0
    """Vehicle seconds per wall second: 1 on a real boat, the simulator's speed-up otherwise."""
    lockstep: bool = False
    """A simulator in lockstep (sitl-boat --lockstep): join its TIMESYNC handshake and run on
    vehicle time alone; never on a real vehicle."""
    silence_grace_s: float = 5.0
    """Lockstep: wall seconds of total silence before the clock runs on by itself. Longer than
    the simulator's lockstep budget (3 s), so a simulator waiting for another, late client
    never looks like a dead link."""


@dataclass(frozen=True)
class KeepUpConfig:
    """When the service counts itself behind, on the vehicle's clock."""

    max_telemetry_age_s: float = 0.5
    """A cycle acting on a position older than this is late (a `behind` event)."""
    max_target_interval_s: float = 1.0
    """Targets further apart than this while steering are a gap (a `behind` event)."""
    failsafe_gap_fraction: float = 0.5
    """A gap of this fraction of the guided timeout is a failsafe cause: the vehicle is about to
    stop on its own, so the service stops steering and holds rather than race it."""


@dataclass(frozen=True)
class TelemetryConfig:
    position_rate_hz: float = 5.0
    attitude_rate_hz: float = 10.0
    vfr_hud_rate_hz: float = 2.0
    gps_raw_rate_hz: float = 2.0
    ais: bool = True
    ais_rate_hz: float = 5.0


@dataclass(frozen=True)
class GuidanceConfig:
    mode: str = "steer"
    """One of GUIDANCE_MODES (`run --shadow` sets shadow)."""
    rate_hz: float = 5.0
    command: str = "attitude"
    engagement: str = "wait"
    arm: bool = True
    """Under `takeover`, also arm the vehicle (never under `wait`)."""
    arm_attempts: int = 5
    """Under `takeover`: arm commands the vehicle may refuse, although it reports itself
    armable, before the service leaves arming to the operator."""
    arm_retry_s: float = 2.0
    """Vehicle seconds after the first refusal before asking again; doubles each time."""
    arm_retry_max_s: float = 30.0
    """The longest wait between two arm attempts."""
    at_last_goal: str = "hold"
    on_exit: str = "hold"
    on_failsafe: str = "hold"
    max_estimate_age_s: float = 1.0
    """Own-ship position older than this (vehicle time) stops the steering."""
    max_heading_lag_rad: float = math.radians(30.0)
    """The planner's heading reference is re-anchored to the measured heading beyond this."""


@dataclass(frozen=True)
class Waypoint:
    """A goal in the file: lat/lon, or local metres about the origin."""

    acceptance_radius_m: float
    lat_deg: float | None = None
    lon_deg: float | None = None
    x_m: float | None = None
    y_m: float | None = None

    @property
    def is_local(self) -> bool:
        return self.x_m is not None


@dataclass(frozen=True)
class GoalsConfig:
    source: str = "config"
    acceptance_radius_m: float = 5.0
    waypoints: tuple[Waypoint, ...] = ()


@dataclass(frozen=True)
class ChartConfig:
    """Static obstacles, already in the service's local frame (metres about `origin`)."""

    names: tuple[str, ...] = ()
    polygons: tuple[Polygon, ...] = ()
    margin_m: float = 2.0
    """Static safety margin: outlines are grown by this before planning."""
    source: str = ""
    line_width_m: float = 4.0
    """GeoJSON: full width of a LineString feature without its own `width_m`."""
    point_radius_m: float = 2.0
    """GeoJSON: radius of a Point feature without its own `radius_m`."""
    simplify_tolerance_m: float = 0.5
    """GeoJSON: simplified outlines stay within this of the drawn ones (<= margin_m)."""
    area: Area | None = None
    """GeoJSON: the area of operation; None keeps everything."""
    query_range_m: float | None = None
    """Obstacles within this of the boat are planned on (None: planner_range_m(planner))."""
    warnings: tuple[str, ...] = ()
    """What the chart reader repaired (invalid outlines, filled holes)."""


@dataclass(frozen=True)
class LogsConfig:
    dir: Path | None = None
    tlog: bool = True
    events: bool = True
    estimate_every_s: float = 1.0
    """An `estimate` event at most this often (planner outputs are logged every cycle)."""
    plan_every_s: float = 0.0
    """A `plan` event at most this often (0: every cycle; they are 93 % of the log)."""
    max_mb: float = 256.0
    """Size at which a log file rotates (to NAME.1, NAME.2, ...)."""
    keep: int = 5
    """Earlier files kept per log: the budget is (keep + 1) x max_mb per log."""

    @property
    def max_bytes(self) -> int:
        return int(self.max_mb * 1024 * 1024)


@dataclass(frozen=True)
class NmeaConfig:
    """An NMEA 0183 AIS feed besides AIS_VESSEL (`contacts.nmea`, `contacts.own_mmsi`)."""

    url: str | None = None
    """`udp:HOST:PORT` or `/dev/DEVICE[:BAUD]`; None: no NMEA feed."""
    own_mmsi: int | None = None
    """The own ship's MMSI, never a contact (else learned from the feed's AIVDO)."""


@dataclass(frozen=True)
class ServiceConfig:
    connection: ConnectionConfig = field(default_factory=ConnectionConfig)
    clock: ClockConfig = field(default_factory=ClockConfig)
    keepup: KeepUpConfig = field(default_factory=KeepUpConfig)
    telemetry: TelemetryConfig = field(default_factory=TelemetryConfig)
    guidance: GuidanceConfig = field(default_factory=GuidanceConfig)
    goals: GoalsConfig = field(default_factory=GoalsConfig)
    origin: tuple[float, float] | None = None
    chart: ChartConfig = field(default_factory=ChartConfig)
    hull: Hull = field(default_factory=Hull)
    """The own hull (papf_companion.hull.Hull): size and GPS antenna offset."""
    planner: PlannerParams = field(default_factory=PlannerParams)
    contacts: dict[str, float] = field(default_factory=dict)
    """Overrides for the moving-obstacle parameters (MovingParams field -> value)."""
    contact_tracking: dict[str, float] = field(default_factory=dict)
    """Overrides for the contact tracker (ContactParams field -> value)."""
    ais_watch: dict[str, float] = field(default_factory=dict)
    """Overrides for the starved-AIS watch (AisRateParams field -> value)."""
    filter: dict[str, float] = field(default_factory=dict)
    """Overrides for the own-ship filter (OwnShipFilterParams field -> value)."""
    logs: LogsConfig = field(default_factory=LogsConfig)
    source: str = ""
    nmea: NmeaConfig = field(default_factory=NmeaConfig)


def _rate(sec: Section, key: str, default: float, low: float = 0.0, high: float = 50.0) -> float:
    return sec.number(key, default, min_value=low, max_value=high, min_exclusive=low == 0.0)


def _signing(sec: Section, base: Path) -> tuple[Path | None, int, bool, SigningSetup | None]:
    import time

    from papf_companion.mavlink.signing import SigningKeyError, read_key_file, signing_timestamp

    raw = sec.text("signing_key_file", "") if sec.has("signing_key_file") else ""
    path = None if not raw else (Path(raw) if Path(raw).is_absolute() else base / raw)
    link_id = sec.integer("signing_link_id", 0, min_value=0, max_value=255)
    require = sec.boolean("require_signed", False)
    if path is None:
        if require:
            sec.fail("require_signed", "needs a key", "set connection.signing_key_file")
        return None, link_id, require, None
    try:
        key = read_key_file(path)
    except SigningKeyError as exc:
        sec.fail("signing_key_file", str(exc), "see docs/deploy.md, MAVLink 2 signing")
    setup = SigningSetup(key, link_id, signing_timestamp(time.time()), require)
    return path, link_id, require, setup


def _connection(sec: Section | None, base: Path) -> ConnectionConfig:
    if sec is None:
        return ConnectionConfig()
    d = ConnectionConfig()
    url = sec.text("url", d.url)
    _check_url(sec, "url", url)
    key_file, link_id, require, setup = _signing(sec, base)
    component = sec.integer("autopilot_component", 1, min_value=0, max_value=255)
    out = ConnectionConfig(
        url=url,
        source_system=sec.integer("source_system", d.source_system, min_value=1, max_value=255),
        source_component=sec.integer(
            "source_component", d.source_component, min_value=1, max_value=255
        ),
        heartbeat_rate_hz=_rate(sec, "heartbeat_rate_hz", d.heartbeat_rate_hz, high=10.0),
        link_timeout_s=sec.number(
            "link_timeout_s", d.link_timeout_s, min_value=0.5, max_value=60.0
        ),
        command_timeout_s=sec.number(
            "command_timeout_s", d.command_timeout_s, min_value=0.1, max_value=30.0
        ),
        command_retries=sec.integer("command_retries", d.command_retries, max_value=20),
        signing_key_file=key_file,
        signing_link_id=link_id,
        require_signed=require,
        signing=setup,
        autopilot_component=component or None,
        autopilot_any_firmware=sec.boolean("autopilot_any_firmware", False),
    )
    sec.done()
    return out


def _url_problem(url: str) -> str | None:
    """Why `url` is not a connection URL, or None."""
    from papf_companion.mavlink.urls import parse_url

    try:
        parse_url(url)
    except ValueError as exc:
        return str(exc)
    return None


def _check_url(sec: Section, key: str, url: str) -> None:
    problem = _url_problem(url)
    if problem is not None:
        sec.fail(key, problem)


def _clock(sec: Section | None) -> ClockConfig:
    if sec is None:
        return ClockConfig()
    d = ClockConfig()
    out = ClockConfig(
        sec.number("time_scale", d.time_scale, min_value=0.0, min_exclusive=True,
                   max_value=1000.0),
        lockstep=sec.boolean("lockstep", d.lockstep),
        silence_grace_s=sec.number("silence_grace_s", d.silence_grace_s, min_value=0.1,
                                   max_value=60.0),
    )
    sec.done()
    return out


def _keepup(sec: Section | None, period_s: float) -> KeepUpConfig:
    """The keep-up limits; the default target interval is at least two guidance periods."""
    d = KeepUpConfig()
    interval_s = max(d.max_target_interval_s, 2.0 * period_s)
    if sec is None:
        return dataclasses.replace(d, max_target_interval_s=interval_s)
    out = KeepUpConfig(
        max_telemetry_age_s=sec.number("max_telemetry_age_s", d.max_telemetry_age_s,
                                       min_value=0.01, max_value=10.0),
        max_target_interval_s=sec.number("max_target_interval_s", interval_s,
                                         min_value=0.05, max_value=10.0),
        failsafe_gap_fraction=sec.number("failsafe_gap_fraction", d.failsafe_gap_fraction,
                                         min_value=0.05, max_value=1.0),
    )
    sec.done()
    return out


def _telemetry(sec: Section | None) -> TelemetryConfig:
    if sec is None:
        return TelemetryConfig()
    d = TelemetryConfig()
    out = TelemetryConfig(
        position_rate_hz=_rate(sec, "position_rate_hz", d.position_rate_hz),
        attitude_rate_hz=_rate(sec, "attitude_rate_hz", d.attitude_rate_hz),
        vfr_hud_rate_hz=_rate(sec, "vfr_hud_rate_hz", d.vfr_hud_rate_hz),
        gps_raw_rate_hz=_rate(sec, "gps_raw_rate_hz", d.gps_raw_rate_hz),
        ais=sec.boolean("ais", d.ais),
        ais_rate_hz=_rate(sec, "ais_rate_hz", d.ais_rate_hz),
    )
    sec.done()
    return out


def _guidance(sec: Section | None) -> GuidanceConfig:
    if sec is None:
        return GuidanceConfig()
    d = GuidanceConfig()
    out = GuidanceConfig(
        mode=sec.text("mode", d.mode, GUIDANCE_MODES),
        rate_hz=sec.number("rate_hz", d.rate_hz, min_value=1.0, max_value=20.0),
        command=sec.text("command", d.command, COMMAND_KINDS),
        engagement=sec.text("engagement", d.engagement, ENGAGEMENTS),
        arm=sec.boolean("arm", d.arm),
        arm_attempts=sec.integer("arm_attempts", d.arm_attempts, min_value=1, max_value=100),
        arm_retry_s=sec.number("arm_retry_s", d.arm_retry_s, min_value=0.5, max_value=300.0),
        arm_retry_max_s=sec.number("arm_retry_max_s", d.arm_retry_max_s, min_value=0.5,
                                   max_value=3600.0),
        at_last_goal=sec.text("at_last_goal", d.at_last_goal, HOLD_CHOICES),
        on_exit=sec.text("on_exit", d.on_exit, HOLD_CHOICES),
        on_failsafe=sec.text("on_failsafe", d.on_failsafe, HOLD_CHOICES),
        max_estimate_age_s=sec.number(
            "max_estimate_age_s", d.max_estimate_age_s, min_value=0.1, max_value=10.0
        ),
        max_heading_lag_rad=math.radians(
            sec.number("max_heading_lag_deg", math.degrees(d.max_heading_lag_rad),
                       min_value=1.0, max_value=180.0)
        ),
    )
    if out.mode == "shadow" and out.engagement == "takeover":
        sec.fail("engagement", "takeover changes the mode and arms, which shadow mode never does",
                 "use engagement: wait with mode: shadow (or mode: steer to take over)")
    if out.arm_retry_max_s < out.arm_retry_s:
        sec.fail("arm_retry_max_s", f"{out.arm_retry_max_s:g} s is shorter than arm_retry_s "
                 f"{out.arm_retry_s:g} s", "make the longest back-off at least the first")
    sec.done()
    return out


def _waypoint(path: str, item: Any, file: str, lines: Mapping[str, int],
              default_radius_m: float) -> Waypoint:
    sec = Section(item, path, file, lines)
    radius = sec.number("acceptance_radius_m", default_radius_m, min_value=0.0,
                        min_exclusive=True, max_value=1e4)
    has_ll = sec.has("lat_deg") or sec.has("lon_deg")
    has_xy = sec.has("x_m") or sec.has("y_m")
    if has_ll == has_xy:
        sec.fail("", "needs either lat_deg + lon_deg or x_m + y_m",
                 "give a waypoint in WGS84 degrees or in local metres, not both")
    if has_ll:
        wp = Waypoint(radius,
                      lat_deg=sec.number("lat_deg", min_value=-90.0, max_value=90.0),
                      lon_deg=sec.number("lon_deg", min_value=-180.0, max_value=180.0))
    else:
        wp = Waypoint(radius,
                      x_m=sec.number("x_m", min_value=-LIMIT_M, max_value=LIMIT_M),
                      y_m=sec.number("y_m", min_value=-LIMIT_M, max_value=LIMIT_M))
    sec.done()
    return wp


def _goals(sec: Section | None, file: str, lines: Mapping[str, int]) -> GoalsConfig:
    if sec is None:  # a half-truncated file passed as "0 waypoints": say what is missing
        raise ConfigError(file, "goals", "no goal source: the file has no `goals` section",
                          "add `goals: {waypoints: [...]}` or `goals: {source: mission}`")
    source = sec.text("source", "config", GOAL_SOURCES)
    radius = sec.number("acceptance_radius_m", 5.0, min_value=0.0, min_exclusive=True,
                        max_value=1e4)
    items = sec.items("waypoints", required=source == "config")
    if source == "config" and not items:
        sec.fail("waypoints", "is empty", "add at least one waypoint, or use `source: mission`")
    if source == "mission" and items:
        sec.fail("waypoints", "is given with `source: mission`",
                 "remove the waypoints or use `source: config`")
    wps = tuple(_waypoint(p, it, file, lines, radius) for p, it in items)
    sec.done()
    return GoalsConfig(source, radius, wps)


def _origin(sec: Section | None) -> tuple[float, float] | None:
    if sec is None:
        return None
    out = (sec.number("lat_deg", min_value=-89.0, max_value=89.0),
           sec.number("lon_deg", min_value=-180.0, max_value=180.0))
    sec.done()
    return out


def _chart(sec: Section | None, origin: tuple[float, float] | None, base: Path,
           file: str, lines: Mapping[str, int]) -> tuple[ChartConfig, tuple[float, float] | None]:
    """Obstacles from `chart.file` and/or inline `chart.obstacles`, in our local frame.

    The frame's origin is `origin:` when given, else the chart file's own origin (its
    `home:`). Obstacles of a chart file with another origin are carried over through WGS84.
    """
    from papf_companion.chart import is_geojson, load_chart, parse_obstacles
    from papf_companion.geodesy import LocalFrame

    if sec is None:
        return ChartConfig(), origin
    margin = sec.number("margin_m", ChartConfig.margin_m, min_value=0.0, max_value=1e3)
    options = _geojson_options(sec, margin)
    d = ChartConfig()
    query_range = (sec.number("query_range_m", min_value=1.0, max_value=1e5)
                   if sec.has("query_range_m") else d.query_range_m)
    names: list[str] = []
    polygons: list[Polygon] = []
    sources: list[str] = []
    warnings: tuple[str, ...] = ()
    if sec.has("file"):
        rel = sec.text("file")
        path = (base / rel) if not Path(rel).is_absolute() else Path(rel)
        if not path.is_file():
            sec.fail("file", f"no such file {str(path)!r}", "give a path relative to this file")
        if is_geojson(path) and origin is None:
            sec.fail("file", "is a GeoJSON chart, which has no origin for local metres",
                     "add `origin: {lat_deg, lon_deg}` at the top level")
        chart = load_chart(path, origin=origin, options=options)
        warnings = chart.warnings
        sources.append(str(path))
        if origin is None:
            origin = (chart.origin_lat_deg, chart.origin_lon_deg)
        same = math.isclose(origin[0], chart.origin_lat_deg, abs_tol=1e-9) and math.isclose(
            origin[1], chart.origin_lon_deg, abs_tol=1e-9)
        ours = LocalFrame(*origin)
        theirs = chart.frame()
        for name, poly in zip(chart.names, chart.polygons, strict=True):
            if not same:
                ring = [ours.to_local(*theirs.to_geodetic(x, y)) for x, y in poly.exterior.coords]
                poly = Polygon(ring)
            names.append(name)
            polygons.append(poly)
    if sec.has("obstacles"):
        if origin is None:
            sec.fail("obstacles", "needs an origin for its local coordinates",
                     "add `origin: {lat_deg, lon_deg}` at the top level or a `chart.file`")
        raw = sec.raw("obstacles")
        for name, poly in parse_obstacles(raw, sec.key_path("obstacles"), file, lines,
                                          LocalFrame(*origin)):
            names.append(name)
            polygons.append(poly)
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        sec.fail("obstacles", f"obstacle name {dupes[0]!r} appears twice",
                 "give every obstacle a unique name")
    sec.done()
    return ChartConfig(tuple(names), tuple(polygons), margin, ", ".join(sources),
                       options.line_width_m, options.point_radius_m,
                       options.simplify_tolerance_m, options.area, query_range,
                       warnings), origin


def _geojson_options(sec: Section, margin_m: float) -> GeoJsonOptions:
    """How a GeoJSON chart is read: buffer widths, simplification and the area."""
    d = ChartConfig()
    tolerance = sec.number("simplify_tolerance_m", min(d.simplify_tolerance_m, margin_m),
                           min_value=0.0, max_value=100.0)
    if tolerance > margin_m:
        sec.fail("simplify_tolerance_m", f"{tolerance:g} m exceeds margin_m {margin_m:g} m: a "
                 "simplified outline could cut into the real one by more than the margin",
                 "keep simplify_tolerance_m <= margin_m")
    area = None
    asec = sec.section("area", required=False)
    if asec is not None:
        values = (asec.number("south_deg", min_value=-90.0, max_value=90.0),
                  asec.number("west_deg", min_value=-180.0, max_value=180.0),
                  asec.number("north_deg", min_value=-90.0, max_value=90.0),
                  asec.number("east_deg", min_value=-180.0, max_value=180.0))
        try:
            area = Area(*values)
        except ValueError as exc:
            asec.fail("", str(exc), "give the box's south < north and west < east edges")
        asec.done()
    return GeoJsonOptions(
        line_width_m=sec.number("line_width_m", d.line_width_m, min_value=0.0,
                                min_exclusive=True, max_value=1e3),
        point_radius_m=sec.number("point_radius_m", d.point_radius_m, min_value=0.0,
                                  min_exclusive=True, max_value=1e3),
        simplify_tolerance_m=tolerance,
        area=area,
    )


def _hull(sec: Section | None) -> Hull:
    """The own hull: length, beam and where the GPS antenna sits on it."""
    d = Hull()
    if sec is None:
        return d
    length = sec.number("length_m", d.length_m, min_value=0.2, max_value=50.0)
    beam = sec.number("beam_m", d.beam_m, min_value=0.1, max_value=20.0)
    if beam > length:
        sec.fail("beam_m", f"{beam:g} m is wider than length_m {length:g} m",
                 "give the overall length and the beam (width) in metres")
    forward = sec.number("antenna_forward_m", d.antenna_forward_m, min_value=-length / 2,
                         max_value=length / 2)
    starboard = sec.number("antenna_starboard_m", d.antenna_starboard_m,
                           min_value=-beam / 2, max_value=beam / 2)
    sec.done()
    return Hull(length, beam, forward, starboard)


def _nmea(sec: Section | None) -> NmeaConfig:
    """`contacts.nmea` and `contacts.own_mmsi` (the rest of `contacts` is MovingParams)."""
    if sec is None:
        return NmeaConfig()
    url = sec.text("nmea", "") if sec.has("nmea") else None
    if url is not None:
        from papf_companion.nmea.source import parse_nmea_url

        try:
            parse_nmea_url(url)
        except ValueError as exc:
            sec.fail("nmea", str(exc))
    own = sec.integer("own_mmsi", 0, min_value=0, max_value=999_999_999) \
        if sec.has("own_mmsi") else None
    if own == 0:
        sec.fail("own_mmsi", "0 is not an MMSI", "give the 9-digit MMSI or leave the key out")
    return NmeaConfig(url, own)


NMEA_KEYS = ("nmea", "own_mmsi")


def _overrides(sec: Section | None, cls: type, what: str,
               skip: tuple[str, ...] = ()) -> dict[str, float]:
    """Numeric overrides of a parameter dataclass, checked by building it once."""
    if sec is None:
        return {}
    fields = {f.name: f for f in dataclasses.fields(cls)}
    out: dict[str, float] = {}
    for key in [k for k in sec.data if k not in skip]:
        if key not in fields:
            known = ", ".join(sorted(fields))
            sec.fail(key, "unknown key", f"known keys here: {known}")
        default = getattr(cls(), key)
        if isinstance(default, bool):
            out[key] = sec.boolean(key)
        elif isinstance(default, int):
            out[key] = sec.integer(key, min_value=0, max_value=10**6)
        else:
            out[key] = sec.number(key, min_value=-1e9, max_value=1e9)
    try:
        cls(**out)
    except (ValueError, TypeError) as exc:
        sec.fail("", f"invalid {what} parameters: {exc}", "see docs/deploy.md for the ranges")
    sec.done(known=skip)
    return out


def _logs(sec: Section | None, base: Path) -> LogsConfig:
    if sec is None:
        return LogsConfig()
    d = LogsConfig()
    raw_dir = sec.text("dir", "") if sec.has("dir") else ""
    out = LogsConfig(
        dir=(base / raw_dir) if raw_dir and not Path(raw_dir).is_absolute()
        else (Path(raw_dir) if raw_dir else None),
        tlog=sec.boolean("tlog", d.tlog),
        events=sec.boolean("events", d.events),
        estimate_every_s=sec.number("estimate_every_s", d.estimate_every_s, min_value=0.0,
                                    max_value=3600.0),
        plan_every_s=sec.number("plan_every_s", d.plan_every_s, min_value=0.0,
                                max_value=3600.0),
        max_mb=sec.number("max_mb", d.max_mb, min_value=1.0, max_value=1e6),
        keep=sec.integer("keep", d.keep, min_value=0, max_value=1000),
    )
    sec.done()
    return out


def _moving_params_cls() -> type:
    from papf_companion.planning.moving import MovingParams

    return MovingParams


def _filter_params_cls() -> type:
    from papf_companion.estimation.ownship import OwnShipFilterParams

    return OwnShipFilterParams


def _contact_params_cls() -> type:
    from papf_companion.estimation.contacts import ContactParams

    return ContactParams


def _ais_watch_params_cls() -> type:
    from papf_companion.estimation.ais_rate import AisRateParams

    return AisRateParams


def load_service_config(path: str | Path, *, url: str | None = None) -> ServiceConfig:
    """Read and validate a service config; `url` (the --connect option) overrides its URL."""
    file = str(path)
    if not Path(path).is_file():
        raise ConfigError(file, "", "no such file", "give the path of a service YAML file")
    data, lines = load_yaml(path)
    if data is None:
        raise ConfigError(file, "", "the file is empty", "start from config/service.yaml")
    base = Path(path).resolve().parent
    top = Section(data, "", file, lines)
    connection = _connection(top.section("connection", required=False), base)
    if url is not None:
        problem = _url_problem(url)
        if problem is not None:
            raise ConfigError("--connect", "", problem)
        connection = dataclasses.replace(connection, url=url)
    guidance = _guidance(top.section("guidance", required=False))
    origin = _origin(top.section("origin", required=False))
    chart, origin = _chart(top.section("chart", required=False), origin, base, file, lines)
    goals = _goals(top.section("goals", required=False), file, lines)
    if origin is None and any(w.is_local for w in goals.waypoints):
        top.fail("goals", "local x_m/y_m waypoints need an origin",
                 "add `origin: {lat_deg, lon_deg}` or a `chart.file` with a home")
    psec = top.section("planner", required=False)
    variant = None
    if psec is not None and psec.has("variant"):
        variant = Variant(psec.text("variant", choices=[v.value for v in Variant]))
    planner = planner_params(psec, 1.0 / guidance.rate_hz, variant)
    if psec is not None:
        psec.done(known=("variant",))
    cfg = ServiceConfig(
        connection=connection,
        clock=_clock(top.section("clock", required=False)),
        keepup=_keepup(top.section("keepup", required=False), 1.0 / guidance.rate_hz),
        telemetry=_telemetry(top.section("telemetry", required=False)),
        guidance=guidance,
        goals=goals,
        origin=origin,
        chart=chart,
        hull=_hull(top.section("hull", required=False)),
        planner=planner,
        contacts=_overrides(top.section("contacts", required=False), _moving_params_cls(),
                            "contacts", skip=NMEA_KEYS),
        contact_tracking=_overrides(top.section("contact_tracking", required=False),
                                    _contact_params_cls(), "contact tracking"),
        ais_watch=_overrides(top.section("ais_watch", required=False), _ais_watch_params_cls(),
                             "AIS watch"),
        filter=_overrides(top.section("filter", required=False), _filter_params_cls(),
                          "filter"),
        logs=_logs(top.section("logs", required=False), base),
        source=file,
        nmea=_nmea(top.section("contacts", required=False)),
    )
    top.done(known=("name", "description"))
    _check_consistency(cfg, top)
    return cfg


def _check_consistency(cfg: ServiceConfig, top: Section) -> None:
    """Cross-key checks: what each key allows alone but not together."""
    if cfg.guidance.max_estimate_age_s >= cfg.connection.link_timeout_s * 2:
        top.fail("guidance.max_estimate_age_s",
                 f"{cfg.guidance.max_estimate_age_s:g} s is far beyond the link timeout",
                 "keep it below 2 x connection.link_timeout_s")
    period_s = 1.0 / cfg.guidance.rate_hz
    if cfg.keepup.max_target_interval_s <= period_s:
        top.fail("keepup.max_target_interval_s",
                 f"{cfg.keepup.max_target_interval_s:g} s is not longer than the guidance "
                 f"period {period_s:g} s: every cycle would count as a gap",
                 f"make it at least 2 x the period ({2 * period_s:g} s)")
    if cfg.origin is None or not cfg.chart.polygons:
        return
    from papf_companion.geodesy import LocalFrame

    frame = LocalFrame(*cfg.origin)
    grown = chart_obstacles(cfg)
    for i, wp in enumerate(cfg.goals.waypoints):
        x, y = waypoint_local(wp, frame)
        hit = grown.first_within(x, y, cfg.planner.goal_clearance_m)
        if hit is not None:
            top.fail(f"goals.waypoints[{i}]",
                     f"lies inside (or within {cfg.planner.goal_clearance_m:g} m of) obstacle "
                     f"{grown.names[hit]!r} grown by chart.margin_m {cfg.chart.margin_m:g} m",
                     "move the waypoint into open water")


def waypoint_local(wp: Waypoint, frame: Any) -> tuple[float, float]:
    """A waypoint in local ENU metres."""
    if wp.is_local:
        return float(wp.x_m), float(wp.y_m)  # type: ignore[arg-type]
    return frame.to_local(wp.lat_deg, wp.lon_deg)


def chart_obstacles(cfg: ServiceConfig, margin_m: float | None = None) -> Any:
    """The static obstacles grown by the chart margin (or `margin_m`), as an ObstacleSet."""
    from papf_companion.planning.obstacles import ObstacleSet

    m = cfg.chart.margin_m if margin_m is None else margin_m
    polys = [p.buffer(m, join_style="mitre") if m > 0 else p for p in cfg.chart.polygons]
    return ObstacleSet.from_geometries(polys, cfg.chart.names)
