"""The link to the autopilot and its clock: `connection`, `clock` and `telemetry` sections.

Signing keys are read here, at load time, so a bad key file stops the service before it opens
a link rather than on the first signed frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from papf_companion.config.yamlio import Section
from papf_companion.mavlink.signing import SigningSetup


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
class TelemetryConfig:
    position_rate_hz: float = 5.0
    attitude_rate_hz: float = 10.0
    vfr_hud_rate_hz: float = 2.0
    gps_raw_rate_hz: float = 2.0
    ais: bool = True
    ais_rate_hz: float = 5.0


def rate(sec: Section, key: str, default: float, low: float = 0.0, high: float = 50.0) -> float:
    return sec.number(key, default, min_value=low, max_value=high, min_exclusive=low == 0.0)


def parse_signing(sec: Section, base: Path) -> tuple[Path | None, int, bool, SigningSetup | None]:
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


def parse_connection(sec: Section | None, base: Path) -> ConnectionConfig:
    if sec is None:
        return ConnectionConfig()
    d = ConnectionConfig()
    url = sec.text("url", d.url)
    check_url(sec, "url", url)
    key_file, link_id, require, setup = parse_signing(sec, base)
    component = sec.integer("autopilot_component", 1, min_value=0, max_value=255)
    out = ConnectionConfig(
        url=url,
        source_system=sec.integer("source_system", d.source_system, min_value=1, max_value=255),
        source_component=sec.integer(
            "source_component", d.source_component, min_value=1, max_value=255
        ),
        heartbeat_rate_hz=rate(sec, "heartbeat_rate_hz", d.heartbeat_rate_hz, high=10.0),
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


def url_problem(url: str) -> str | None:
    """Why `url` is not a connection URL, or None."""
    from papf_companion.mavlink.urls import parse_url

    try:
        parse_url(url)
    except ValueError as exc:
        return str(exc)
    return None


def check_url(sec: Section, key: str, url: str) -> None:
    problem = url_problem(url)
    if problem is not None:
        sec.fail(key, problem)


def parse_clock(sec: Section | None) -> ClockConfig:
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


def parse_telemetry(sec: Section | None) -> TelemetryConfig:
    if sec is None:
        return TelemetryConfig()
    d = TelemetryConfig()
    out = TelemetryConfig(
        position_rate_hz=rate(sec, "position_rate_hz", d.position_rate_hz),
        attitude_rate_hz=rate(sec, "attitude_rate_hz", d.attitude_rate_hz),
        vfr_hud_rate_hz=rate(sec, "vfr_hud_rate_hz", d.vfr_hud_rate_hz),
        gps_raw_rate_hz=rate(sec, "gps_raw_rate_hz", d.gps_raw_rate_hz),
        ais=sec.boolean("ais", d.ais),
        ais_rate_hz=rate(sec, "ais_rate_hz", d.ais_rate_hz),
    )
    sec.done()
    return out
