"""Everything `analyze` reports about one log, as the stable summary.json document.

`analyze(scan, ...)` is pure: a scanned tlog (plus an optional chart and event log) in, the
summary and the series the figures draw out. The schema is documented key by key in
docs/analysis.md; `SCHEMA_VERSION` changes whenever a key changes meaning or goes away.
"""

from __future__ import annotations

import datetime as dt
import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from papf_companion.analysis import guided as gd
from papf_companion.analysis.defaults import DECODED_TYPES
from papf_companion.analysis.events import EventSummary
from papf_companion.analysis.heartbeats import (
    DEFAULT_LINK_GAP_S,
    LinkReport,
    LogEdges,
    Span,
    armed_spans,
    link_gaps,
    mode_spans,
)
from papf_companion.analysis.safety import (
    DEFAULT_NEAR_MISS_M,
    contact_encounter,
    obstacle_clearances,
)
from papf_companion.analysis.timebase import TIMED_TYPES, TimeBase, build_timebase
from papf_companion.analysis.tlog_frames import type_name
from papf_companion.analysis.tlog_scan import BAD_PREFIX, TlogScan, decoded_share
from papf_companion.analysis.track import (
    HeadingSeries,
    Track,
    gps_quality,
    heading_series,
    local_xy,
    noise_floor,
    position_track,
    travel_summary,
)
from papf_companion.analysis.traffic import Contact, ais_contacts, contact_from_reports
from papf_companion.analysis.vehicle import Vehicle, enum_name, firmware, identify_vehicle

if TYPE_CHECKING:
    from shapely.geometry import Polygon

    from papf_companion.chart import Chart
    from papf_companion.geodesy import LocalFrame

SCHEMA_VERSION = 1
WANTED_TYPES = DECODED_TYPES
"""The only types decoded; everything else is counted and CRC-checked, not decoded."""
GUIDED_TIMEOUT_TEXT = "target not received"
IMPLAUSIBLE_WALL_S = 86400.0
DAMAGED_SHARE = 0.1
"""Up to this share of stamps off the rest is damage; more is the clock itself being set."""
LOW_DECODED_SHARE = 0.5
"""Under this share of the bytes in good frames, the log is listed as mostly undecodable."""
EARLIEST_WALL_S = 946_684_800.0
"""2000-01-01 UTC: a tlog stamped before it came from a ground station whose clock was unset."""
GUIDED_TARGETS = "guided targets"
WAYPOINT_BEARING = "waypoint bearing"
"""Without guided targets, the autopilot's own bearing to its waypoint is the command."""
FAR_FROM_TRACK_M = 5000.0
"""Obstacles all further than this from the track belong to another place: wrong file?"""


@dataclass
class Analysis:
    """The summary document and the series behind the figures."""

    summary: dict[str, Any]
    frame: LocalFrame | None = None
    track: Track | None = None
    xy_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    heading: HeadingSeries | None = None
    forward_speed_mps: np.ndarray = field(default_factory=lambda: np.zeros(0))
    modes: list[Span] = field(default_factory=list)
    heading_holds: list[gd.Hold] = field(default_factory=list)
    speed_holds: list[gd.Hold] = field(default_factory=list)
    obstacle_names: tuple[str, ...] = ()
    obstacles: tuple[Polygon, ...] = ()
    contacts: list[tuple[Contact, np.ndarray, dict[str, Any]]] = field(default_factory=list)
    """Each contact with its reported positions in local metres (N, 2) and its summary."""
    reboot_t_s: tuple[float, ...] = ()
    """Vehicle time of each reboot, for the figures."""


def _utc(wall_s: float | None) -> str | None:
    if wall_s is None or not math.isfinite(wall_s):
        return None
    try:
        stamp = dt.datetime.fromtimestamp(wall_s, tz=dt.UTC)
    except (OverflowError, OSError, ValueError):
        return None
    return stamp.isoformat(timespec="milliseconds").replace("+00:00", "Z")


def _from(vehicle: Vehicle | None, msgs: Sequence[Any]) -> list[Any]:
    if vehicle is None:
        return list(msgs)
    return [m for m in msgs if vehicle.sent(m)]


