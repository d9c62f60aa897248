"""The summary's `safety` section: the track's clearance to each obstacle and contact.

Contacts are the log's AIS reports plus those only the event log has (the service may have
heard a vessel from another source); obstacles come from the scenario or the event log
(`place`). The distances themselves are `safety`'s; this puts them together with the service's
own predicted CPA and warns when every obstacle is far away, which usually means the wrong
scenario file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from papf_companion.analysis.events import EventSummary
from papf_companion.analysis.place import obstacles_in_frame
from papf_companion.analysis.problems import Problems
from papf_companion.analysis.safety import contact_encounter, obstacle_clearances
from papf_companion.analysis.timebase import TimeBase
from papf_companion.analysis.tlog_scan import TlogScan
from papf_companion.analysis.track import Track
from papf_companion.analysis.traffic import Contact, ais_contacts, contact_from_reports

if TYPE_CHECKING:
    from shapely.geometry import Polygon

    from papf_companion.chart import Chart
    from papf_companion.geodesy import LocalFrame

FAR_FROM_TRACK_M = 5000.0
"""Obstacles all further than this from the track belong to another place: wrong file?"""


@dataclass
class SafetyFindings:
    """The section, and the obstacles and contacts in local metres for the track figure."""

    doc: dict[str, Any]
    obstacle_names: tuple[str, ...] = ()
    obstacles: tuple[Polygon, ...] = ()
    contacts: list[tuple[Contact, np.ndarray, dict[str, Any]]] = field(default_factory=list)
    """Each contact with its reported positions in local metres (N, 2) and its summary."""


def safety_section(scan: TlogScan, tb: TimeBase, chart: Chart | None,
                   events: EventSummary | None, frame: LocalFrame | None, xy: np.ndarray,
                   track: Track, near_miss_m: float, problems: Problems) -> SafetyFindings:
    """Clearances and encounters along the track (none without a local frame)."""
    names, polys, obstacle_source = obstacles_in_frame(chart, events, frame)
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
    return SafetyFindings(safety, names, polys, contacts_xy)
