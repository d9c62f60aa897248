"""Everything `analyze` reports about one log, as the stable summary.json document.

`analyze(scan, ...)` is pure: a scanned tlog (plus an optional chart and event log) in, the
summary and the series the figures draw out. It runs the analysis in order (the vehicle, its
clock, modes and link, the track, the commands, the safety) and puts the sections together;
each section is built in its own module. The schema is documented key by key in
docs/analysis.md; `SCHEMA_VERSION` changes whenever a key changes meaning or goes away.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from papf_companion.analysis import guided as gd
from papf_companion.analysis.defaults import DECODED_TYPES
from papf_companion.analysis.events import EventSummary
from papf_companion.analysis.guided_summary import guided_section
from papf_companion.analysis.heartbeats import (
    DEFAULT_LINK_GAP_S,
    LogEdges,
    Span,
    armed_spans,
    link_gaps,
    mode_spans,
)
from papf_companion.analysis.place import local_frame
from papf_companion.analysis.problems import Problems, clock_problems, scan_problems, wall_span
from papf_companion.analysis.safety import DEFAULT_NEAR_MISS_M
from papf_companion.analysis.safety_summary import safety_section
from papf_companion.analysis.sections import (
    events_doc,
    link_doc,
    log_doc,
    span_dicts,
    statustexts,
    time_in_mode,
)
from papf_companion.analysis.timebase import TIMED_TYPES, build_timebase
from papf_companion.analysis.tlog_scan import TlogScan, decoded_share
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
from papf_companion.analysis.traffic import Contact
from papf_companion.analysis.vehicle import firmware, from_vehicle, identify_vehicle, vehicle_doc

if TYPE_CHECKING:
    from shapely.geometry import Polygon

    from papf_companion.chart import Chart
    from papf_companion.geodesy import LocalFrame

SCHEMA_VERSION = 1
WANTED_TYPES = DECODED_TYPES
"""The only types decoded; everything else is counted and CRC-checked, not decoded."""
GUIDED_TIMEOUT_TEXT = "target not received"
LOW_DECODED_SHARE = 0.5
"""Under this share of the bytes in good frames, the log is listed as mostly undecodable."""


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
    problems = Problems()
    bad_doc = scan_problems(scan, problems)
    heartbeats = scan.of("HEARTBEAT")
    vehicle = identify_vehicle(heartbeats)
    if vehicle is None:
        problems.add("no_vehicle_heartbeat", "no heartbeat from an autopilot: vehicle type, "
                     "modes, armed state and link gaps unknown", None)
    timed = [m for name in TIMED_TYPES for m in from_vehicle(vehicle, scan.of(name))]
    everything = [m for msgs in scan.messages.values() for m in msgs]
    tb = build_timebase(timed, everything)
    walls = np.array([m._timestamp for m in sorted(everything, key=lambda m: m._index)
                      if m._timestamp is not None], dtype=float)
    damaged_stamps = clock_problems(tb, walls, problems)
    wall_first, wall_last = wall_span(scan, walls, damaged_stamps)
    share = decoded_share(scan)
    if share < LOW_DECODED_SHARE:
        problems.add("mostly_undecodable", f"only {share:.2%} of the file's bytes decode as good "
                     f"MAVLink frames ({scan.message_total} messages): what decodes is analysed, "
                     "the rest is damage", scan.message_total)

    vhb = from_vehicle(vehicle, heartbeats) if vehicle is not None else []
    hb_t = tb.at(vhb)
    modes = mode_spans(vhb, hb_t) if vhb else []
    armed = armed_spans(vhb, hb_t) if vhb else []
    edges = LogEdges(wall_first, wall_last, 0, max(scan.message_total - 1, 0),
                     float(tb.at_index(np.zeros(1))[0]))
    link = link_gaps(vhb, hb_t, link_gap_s, edges, tb.wall_steps)

    gpi = from_vehicle(vehicle, scan.of("GLOBAL_POSITION_INT"))
    gps = from_vehicle(vehicle, scan.of("GPS_RAW_INT"))
    track = position_track(gpi, gps, tb)
    heading = heading_series(from_vehicle(vehicle, scan.of("ATTITUDE")), gpi, tb)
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

    home = from_vehicle(vehicle, scan.of("HOME_POSITION"))
    frame, frame_source = local_frame(chart, events, home, track)
    xy = local_xy(track, frame) if frame is not None else np.zeros((0, 2))
    travel = travel_summary(track, xy, heading, armed, noise_floor(gps, xy))
    if travel.get("position_jumps"):
        problems.add("position_jumps", "steps between fixes faster than "
                     "200 m/s were left out of the distance", travel["position_jumps"])
    fwd = gd.forward_speed(track, heading)

    st = scan.of("STATUSTEXT")
    st_t = tb.at(st)
    texts = statustexts(st, st_t)
    timeouts = [{"t_s": s["t_s"], "text": s["text"]} for s in texts
                if GUIDED_TIMEOUT_TEXT in s["text"]]
    guided_doc, h_holds, s_holds = guided_section(scan, tb, vehicle, modes, armed, heading,
                                                  track, fwd, problems)

    found = safety_section(scan, tb, chart, events, frame, xy, track, near_miss_m, problems)

    summary: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "log": log_doc(scan, file_name, share, wall_first, wall_last, tb),
        "vehicle": vehicle_doc(vehicle),
        "firmware": firmware(from_vehicle(vehicle, scan.of("AUTOPILOT_VERSION")), st, vehicle),
        "message_counts": dict(Counter(scan.counts).most_common()),
        "bad_data": bad_doc,
        "problems": problems.items,
        "modes": span_dicts(modes, "mode"),
        "time_in_mode_s": time_in_mode(modes),
        "armed": {"intervals": span_dicts(armed, ""),
                  "total_s": float(sum(a.duration_s for a in armed))},
        "link": link_doc(link, link_gap_s),
        "travel": travel,
        "gps": gps_quality(gps, tb),
        "statustexts": {"count": len(texts), "items": texts},
        "guided_timeouts": timeouts,
        "guided": guided_doc,
        "frame": None if frame is None else {"origin_lat_deg": frame.lat0_deg,
                                             "origin_lon_deg": frame.lon0_deg,
                                             "source": frame_source},
        "safety": found.doc,
        "events": events_doc(events),
    }
    if events is not None and events.problem_count:
        problems.add("event_log_lines", "event log lines that could not be used "
                     f"(first: {events.problems[0]})", events.problem_count)
    return Analysis(summary, frame, track, xy, heading, fwd, modes, h_holds, s_holds,
                    found.obstacle_names, found.obstacles, found.contacts, tb.reboot_t_s)