def _to_vehicle(vehicle: Vehicle | None, msgs: Sequence[Any]) -> list[Any]:
    if vehicle is None:
        return list(msgs)
    return [m for m in msgs if m.target_system in (0, vehicle.system)]


def _span_dicts(spans: Sequence[Span], key: str) -> list[dict[str, Any]]:
    out = []
    for s in spans:
        d: dict[str, Any] = {key: s.label} if key else {}
        if key == "mode":
            d["custom_mode"] = s.custom_mode
        d.update({"start_t_s": s.start_t_s, "end_t_s": s.end_t_s, "duration_s": s.duration_s})
        out.append(d)
    return out


def _frame(chart: Chart | None, events: EventSummary | None, home: Sequence[Any],
           track: Track) -> tuple[LocalFrame | None, str | None]:
    if chart is None and (events is None or events.origin is None) and not home \
            and not len(track):
        return None, None
    from papf_companion.analysis.lean_import import import_without

    import_without("pymap3d", "dateutil.parser")  # for its str2dt, which nothing here calls
    from papf_companion.geodesy import LocalFrame  # pymap3d: only when there is a place

    if chart is not None:
        return chart.frame(), "scenario"
    if events is not None and events.origin is not None:
        return LocalFrame(*events.origin), "events"
    for h in home:
        lat, lon = h.latitude * 1e-7, h.longitude * 1e-7
        if abs(lat) <= 90 and abs(lon) <= 180 and (lat, lon) != (0.0, 0.0):
            return LocalFrame(lat, lon), "HOME_POSITION"
    if len(track):
        return LocalFrame(float(track.lat_deg[0]), float(track.lon_deg[0])), "first position"
    return None, None


def _obstacles(chart: Chart | None, events: EventSummary | None, frame: LocalFrame | None
               ) -> tuple[tuple[str, ...], tuple[Polygon, ...], str | None]:
    if chart is not None:
        return chart.names, chart.polygons, "scenario"
    if events is not None and events.obstacles and frame is not None:
        from shapely.geometry import Polygon

        names, polys = [], []
        for name, ring in events.obstacles:
            lat = np.array([p[0] for p in ring])
            lon = np.array([p[1] for p in ring])
            x, y = frame.to_local_arrays(lat, lon)
            poly = Polygon(np.column_stack((x, y)))
            if poly.is_valid and poly.area > 0:
                names.append(name)
                polys.append(poly)
        return tuple(names), tuple(polys), "events"
    return (), (), None


class _Problems:
    def __init__(self) -> None:
        self.items: list[dict[str, Any]] = []

    def add(self, kind: str, detail: str, count: int | None = None) -> None:
        self.items.append({"kind": kind, "count": count, "detail": detail})


def _scan_problems(scan: TlogScan, problems: _Problems) -> dict[str, Any]:
    bad = dict(scan.bad_data)
    if scan.bad_crc_by_id:
        by_type = Counter({type_name(k): v for k, v in scan.bad_crc_by_id.items()})
        top = ", ".join(f"{k} {v}" for k, v in by_type.most_common(4))
        problems.add("bad_crc", f"frames with a bad checksum, skipped ({top}); a steady stream "
                     "of one type usually means the sender's definition differs from this "
                     "dialect's", bad.get("bad_crc", 0))
    if bad.get(BAD_PREFIX):
        problems.add("junk_bytes", f"{scan.junk_bytes} bytes that are not MAVLink, in "
                     f"{bad[BAD_PREFIX]} stretches", bad[BAD_PREFIX])
    for reason in ("bad_incompat_flags", "undecodable"):
        if bad.get(reason):
            problems.add(reason, "MAVLink 2 frames with incompatibility flags this reader "
                         "does not know" if reason == "bad_incompat_flags"
                         else "frames that failed to decode", bad[reason])
    if scan.timestamp_rescans:
        problems.add("timestamp_rescans", "after damage the next timestamp was implausible and "
                     "the reader slid forward to a plausible one, over "
                     f"{scan.timestamp_scan_bytes} bytes read as nothing", scan.timestamp_rescans)
    if scan.truncated_tail_bytes:
        problems.add("truncated_last_record", "the last record is cut off "
                     f"({scan.truncated_tail_bytes} bytes left unread)", 1)
    unknown = {k: v for k, v in scan.counts_by_id.items() if type_name(k).startswith("UNKNOWN_")}
    if unknown:
        ids = ", ".join(str(k) for k in sorted(unknown)[:8])
        problems.add("unknown_message_ids", f"messages with ids outside the ardupilotmega "
                     f"dialect (ids {ids}); counted, not decoded", sum(unknown.values()))
    crc_types = Counter({type_name(k): v for k, v in scan.bad_crc_by_id.items()})
    return {
        "total": sum(bad.values()),
        "by_reason": bad,
        "junk_bytes": scan.junk_bytes,
        "bad_crc_by_type": dict(crc_types.most_common()),
        "truncated_tail_bytes": scan.truncated_tail_bytes,
        "timestamp_rescans": scan.timestamp_rescans,
        "timestamp_scan_bytes": scan.timestamp_scan_bytes,
        "skipped_bytes": scan.junk_bytes + scan.timestamp_scan_bytes,
    }


