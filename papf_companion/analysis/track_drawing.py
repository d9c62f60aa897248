"""Drawing the track figure from its plan (`TrackPlan`: plain data and numpy arrays).

Imports nothing of the analysis, so the drawing process (`analysis.painter`) loads only this,
`series_drawing` and matplotlib, which is imported in the function that draws.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from papf_companion.analysis.series_drawing import TIMEOUT, LegendEntry, legend_handles

MAP_ASPECT = 1.2
"""Width over height of the map's axes."""
CONTACT_VIEW_M = 500.0
"""Contacts whose CPA is within this distance widen the map to show them."""
TRACK_SIZE_PX = (850, 590)


@dataclass
class ContactLine:
    """An AIS contact as drawn: its reported positions and, when framed, its CPA."""

    name: str
    xy: np.ndarray
    heading_rad: float | None
    """Direction of its last report (ENU), None with a single report."""
    cpa: tuple[tuple[float, float], tuple[float, float]] | None = None
    """(own position, contact position) at the CPA, local metres."""
    cpa_m: float = 0.0


@dataclass
class TrackPlan:
    title: str
    bounds: tuple[float, float, float, float] | None
    """(x0, y0, x1, y1) local metres; None without positions."""
    segments: list[tuple[np.ndarray, str]] = field(default_factory=list)
    """(N, 2) east/north metres and the mode label, one per run of one mode."""
    arrows: list[tuple[float, float, float, str]] = field(default_factory=list)
    """(x, y, direction ENU rad, label) along the track."""
    start: tuple[float, float] | None = None
    end: tuple[float, float] | None = None
    colours: dict[str, str] = field(default_factory=dict)
    legend: list[LegendEntry] = field(default_factory=list)
    far_contacts: int = 0
    obstacles: list[tuple[np.ndarray, str, tuple[float, float]]] = field(default_factory=list)
    """Outline (N, 2), name and a point inside for the name."""
    contacts: list[ContactLine] = field(default_factory=list)


def track_frame() -> Any:
    """The track figure before any data: the figure and its map axes with grid, tick sizes
    and axis labels (built while the log is read; `draw_track` fills it in)."""
    from matplotlib.figure import Figure

    w, h = TRACK_SIZE_PX
    fig = Figure(figsize=(w / 100, h / 100), dpi=100)
    map_h = 590 / MAP_ASPECT
    ax = fig.add_axes((70 / w, 1 - (34 + map_h) / h, 590 / w, map_h / h))
    ax.grid(True, color="#dddddd", lw=0.6)
    ax.set_axisbelow(True)
    ax.tick_params(labelsize=8)
    ax.set_xlabel("east (m)", fontsize=8)
    ax.set_ylabel("north (m)", fontsize=8)
    return fig


def draw_track(p: TrackPlan, frame: Any = None) -> Any:
    """The track figure (a matplotlib Figure, no pyplot) of a plan, drawn on a fresh
    `track_frame()` unless one is given."""
    fig = track_frame() if frame is None else frame
    w, h = TRACK_SIZE_PX
    fig.text(70 / w, 1 - 10 / h, p.title, fontsize=9, fontweight="bold", va="top")
    ax = fig.axes[0]
    if p.bounds is None:
        ax.set_axis_off()
        ax.text(0.5, 0.5, "no position in this log", transform=ax.transAxes, ha="center",
                va="center", fontsize=12)
        return fig
    x0, y0, x1, y1 = p.bounds
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    for xy, name, (cx, cy) in p.obstacles:
        ax.fill(xy[:, 0], xy[:, 1], facecolor="#c8a165", alpha=0.8, edgecolor="#6b4f2a")
        ax.text(cx, cy, name, fontsize=7, color="#3b2a10", ha="center", va="center")
    for c in p.contacts:
        ax.plot(c.xy[:, 0], c.xy[:, 1], color="#555555", lw=0.9, ls="--")
        if c.heading_rad is not None:
            ax.plot(*c.xy[-1], ls="none", marker=(3, 0, math.degrees(c.heading_rad) - 90.0),
                    markersize=7, color="#555555")
        if c.cpa is not None:
            (ox, oy), (cx, cy) = c.cpa
            ax.plot([ox, cx], [oy, cy], color=TIMEOUT, lw=1.0, ls="--")
            ax.annotate(f"{c.name}\nCPA {c.cpa_m:.0f} m", (cx, cy), xytext=(4, 0),
                        textcoords="offset points", fontsize=6.5, color="#555555", va="center")
    from matplotlib.collections import LineCollection

    ax.add_collection(LineCollection([seg for seg, _label in p.segments], linewidths=1.8,
                                     colors=[p.colours[label] for _seg, label in p.segments]))
    if p.arrows:
        arr = np.array([(x, y, ang) for x, y, ang, _label in p.arrows])
        ax.quiver(arr[:, 0], arr[:, 1], np.cos(arr[:, 2]), np.sin(arr[:, 2]),
                  color=[p.colours[label] for *_xya, label in p.arrows], pivot="mid",
                  angles="xy", scale=70, width=0.0035, headwidth=4, headlength=5,
                  headaxislength=4.5, edgecolor="#000000", linewidth=0.5, zorder=4)
    if p.start is not None and p.end is not None:
        # A ring round the start and a small square at the end: on a loop both show.
        ax.plot(*p.start, ls="none", marker="o", markersize=14, markerfacecolor="none",
                markeredgecolor="#1a9850", markeredgewidth=2.2, zorder=5)
        ax.annotate("start", p.start, xytext=(9, 8), textcoords="offset points", fontsize=7,
                    color="#1a6630")
        ax.plot(*p.end, ls="none", marker="s", markersize=6, color="#000000", zorder=6)
        ax.annotate("end", p.end, xytext=(9, -10), textcoords="offset points", fontsize=7)
    if p.far_contacts:
        ax.text(0.01, 0.01, f"{p.far_contacts} AIS contact(s) with CPA over "
                f"{CONTACT_VIEW_M:.0f} m not framed", transform=ax.transAxes, fontsize=7,
                color="#555555")
    ax.legend(handles=legend_handles(p.legend), loc="upper left", bbox_to_anchor=(1.02, 1.0),
              fontsize=7.5, frameon=False, borderaxespad=0.0)
    return fig
