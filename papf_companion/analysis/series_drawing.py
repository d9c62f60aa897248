"""Drawing the heading and speed figure from its plan, and what both figures draw alike.

The plans (`SeriesPlan` here, `track_drawing.TrackPlan`) are plain data and numpy arrays, so
this module and `track_drawing` import nothing of the analysis: the drawing process
(`analysis.painter`) imports only them and matplotlib's object interface (a `Figure` on the
Agg canvas, no pyplot), which is imported in the functions that draw.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

ARMED_SHARE = (0.0, 0.04)
"""The armed strip: the bottom 4 % of each panel."""
ARMED_COLOUR = "#b00020"
GAP_COLOUR = "#808080"
ACHIEVED = "#1f3a5f"
COMMANDED = "#ff7f0e"
TIMEOUT = "#d62728"
COMPASS = {-180: "180 S", -90: "270 W", 0: "0 N", 90: "90 E", 180: "180 S", 270: "270 W",
           360: "0 N"}
"""Heading tick labels: compass degrees and the cardinal point, north at a gridline."""


@dataclass
class LegendEntry:
    """One legend line: what is drawn, in which colour, as what."""

    label: str
    colour: str
    kind: str = "line"
    """"line", "dash", "thick", "patch" or a marker ("O" a ring, "s", ">")."""
    alpha: float = 1.0


@dataclass
class SeriesPlan:
    """The time series figure, in seconds from the start of the log."""

    title: str
    t0_s: float
    xlim: tuple[float, float]
    heading: tuple[np.ndarray, np.ndarray] | None
    heading_source: str
    ground: tuple[np.ndarray, np.ndarray] | None
    forward: tuple[np.ndarray, np.ndarray] | None
    heading_holds: list[tuple[float, float, float]]
    heading_ylim: tuple[float, float]
    """(0, 360), or (-180, 180) for a log that mostly points about north (fewer wraps)."""
    speed_holds: list[tuple[float, float, float]]
    speed_ylim: tuple[float, float]
    modes: list[tuple[float, float, str]]
    armed: list[tuple[float, float]]
    gaps: list[tuple[float, float]]
    reboots: list[float]
    timeouts: list[float]
    colours: dict[str, str]
    notes: dict[str, str] = field(default_factory=dict)
    """A panel ("heading", "speed") without data, and what it says instead."""


def _holds_line(holds: Sequence[tuple[float, float, float]]) -> tuple[np.ndarray, np.ndarray]:
    xs: list[float] = []
    ys: list[float] = []
    for a, b, v in holds:
        xs += [a, b, math.nan]
        ys += [v, v, math.nan]
    return np.array(xs), np.array(ys)


def decimate(t: np.ndarray, y: np.ndarray, xlim: tuple[float, float], columns: int
             ) -> tuple[np.ndarray, np.ndarray]:
    """At most four points (first, lowest, highest, last) per pixel column of each unbroken
    piece: the drawn line looks the same, NaN breaks stay where they were, and drawing a
    day-long log costs what a short one does."""
    if t.size <= 4 * columns or not xlim[1] > xlim[0]:
        return t, y
    ok = np.isfinite(t) & np.isfinite(y)
    piece = np.cumsum(~ok)[ok]
    tf, yf = t[ok], y[ok]
    col = np.clip(((tf - xlim[0]) / (xlim[1] - xlim[0]) * columns).astype(np.int64), 0,
                  columns)
    key = piece * (columns + 1) + col
    if tf.size < 2 or np.any(np.diff(key) < 0):
        return t, y  # not in time order: drawn as it is
    starts = np.r_[0, np.flatnonzero(np.diff(key)) + 1]
    ends = np.r_[starts[1:], tf.size] - 1
    mid = 0.5 * (tf[starts] + tf[ends])
    tt = np.column_stack((tf[starts], mid, mid, tf[ends]))
    yy = np.column_stack((yf[starts], np.minimum.reduceat(yf, starts),
                          np.maximum.reduceat(yf, starts), yf[ends]))
    new_piece = np.r_[False, piece[starts][1:] != piece[starts][:-1]]
    tt, yy = tt.ravel(), yy.ravel()
    at = np.flatnonzero(new_piece) * 4
    return np.insert(tt, at, np.nan), np.insert(yy, at, np.nan)


def legend_handles(entries: Sequence[LegendEntry]) -> list[Any]:
    """Matplotlib legend handles for the entries (only what is drawn is listed)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    out: list[Any] = []
    for e in entries:
        if e.kind == "patch":
            out.append(Patch(facecolor=e.colour, alpha=e.alpha, label=e.label))
        elif e.kind in ("line", "dash", "thick"):
            out.append(Line2D([], [], color=e.colour, label=e.label,
                              lw=2.4 if e.kind == "thick" else 1.2,
                              ls="--" if e.kind == "dash" else "-"))
        else:
            ring = e.kind == "O"
            out.append(Line2D([], [], ls="none", marker="o" if ring else e.kind,
                              markersize=10 if ring else 7, label=e.label,
                              markerfacecolor="none" if ring else e.colour,
                              markeredgecolor=e.colour if ring else "#000000",
                              markeredgewidth=2.0 if ring else 0.6))
    return out


def _background(ax: Any, p: SeriesPlan) -> None:
    for lo, hi, label in p.modes:
        ax.axvspan(lo, hi, color=p.colours[label], alpha=0.13, lw=0)
    for lo, hi in p.gaps:
        ax.axvspan(lo, hi, color=GAP_COLOUR, alpha=0.35, lw=0)
    for lo, hi in p.armed:
        ax.axvspan(lo, hi, *ARMED_SHARE, color=ARMED_COLOUR, alpha=0.55, lw=0)
    for x in p.timeouts:
        ax.axvline(x, color=TIMEOUT, lw=1.0, ls="--")
    for x in p.reboots:
        ax.axvline(x, color="#000000", lw=1.4, ls="--")