def _plausible(walls: np.ndarray) -> np.ndarray:
    """Stamps within a day of the longest run (in log order) without a step of a day."""
    ok = np.ones(walls.size, dtype=bool)
    breaks = np.flatnonzero(np.abs(np.diff(walls)) > IMPLAUSIBLE_WALL_S)
    if breaks.size:
        edges = np.concatenate(([0], breaks + 1, [walls.size]))
        k = int(np.argmax(np.diff(edges)))
        level = float(np.median(walls[edges[k] : edges[k + 1]]))
        ok = np.abs(walls - level) <= IMPLAUSIBLE_WALL_S
    return ok


def _off_the_main_run(walls: np.ndarray) -> int:
    """Stamps more than a day from the longest run (in log order) without such a step."""
    return int((~_plausible(walls)).sum())


def wall_span(scan: TlogScan, walls: np.ndarray, damaged: bool) -> tuple[float | None,
                                                                         float | None]:
    """The tlog's first and last stamp, from plausible stamps only when some are damaged.

    The scan's own first and last stamps (of every good record) are used when they are
    plausible; a damaged one (year 2589) gives way to the first or last plausible decoded one.
    """
    first, last = scan.first_tlog_s, scan.last_tlog_s
    if not damaged or walls.size == 0:
        return first, last
    ok = _plausible(walls)
    good = walls[ok]
    if good.size == 0:
        return first, last
    level_lo, level_hi = float(good.min()), float(good.max())

    def near(v: float | None) -> bool:
        return v is not None and level_lo - IMPLAUSIBLE_WALL_S <= v <= level_hi + IMPLAUSIBLE_WALL_S

    return (first if near(first) else float(good[0]), last if near(last) else float(good[-1]))


def _clock_problems(tb: TimeBase, walls: np.ndarray, problems: _Problems) -> bool:
    """What checking the vehicle clock and the tlog's wall clock against each other found."""
    if not tb.vehicle_clock:
        problems.add("no_vehicle_clock", "no message carries the vehicle's time_boot_ms: times "
                     "are tlog wall-clock seconds from the first record", None)
    if tb.reboots:
        problems.add("vehicle_reboots", "the vehicle's boot time went back (a reboot); its "
                     "clock is continued across", tb.reboots)
    if tb.outliers:
        problems.add("vehicle_clock_outliers", "messages whose time_boot_ms leaves the others' "
                     "and comes back, which the wall clock does not show (corrupted values); "
                     "they are placed by their position in the log", tb.outliers)
    if tb.vehicle_jumps:
        big = max(tb.vehicle_jumps, key=lambda j: j.vehicle_s)
        problems.add("vehicle_clock_jumps", "the vehicle's boot time jumped forward by more "
                     f"than the wall clock allows (largest {big.vehicle_s:.1f} s in "
                     f"{big.wall_s:.1f} s of wall time); bridged by the wall time, not counted",
                     len(tb.vehicle_jumps))
    if tb.wall_steps:
        big = max(tb.wall_steps, key=lambda w: abs(w.excess_wall_s))
        problems.add("wall_clock_steps", "the tlog's wall clock stepped where the vehicle's "
                     f"did not (largest {big.wall_s:+.1f} s against {big.vehicle_s:.1f} s of "
                     "vehicle time: the ground station's clock was set); not counted as link "
                     "silence", len(tb.wall_steps))
    if tb.resent:
        problems.add("vehicle_clock_resent", "the vehicle's messages whose time_boot_ms went "
                     "back to times already logged while the wall clock ran on (a block sent "
                     "again, or out of order): left out of the clock, the track, the heading and "
                     "the figures", tb.resent)
    damaged = False
    if walls.size:
        odd = _off_the_main_run(walls)
        if odd and (odd <= DAMAGED_SHARE * walls.size or not tb.wall_steps):
            damaged = True
            problems.add("implausible_timestamps", "tlog timestamps more than a day from the "
                         "rest (damage, or a clock set while logging); vehicle time is used "
                         "instead, and the wall times are the plausible stamps'", odd)
        early = int((walls < EARLIEST_WALL_S).sum())
        if early:
            problems.add("wall_clock_unset", "tlog timestamps before 2000 (the ground "
                         "station's clock was not set, or the stamps are not Unix time): wall "
                         "times, link gaps and the start date are unreliable", early)
    return damaged


