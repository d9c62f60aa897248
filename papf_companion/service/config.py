"""The service configuration (config/service.yaml): validated once, at load, into frozen types.

Every problem is a ConfigError naming the file, the key path, its line and the fix, so
`papf-companion check-config FILE` and `papf-companion run` fail the same way (exit 2).
Relative paths in the file (`chart.file`, `logs.dir`) are relative to the file's own folder,
so a config and its chart can move together. docs/deploy.md documents every key.

Each section's type and reader live in `service/settings/` (link, guidance, goals, chart,
onboard); this module puts them together, checks what they allow alone but not together, and
is where callers import every config type from.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from papf_companion.config.errors import ConfigError
from papf_companion.config.scenario import planner_params
from papf_companion.config.yamlio import Section, load_yaml
from papf_companion.hull import Hull
from papf_companion.planning import PlannerParams, Variant
from papf_companion.service.settings.chart import ChartConfig, parse_chart
from papf_companion.service.settings.goals import (
    GOAL_SOURCES,
    GoalsConfig,
    Waypoint,
    parse_goals,
    parse_origin,
    waypoint_local,
)
from papf_companion.service.settings.guidance import (
    COMMAND_KINDS,
    ENGAGEMENTS,
    GUIDANCE_MODES,
    HOLD_CHOICES,
    GuidanceConfig,
    KeepUpConfig,
    parse_guidance,
    parse_keepup,
)
from papf_companion.service.settings.link import (
    ClockConfig,
    ConnectionConfig,
    TelemetryConfig,
    parse_clock,
    parse_connection,
    parse_telemetry,
    url_problem,
)
from papf_companion.service.settings.onboard import (
    NMEA_KEYS,
    LogsConfig,
    NmeaConfig,
    ais_watch_params_cls,
    channel_params_cls,
    contact_params_cls,
    filter_params_cls,
    moving_params_cls,
    parse_hull,
    parse_logs,
    parse_nmea,
    parse_overrides,
)

__all__ = [
    "COMMAND_KINDS", "ENGAGEMENTS", "GOAL_SOURCES", "GUIDANCE_MODES", "HOLD_CHOICES",
    "ChartConfig", "ClockConfig", "ConnectionConfig", "GoalsConfig", "GuidanceConfig",
    "KeepUpConfig", "LogsConfig", "NmeaConfig", "ServiceConfig", "TelemetryConfig", "Waypoint",
    "channel_set", "chart_obstacles", "load_service_config", "waypoint_local",
]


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
    channels: dict[str, float] = field(default_factory=dict)
    """Overrides for the rule 9 parameters (planning.channel.ChannelParams field -> value)."""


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
    connection = parse_connection(top.section("connection", required=False), base)
    if url is not None:
        problem = url_problem(url)
        if problem is not None:
            raise ConfigError("--connect", "", problem)
        connection = dataclasses.replace(connection, url=url)
    guidance = parse_guidance(top.section("guidance", required=False))
    origin = parse_origin(top.section("origin", required=False))
    chart, origin = parse_chart(top.section("chart", required=False), origin, base, file, lines)
    goals = parse_goals(top.section("goals", required=False), file, lines)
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
        clock=parse_clock(top.section("clock", required=False)),
        keepup=parse_keepup(top.section("keepup", required=False), 1.0 / guidance.rate_hz),
        telemetry=parse_telemetry(top.section("telemetry", required=False)),
        guidance=guidance,
        goals=goals,
        origin=origin,
        chart=chart,
        hull=parse_hull(top.section("hull", required=False)),
        planner=planner,
        contacts=parse_overrides(top.section("contacts", required=False), moving_params_cls(),
                            "contacts", skip=NMEA_KEYS),
        contact_tracking=parse_overrides(top.section("contact_tracking", required=False),
                                    contact_params_cls(), "contact tracking"),
        ais_watch=parse_overrides(top.section("ais_watch", required=False),
                                  ais_watch_params_cls(), "AIS watch"),
        filter=parse_overrides(top.section("filter", required=False), filter_params_cls(),
                          "filter"),
        logs=parse_logs(top.section("logs", required=False), base),
        source=file,
        nmea=parse_nmea(top.section("contacts", required=False)),
        channels=parse_overrides(top.section("channels", required=False),
                                 channel_params_cls(), "channels"),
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


def chart_obstacles(cfg: ServiceConfig, margin_m: float | None = None) -> Any:
    """The static obstacles grown by the chart margin (or `margin_m`), as an ObstacleSet."""
    from papf_companion.planning.obstacles import ObstacleSet

    m = cfg.chart.margin_m if margin_m is None else margin_m
    polys = [p.buffer(m, join_style="mitre") if m > 0 else p for p in cfg.chart.polygons]
    return ObstacleSet.from_geometries(polys, cfg.chart.names)


def channel_set(cfg: ServiceConfig) -> Any:
    """The charted channels with the `channels:` parameters, for the planner
    (planning.channel.ChannelSet), or None when the chart marks none."""
    from papf_companion.planning.channel import ChannelParams, ChannelSet

    if not cfg.chart.channels:
        return None
    return ChannelSet(cfg.chart.channels, ChannelParams(**cfg.channels))
