"""The rest of what the boat carries: its hull, the NMEA AIS feed, the logs, and the numeric
overrides of the planner's, filter's and tracker's parameter dataclasses."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from papf_companion.config.yamlio import Section
from papf_companion.hull import Hull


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


def parse_hull(sec: Section | None) -> Hull:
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


def parse_nmea(sec: Section | None) -> NmeaConfig:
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


def parse_overrides(sec: Section | None, cls: type, what: str,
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


def parse_logs(sec: Section | None, base: Path) -> LogsConfig:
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


def moving_params_cls() -> type:
    from papf_companion.planning.moving_inputs import MovingParams

    return MovingParams


def filter_params_cls() -> type:
    from papf_companion.estimation.ownship import OwnShipFilterParams

    return OwnShipFilterParams


def ais_watch_params_cls() -> type:
    from papf_companion.estimation.ais_rate import AisRateParams

    return AisRateParams


def channel_params_cls() -> type:
    from papf_companion.planning.channel import ChannelParams

    return ChannelParams


def contact_params_cls() -> type:
    from papf_companion.estimation.contacts import ContactParams

    return ContactParams