def _link_doc(link: LinkReport, threshold_s: float) -> dict[str, Any]:
    longest = max(link.gaps, key=lambda g: g.wall_s, default=None)
    return {
        "heartbeat_interval_s": link.heartbeat_interval_s,
        "gap_threshold_s": threshold_s,
        "gaps": [{"where": g.where, "start_t_s": g.start_t_s,
                  "wall_start_utc": _utc(g.start_wall_s), "wall_s": g.wall_s,
                  "vehicle_s": g.vehicle_s, "clock_step_s": g.clock_step_s} for g in link.gaps],
        "longest_gap_wall_s": longest.wall_s if longest else None,
        "longest_gap_where": longest.where if longest else None,
        "clock_steps_not_gaps": link.clock_steps,
    }


def _statustexts(msgs: Sequence[Any], t_s: np.ndarray) -> list[dict[str, Any]]:
    return [{"t_s": float(t), "severity": int(m.severity),
             "severity_name": enum_name("MAV_SEVERITY", int(m.severity), "MAV_SEVERITY_"),
             "source": f"{m.get_srcSystem()}/{m.get_srcComponent()}", "text": str(m.text)}
            for m, t in zip(msgs, t_s, strict=True)]


def _time_by_mode(hold_list: Sequence[gd.Hold], modes: Sequence[Span]) -> dict[str, float]:
    """Commanded seconds by the mode in force when each stretch began."""
    out: dict[str, float] = {}
    for h in hold_list:
        mode = next((s.label for s in modes if s.start_t_s <= h.start_t_s <= s.end_t_s), "")
        out[mode or "unknown"] = out.get(mode or "unknown", 0.0) + h.end_t_s - h.start_t_s
    return out