SERIES_SIZE_PX = (1050, 620)
SERIES_COLUMNS = 770
"""Pixel columns of the time axis: what a drawn series is decimated to."""


def timeseries_frame() -> Any:
    """The heading and speed figure before any data: the figure, its two axes (time shared),
    grid, tick sizes and axis labels. The drawing process builds it while the log is still
    being read; `draw_timeseries` fills it in."""
    from matplotlib.figure import Figure

    w, h = SERIES_SIZE_PX
    fig = Figure(figsize=(w / 100, h / 100), dpi=100)
    ax_h = fig.add_axes((74 / w, 1 - 300 / h, 756 / w, 266 / h))
    ax_v = fig.add_axes((74 / w, 1 - 572 / h, 756 / w, 254 / h), sharex=ax_h)
    ax_h.tick_params(labelbottom=False)
    for ax in (ax_h, ax_v):
        ax.grid(True, color="#dddddd", lw=0.6)
        ax.set_axisbelow(True)
        ax.tick_params(labelsize=8)
    ax_h.set_ylabel("heading (deg, compass)", fontsize=9)
    ax_v.set_ylabel("speed (m/s)", fontsize=9)
    ax_v.set_xlabel("time since the start of the log (s, vehicle clock)", fontsize=8)
    return fig


def make_ticks(fig: Any, count: int) -> None:
    """Create `count` ticks on every axis of a frame ahead of time (they are made as the
    figure is drawn otherwise, several milliseconds each); unused ones are not drawn."""
    for ax in fig.axes:
        ax.xaxis.get_major_ticks(count)
        ax.yaxis.get_major_ticks(count)


def draw_timeseries(p: SeriesPlan, frame: Any = None) -> Any:
    """The heading and speed figure (a matplotlib Figure, no pyplot) of a plan, drawn on a
    fresh `timeseries_frame()` unless one is given."""
    fig = timeseries_frame() if frame is None else frame
    w, h = SERIES_SIZE_PX
    ax_h, ax_v = fig.axes
    ax_h.set_xlim(*p.xlim)
    ax_h.set_ylim(*p.heading_ylim)
    ax_v.set_ylim(*p.speed_ylim)
    ht = np.arange(p.heading_ylim[0], p.heading_ylim[1] + 1.0, 45.0)
    ax_h.set_yticks(ht, [COMPASS.get(int(v), f"{v % 360:.0f}") for v in ht])
    for ax in (ax_h, ax_v):
        _background(ax, p)
    if p.heading is not None:
        ax_h.plot(*decimate(*p.heading, p.xlim, SERIES_COLUMNS), color=ACHIEVED, lw=1.0,
                  label="achieved")
    if p.heading_holds:
        ax_h.plot(*_holds_line(p.heading_holds), color=COMMANDED, lw=2.2)
    if p.ground is not None and p.forward is not None:
        ax_v.plot(*decimate(*p.ground, p.xlim, SERIES_COLUMNS), color="#9aa5b1", lw=1.0,
                  label="ground speed")
        ax_v.plot(*decimate(*p.forward, p.xlim, SERIES_COLUMNS), color=ACHIEVED, lw=1.0,
                  label="achieved")
    if p.speed_holds:
        ax_v.plot(*_holds_line(p.speed_holds), color=COMMANDED, lw=2.2)
    for key, ax in (("heading", ax_h), ("speed", ax_v)):
        if key in p.notes:
            ax.text(0.5, 0.5, p.notes[key], transform=ax.transAxes, ha="center", va="center",
                    fontsize=10, color="#555555")
    fig.text(74 / w, 1 - 10 / h, p.title, fontsize=9, fontweight="bold", va="top")
    kw = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": 7.5,
          "frameon": False, "borderaxespad": 0.0}
    ax_h.legend(handles=legend_handles(heading_legend(p)), **kw)
    ax_v.legend(handles=legend_handles(speed_legend(p)), **kw)
    return fig


def heading_legend(p: SeriesPlan) -> list[LegendEntry]:
    entries = []
    if p.heading is not None:
        entries.append(LegendEntry(f"achieved ({p.heading_source})", ACHIEVED))
    if p.heading_holds:
        entries.append(LegendEntry("commanded", COMMANDED, "thick"))
    return entries + _band_entries(p)


def speed_legend(p: SeriesPlan) -> list[LegendEntry]:
    entries = []
    if p.ground is not None:
        entries += [LegendEntry("ground speed", "#9aa5b1"),
                    LegendEntry("achieved (along heading)", ACHIEVED)]
    if p.speed_holds:
        entries.append(LegendEntry("commanded", COMMANDED, "thick"))
    if p.timeouts:
        entries.append(LegendEntry("guided timeout", TIMEOUT, "dash"))
    if p.reboots:
        entries.append(LegendEntry("reboot", "#000000", "dash"))
    return entries


def _band_entries(p: SeriesPlan) -> list[LegendEntry]:
    seen: list[str] = []
    for _lo, _hi, label in p.modes:
        if label not in seen:
            seen.append(label)
    out = [LegendEntry(m, p.colours[m], "patch", 0.3) for m in seen]
    if p.armed:
        out.append(LegendEntry("armed (strip)", ARMED_COLOUR, "patch", 0.55))
    if p.gaps:
        out.append(LegendEntry("no data / link gap", GAP_COLOUR, "patch", 0.35))
    return out


PNG_OPTIONS = {"compress_level": 1}
"""zlib level 1: several times quicker than the default 6; flat-coloured figures pack well."""


def save_png(fig: Any, path: str | Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).print_png(str(path), pil_kwargs=PNG_OPTIONS)
