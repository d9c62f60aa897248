"""Where the log happened: the local frame its metres are in, and the obstacles in that frame.

A scenario given with the log comes first, then the event log's origin and obstacles (which
the service wrote), then the vehicle's home or first fix, so that a bare tlog still gets a
track in metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from papf_companion.analysis.events import EventSummary
from papf_companion.analysis.track import Track

if TYPE_CHECKING:
    from shapely.geometry import Polygon

    from papf_companion.chart import Chart
    from papf_companion.geodesy import LocalFrame


def local_frame(chart: Chart | None, events: EventSummary | None, home: Sequence[Any],
                track: Track) -> tuple[LocalFrame | None, str | None]:
    """The frame and what it came from ("scenario", "events", "HOME_POSITION", ...)."""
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


def obstacles_in_frame(chart: Chart | None, events: EventSummary | None,
                       frame: LocalFrame | None
                       ) -> tuple[tuple[str, ...], tuple[Polygon, ...], str | None]:
    """Obstacle names and polygons in local metres, and where they came from."""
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