def _guided(scan: TlogScan, tb: TimeBase, vehicle: Vehicle | None, modes: list[Span],
            armed: list[Span], heading: HeadingSeries, track: Track, fwd: np.ndarray,
            problems: _Problems) -> tuple[dict[str, Any] | None, list[gd.Hold], list[gd.Hold]]:
    params = _from(vehicle, scan.of("PARAM_VALUE"))
    pt = tb.at(params)
    wp = gd.param_series(params, pt, "WP_SPEED")
    guid = gd.param_series(params, pt, "GUID_TIMEOUT")
    timeout = guid[-1][1] if guid and guid[-1][1] > 0 else gd.DEFAULT_GUID_TIMEOUT_S
    msgs = {name: _to_vehicle(vehicle, scan.of(name)) for name in gd.TARGET_TYPES}
    times = {name: tb.at(m) for name, m in msgs.items()}
    targets = gd.read_targets(msgs, times, lambda t: gd.value_at(wp, t))

    def until(names: frozenset[str], need_armed: bool) -> Callable[[float], float | None]:
        """When the mode in force at t (one of `names`, armed if asked) ends; None if none."""

        def f(t: float) -> float | None:
            for s in modes:
                if s.start_t_s <= t <= s.end_t_s and s.label in names:
                    if not need_armed:
                        return s.end_t_s
                    for a in armed:
                        if a.start_t_s <= t <= a.end_t_s:
                            return min(s.end_t_s, a.end_t_s)
                    return None
            return None
        return f

    ht, hv = heading.t_s, heading.heading_enu_rad
    if targets:
        in_guided = until(frozenset({gd.GUIDED}), need_armed=False)
        h_holds = gd.holds(targets, lambda tg: tg.heading_enu_rad, timeout, in_guided,
                           gd.HEADING_SAME_RAD, angular=True)
        s_holds = gd.holds(targets, lambda tg: tg.speed_mps, timeout, in_guided,
                           gd.SPEED_SAME_MPS, angular=False)
        kinds = Counter(tg.kind for tg in targets)
        outside = sum(1 for tg in targets if in_guided(tg.t_s) is None)
        nco = _from(vehicle, scan.of("NAV_CONTROLLER_OUTPUT"))
        source = "targets"
        if kinds.get("position") and nco:
            # A position target is a "go to": the autopilot steers for it, and its bearing to
            # the point (NAV_CONTROLLER_OUTPUT) is the heading command while it is in force.
            nav_field = gd.nav_heading_field(nco)
            going = gd.position_spans(targets, in_guided)
            nav = gd.clip_holds(gd.nav_holds(nco, tb.at(nco), in_guided, nav_field), going)
            if nav:
                h_holds = sorted([*h_holds, *nav], key=lambda h: h.start_t_s)
                source = f"targets; NAV_CONTROLLER_OUTPUT.{nav_field} for position targets"
        if msgs["SET_ATTITUDE_TARGET"] and not wp:
            problems.add("wp_speed_unknown", "SET_ATTITUDE_TARGET thrust is a share of WP_SPEED "
                         "and the log has no PARAM_VALUE for it: commanded speed unknown", None)
        doc: dict[str, Any] = {
            "command": GUIDED_TARGETS,
            "source": source,
            "targets_by_type": {k: len(v) for k, v in msgs.items() if v},
            "targets_by_kind": dict(kinds),
            "targets_outside_guided": outside,
            "wp_speed_mps": wp[-1][1] if wp else None,
            "guid_timeout_s": timeout,
            "guid_timeout_source": "PARAM_VALUE" if guid else "default",
        }
    else:
        nco = _from(vehicle, scan.of("NAV_CONTROLLER_OUTPUT"))
        if not nco:
            return None, [], []
        nav_field = gd.nav_heading_field(nco)
        h_holds = gd.nav_holds(nco, tb.at(nco), until(gd.NAVIGATING_MODES, need_armed=True),
                               nav_field)
        s_holds = []
        if not h_holds:
            return None, [], []
        doc = {"command": WAYPOINT_BEARING,
               "source": f"NAV_CONTROLLER_OUTPUT.{nav_field}", "targets_by_type": {},
               "targets_by_kind": {}, "targets_outside_guided": 0, "wp_speed_mps": None,
               "guid_timeout_s": None, "guid_timeout_source": None}
    doc["commanded_in_modes_s"] = _time_by_mode(h_holds or s_holds, modes)
    doc["heading"] = gd.compare(h_holds, ht, hv, True, gd.HEADING_STEP_RAD, 180.0 / math.pi,
                                "deg")
    doc["speed"] = gd.compare(s_holds, track.t_s, fwd, False, gd.SPEED_STEP_MPS, 1.0, "mps")
    return doc, h_holds, s_holds


