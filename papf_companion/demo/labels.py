"""Text labels that never pile up: each goes where it overlaps nothing already placed.

Placement works in display (pixel) coordinates, so it holds at any figure scale: a label tries a
ring of offsets around its anchor and takes the first whose box is clear of every box placed so
far, of the obstacles registered (markers, track points) and of the axes' edges; when none is
clear, the label is left out rather than drawn over another.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.text import Text
from matplotlib.transforms import Bbox

RADII_PT = (5.0, 10.0, 18.0, 28.0)
"""Distances of a label from its anchor, nearest first (points)."""
DIRECTIONS = 12
"""Directions tried at each distance."""


def _ring(prefer_rad: float | None) -> list[tuple[float, float, str, str]]:
    """(dx, dy, ha, va) candidates: the label's nearest edge sits at the offset."""
    out = []
    for r in RADII_PT:
        angles = [2.0 * math.pi * k / DIRECTIONS for k in range(DIRECTIONS)]
        if prefer_rad is not None:
            angles.sort(key=lambda a: -math.cos(a - prefer_rad))
        for a in angles:
            c, s = math.cos(a), math.sin(a)
            ha = "left" if c > 0.3 else "right" if c < -0.3 else "center"
            va = "bottom" if s > 0.3 else "top" if s < -0.3 else "center"
            out.append((r * c, r * s, ha, va))
    return out


class LabelPlacer:
    """Places annotations on one axes without overlaps; draw the data before placing."""

    def __init__(self, ax: Any, pad_px: float = 2.0) -> None:
        self.ax = ax
        self.fig = ax.figure
        self.renderer = self.fig.canvas.get_renderer()
        self.pad_px = pad_px
        self.boxes: list[Bbox] = []
        self.points_px = np.empty((0, 2))
        self.scale = self.fig.dpi / 72.0

    def to_px(self, x: float, y: float) -> tuple[float, float]:
        px, py = self.ax.transData.transform((x, y))
        return float(px), float(py)

    def avoid_points(self, xy: list[tuple[float, float]]) -> None:
        """Data points labels must not cover (the own track, markers)."""
        if xy:
            px = self.ax.transData.transform(np.asarray(xy, dtype=float))
            self.points_px = np.vstack([self.points_px, px])

    def px_per_pt(self) -> float:
        return self.scale

    def place(self, text: str, xy: tuple[float, float], *, prefer: tuple[float, float] | None =
              None, leader: str | None = None, **kwargs: Any) -> Any:
        """Annotate `xy` with `text` at the first clear offset; None when nothing is clear.

        ``prefer`` is a direction (dx, dy) in data units: offsets pointing that way go first.
        ``leader`` is a colour: a label set further out is joined to its anchor by a thin line.
        """
        prefer_rad = None
        if prefer is not None and (prefer[0] or prefer[1]):
            prefer_rad = math.atan2(prefer[1], prefer[0])
        axes_box = self.ax.get_window_extent(self.renderer)
        for dx, dy, ha, va in _ring(prefer_rad):
            arrow = None
            if leader is not None and math.hypot(dx, dy) > RADII_PT[1]:
                arrow = {"arrowstyle": "-", "color": leader, "lw": 0.6, "shrinkA": 0,
                         "shrinkB": 0}
            ann = self.ax.annotate(text, xy, xytext=(dx, dy), textcoords="offset points",
                                   ha=ha, va=va, arrowprops=arrow, **kwargs)
            # the text's own box: a leader may cross other things, the text may not
            ann.update_positions(self.renderer)
            box = Text.get_window_extent(ann, self.renderer).padded(self.pad_px * self.scale)
            if self._clear(box, axes_box):
                self.boxes.append(box)
                return ann
            ann.remove()
        return None

    def _clear(self, box: Bbox, axes_box: Bbox) -> bool:
        if not (axes_box.x0 <= box.x0 and box.x1 <= axes_box.x1 and axes_box.y0 <= box.y0
                and box.y1 <= axes_box.y1):
            return False
        if any(box.overlaps(b) for b in self.boxes):
            return False
        p = self.points_px
        inside = (p[:, 0] >= box.x0) & (p[:, 0] <= box.x1) & (p[:, 1] >= box.y0) & \
            (p[:, 1] <= box.y1)
        return not bool(inside.any())
