"""The chart: named obstacle outlines in local ENU metres about one origin."""

from __future__ import annotations

import math
from dataclasses import dataclass

from shapely.geometry import Polygon

from papf_companion.geodesy import LocalFrame
from papf_companion.planning.channel import Channel
from papf_companion.planning.obstacles import ObstacleSet

MARGIN_QUAD_SEGMENTS = 8
"""Round-join resolution of the safety margin: chords sag at most 0.5 % of the margin."""


@dataclass(frozen=True)
class Chart:
    """Named obstacle outlines in local ENU metres about the origin.

    `warnings` are problems the reader fixed on its own (invalid geometry repaired, holes
    filled); the caller shows or logs them, since the chart it got is not quite the file.
    """

    origin_lat_deg: float
    origin_lon_deg: float
    names: tuple[str, ...]
    polygons: tuple[Polygon, ...]
    origin_alt_m: float = 0.0
    source: str = ""
    warnings: tuple[str, ...] = ()
    channels: tuple[Channel, ...] = ()
    """Narrow channels marked on the chart (rule 9): water, not obstacles."""

    def frame(self) -> LocalFrame:
        """The local frame the polygons are expressed in."""
        return LocalFrame(self.origin_lat_deg, self.origin_lon_deg, self.origin_alt_m)

    def obstacle_set(self, margin_m: float = 0.0) -> ObstacleSet:
        """The outlines grown by a safety margin (round joins), ready for the planner."""
        if not math.isfinite(margin_m) or margin_m < 0.0:
            raise ValueError(f"margin_m must be a finite number >= 0, got {margin_m!r}")
        if margin_m == 0.0:
            return ObstacleSet(self.polygons, self.names)
        grown = [p.buffer(margin_m, quad_segs=MARGIN_QUAD_SEGMENTS) for p in self.polygons]
        return ObstacleSet(grown, self.names)