def analyze(
    scan: TlogScan,
    *,
    file_name: str = "",
    chart: Chart | None = None,
    events: EventSummary | None = None,
    near_miss_m: float = DEFAULT_NEAR_MISS_M,
    link_gap_s: float = DEFAULT_LINK_GAP_S,
) -> Analysis:
    """The whole analysis of one scanned log (see docs/analysis.md for every key)."""
    problems = _Problems()
    bad_doc = _scan_problems(scan, problems)
    heartbeats = scan.of("HEARTBEAT")
    vehicle = identify_vehicle(heartbeats)
    if vehicle is None:
        problems.add("no_vehicle_heartbeat", "no heartbeat from an autopilot: vehicle type, "
                     "modes, armed state and link gaps unknown", None)
    timed = [m for name in TIMED_TYPES for m in _from(vehicle, scan.of(name))]
    everything = [m for msgs in scan.messages.values() for m in msgs]
    tb = build_timebase(timed, everything)
    walls = np.array([m._timestamp for m in sorted(everything, key=lambda m: m._index)
                      if m._timestamp is not None], dtype=float)
    damaged_stamps = _clock_problems(tb, walls, problems)
    wall_first, wall_last = wall_span(scan, walls, damaged_stamps)
    share = decoded_share(scan)
    if share < LOW_DECODED_SHARE:
        problems.add("mostly_undecodable", f"only {share:.2%} of the file's bytes decode as good "
                     f"MAVLink frames ({scan.message_total} messages): what decodes is analysed, "
                     "the rest is damage", scan.message_total)

    vhb = _from(vehicle, heartbeats) if vehicle is not None else []
    hb_t = tb.at(vhb)
    modes = mode_spans(vhb, hb_t) if vhb else []
    armed = armed_spans(vhb, hb_t) if vhb else []
    edges = LogEdges(wall_first, wall_last, 0, max(scan.message_total - 1, 0),
                     float(tb.at_index(np.zeros(1))[0]))
    link = link_gaps(vhb, hb_t, link_gap_s, edges, tb.wall_steps)

    gpi = _from(vehicle, scan.of("GLOBAL_POSITION_INT"))
    gps = _from(vehicle, scan.of("GPS_RAW_INT"))
    track = position_track(gpi, gps, tb)
    heading = heading_series(_from(vehicle, scan.of("ATTITUDE")), gpi, tb)
    if not gps:
        problems.add("no_gps", "no GPS_RAW_INT from the vehicle", None)
    elif not any(m.fix_type >= 3 for m in gps):
        problems.add("no_gps_fix", "GPS_RAW_INT never reports a 3D fix", None)
    if not len(track):
        problems.add("no_position", "no usable position (GLOBAL_POSITION_INT or GPS_RAW_INT with "
                     "a fix): no track, distance, speed from position, or clearances", None)
    elif track.rejected:
        problems.add("positions_rejected", f"{track.source} samples without a fix, out of range "
                     "or not finite were dropped", track.rejected)

    home = _from(vehicle, scan.of("HOME_POSITION"))
    frame, frame_source = _frame(chart, events, home, track)
    xy = local_xy(track, frame) if frame is not None else np.zeros((0, 2))
    travel = travel_summary(track, xy, heading, armed, noise_floor(gps, xy))
    if travel.get("position_jumps"):
        problems.add("position_jumps", "steps between fixes faster than "
                     "200 m/s were left out of the distance", travel["position_jumps"])
    fwd = gd.forward_speed(track, heading)

    st = scan.of("STATUSTEXT")
    st_t = tb.at(st)
    texts = _statustexts(st, st_t)
    timeouts = [{"t_s": s["t_s"], "text": s["text"]} for s in texts
                if GUIDED_TIMEOUT_TEXT in s["text"]]
    guided_doc, h_holds, s_holds = _guided(scan, tb, vehicle, modes, armed, heading, track, fwd,
                                           problems)

    names, polys, obstacle_source = _obstacles(chart, events, frame)
    ais = scan.of("AIS_VESSEL")
    contacts = ais_contacts(ais, tb.at(ais))
    if events is not None:
        known = {c.mmsi for c in contacts}
        for mmsi, rows in sorted(events.contacts.items()):
            if mmsi not in known:
                contacts.append(contact_from_reports(
                    mmsi, events.contact_names.get(mmsi, ""), "events", rows))
    safety: dict[str, Any] = {"near_miss_m": near_miss_m, "obstacle_source": obstacle_source,
                              "distance_model": "point to polygon / point to point (no hulls)"}
    if frame is not None:
        obstacle_docs = (obstacle_clearances(xy, track.t_s, names, polys, near_miss_m, frame)
                         if polys else [])
        contact_docs = [contact_encounter(c, xy, track.t_s, near_miss_m, frame)
                        for c in contacts]
    else:
        obstacle_docs, contact_docs = [], []
    if events is not None:
        for doc in contact_docs:
            pred = events.predicted_cpa.get(doc["mmsi"])
            doc["predicted_cpa_min_m"] = pred[0] if pred else None
    clearances = [d["min_clearance_m"] for d in obstacle_docs if d["min_clearance_m"] is not None]
    if clearances and min(clearances) > FAR_FROM_TRACK_M:
        problems.add("obstacles_far_from_track", f"every obstacle ({obstacle_source}) is more than "
                     f"{FAR_FROM_TRACK_M / 1000:g} km from the track (nearest "
                     f"{min(clearances) / 1000:.1f} km): scenario far from the track, wrong file?",
                     len(clearances))
    safety["obstacles"] = obstacle_docs
    safety["contacts"] = contact_docs
    safety["collisions"] = sum(d["collisions"] for d in obstacle_docs + contact_docs)
    safety["near_misses"] = sum(d["near_misses"] for d in obstacle_docs + contact_docs)
    contacts_xy = []
    for c, doc in zip(contacts, contact_docs, strict=False):
        if frame is not None and c.t_s.size:
            cx, cy = frame.to_local_arrays(c.lat_deg, c.lon_deg)
            contacts_xy.append((c, np.column_stack((cx, cy)), doc))

    time_in_mode: dict[str, float] = {}
    for s in modes:
        time_in_mode[s.label] = time_in_mode.get(s.label, 0.0) + s.duration_s
    t_all = tb.t_s
    summary: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "log": {
            "file": file_name,
            "size_bytes": scan.size_bytes,
            "messages": scan.message_total,
            "decoded_share": share,
            "wall_start_utc": _utc(wall_first),
            "wall_end_utc": _utc(wall_last),
            "wall_duration_s": (wall_last - wall_first
                                if wall_first is not None and wall_last is not None else None),
            "time_base": "vehicle time_boot_ms" if tb.vehicle_clock else "tlog wall clock",
            "start_t_s": float(t_all[0]) if t_all.size else None,
            "end_t_s": float(t_all[-1]) if t_all.size else None,
            "duration_s": float(t_all[-1] - t_all[0]) if t_all.size else None,
            "vehicle_per_wall": tb.vehicle_per_wall,
            "reboots": tb.reboots,
            "frames": {"mavlink1": scan.frames_v1, "mavlink2": scan.frames_v2,
                       "signed": scan.signed_frames},
        },
        "vehicle": None if vehicle is None else {
            "system": vehicle.system, "component": vehicle.component,
            "type": enum_name("MAV_TYPE", vehicle.mav_type, "MAV_TYPE_"),
            "type_id": vehicle.mav_type,
            "types_seen": [enum_name("MAV_TYPE", t, "MAV_TYPE_") for t in vehicle.types_seen],
            "autopilot": enum_name("MAV_AUTOPILOT", vehicle.autopilot, "MAV_AUTOPILOT_"),
            "autopilot_id": vehicle.autopilot,
            "heartbeats": vehicle.heartbeats,
        },
        "firmware": firmware(_from(vehicle, scan.of("AUTOPILOT_VERSION")), st, vehicle),
        "message_counts": dict(Counter(scan.counts).most_common()),
        "bad_data": bad_doc,
        "problems": problems.items,
        "modes": _span_dicts(modes, "mode"),
        "time_in_mode_s": time_in_mode,
        "armed": {"intervals": _span_dicts(armed, ""),
                  "total_s": float(sum(a.duration_s for a in armed))},
        "link": _link_doc(link, link_gap_s),
        "travel": travel,
        "gps": gps_quality(gps, tb),
        "statustexts": {"count": len(texts), "items": texts},
        "guided_timeouts": timeouts,
        "guided": guided_doc,
        "frame": None if frame is None else {"origin_lat_deg": frame.lat0_deg,
                                             "origin_lon_deg": frame.lon0_deg,
                                             "source": frame_source},
        "safety": safety,
        "events": None if events is None else {
            "lines": events.lines, "kinds": dict(events.kinds.most_common()),
            "problems": events.problem_count, "problem_lines": events.problems,
            "plan_status": dict(events.plan_status), "failsafes": events.failsafes,
            "commands": events.commands,
        },
    }
    if events is not None and events.problem_count:
        problems.add("event_log_lines", "event log lines that could not be used "
                     f"(first: {events.problems[0]})", events.problem_count)
    return Analysis(summary, frame, track, xy, heading, fwd, modes, h_holds, s_holds,
                    names, polys, contacts_xy, tb.reboot_t_s)
