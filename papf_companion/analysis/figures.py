"""The heading and speed figure, and what both figures share (mode colours, titles).

Each figure is planned first (`timeseries_plan` here, `track_plan` in `track_figure`: what is
drawn where, in data units, testable without pixels) and then drawn with matplotlib's object
interface (a `Figure` on the Agg canvas, no pyplot), imported only when a figure is drawn:
`analysis.painter` does that in a process of its own while the log is read.
Both use the same colour per flight mode (in order of first appearance), so a stretch of the
track and its band in the time series can be matched by eye. Legends sit beside the axes and
list only what is drawn.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from papf_companion.analysis.heartbeats import Span
from papf_companion.analysis.summary import Analysis
from papf_companion.analysis.track import enu_rad_to_compass_deg

PALETTE = ("#1f77b4", "#2ca02c", "#d62728", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf", "#bcbd22", "#7f7f7f")
NO_MODE = "(no heartbeat)"
NO_MODE_COLOUR = "#444444"
GAP_MIN_S = 2.0
GAP_MEDIANS = 10.0
"""A series is broken (and the gap marked) where samples are further apart than this many
times their usual spacing, and at least GAP_MIN_S."""
MIN_SPEED_SPAN_MPS = 1.0
"""The speed axis spans at least this much, so centimetre noise at rest looks like rest."""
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


def mode_colours(modes: Sequence[Span]) -> dict[str, str]:
    colours: dict[str, str] = {}
    for s in modes:
        if s.label not in colours:
            colours[s.label] = PALETTE[len(colours) % len(PALETTE)]
    colours.setdefault(NO_MODE, NO_MODE_COLOUR)
    return colours


def mode_runs(labels: np.ndarray) -> list[tuple[int, int, str]]:
    """(start, end inclusive, label) of each run of one label."""
    out: list[tuple[int, int, str]] = []
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            out.append((start, i - 1, str(labels[start])))
            start = i
    return out


def gaps(t_s: np.ndarray) -> list[tuple[float, float]]:
    """Where a series has no samples for much longer than usual: (from, to) vehicle s."""
    if t_s.size < 3:
        return []
    dt = np.diff(t_s)
    usual = float(np.median(dt[dt > 0])) if np.any(dt > 0) else 0.0
    limit = max(GAP_MIN_S, GAP_MEDIANS * usual)
    return [(float(t_s[i]), float(t_s[i + 1])) for i in np.flatnonzero(dt > limit)]


def broken(t_s: np.ndarray, y: np.ndarray, cuts: Sequence[float] = (),
           wrap: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The series with NaN inserted at its gaps, at `cuts` (reboots) and, for an angle, where
    it wraps (a step of more than `wrap`), so no line is drawn across any of them."""
    if t_s.size < 2:
        return t_s, y
    dt = np.diff(t_s)
    usual = float(np.median(dt[dt > 0])) if np.any(dt > 0) else 0.0
    cut = dt > max(GAP_MIN_S, GAP_MEDIANS * usual)
    for c in cuts:
        cut |= (t_s[:-1] < c) & (t_s[1:] >= c)
    if wrap is not None:
        cut |= np.abs(np.diff(y)) > wrap
    at = np.flatnonzero(cut) + 1
    return np.insert(t_s.astype(float), at, np.nan), np.insert(y.astype(float), at, np.nan)


@dataclass
class LegendEntry:
    """One legend line: what is drawn, in which colour, as what."""

    label: str
    colour: str
    kind: str = "line"
    """"line", "dash", "thick", "patch" or a marker ("O" a ring, "s", ">")."""
    alpha: float = 1.0


# --- heading and speed ---------------------------------------------------------------------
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


def clock_title(a: Analysis, what: str) -> str:
    log = a.summary["log"]
    start = log.get("wall_start_utc")
    when = f", from {start[:19].replace('T', ' ')} UTC" if start else ""
    rate = log.get("vehicle_per_wall")
    fast = f" (vehicle clock x{rate:.3g})" if rate and abs(rate - 1.0) > 0.1 else ""
    return f"{log.get('file') or 'log'}: {what}{when}{fast}"


def _origin(a: Analysis) -> float:
    starts = [s.start_t_s for s in a.modes[:1]]
    log_start = a.summary["log"].get("start_t_s")
    if log_start is not None:
        starts.append(float(log_start))
    if a.track is not None and len(a.track):
        starts.append(float(a.track.t_s[0]))
    return min(starts) if starts else 0.0


def _end(a: Analysis, t0: float) -> float:
    ends = [s.end_t_s for s in a.modes[-1:]]
    log_end = a.summary["log"].get("end_t_s")
    if log_end is not None:
        ends.append(float(log_end))
    end = max(ends) if ends else t0 + 1.0
    return max(end - t0, 1.0)


def heading_floor(deg: np.ndarray) -> float:
    """0 (an axis 0..360) or -180 (-180..180, north in the middle), whichever has the line
    cross its edge less often: a boat pointing about north would otherwise jump between the
    bottom and the top of a 0..360 axis."""
    if deg.size < 2:
        return 0.0
    wraps_0 = int(np.sum(np.abs(np.diff(deg)) > 180.0))
    signed = np.where(deg >= 180.0, deg - 360.0, deg)
    wraps_180 = int(np.sum(np.abs(np.diff(signed)) > 180.0))
    return -180.0 if wraps_180 < wraps_0 else 0.0


def timeseries_plan(a: Analysis, title: str | None = None) -> SeriesPlan:
    """What the heading and speed figure shows (series broken at gaps, reboots and wraps)."""
    t0 = _origin(a)
    colours = mode_colours(a.modes)
    reboots = [t - t0 for t in a.reboot_t_s]
    series_gaps: list[tuple[float, float]] = []
    heading = None
    notes: dict[str, str] = {}
    lo_deg = 0.0
    held = enu_rad_to_compass_deg(np.array([h.value for h in a.heading_holds]))
    if a.heading is not None and a.heading.t_s.size:
        deg = enu_rad_to_compass_deg(a.heading.heading_enu_rad)
        lo_deg = heading_floor(np.concatenate((deg, held)))
        deg = np.where(deg >= lo_deg + 360.0, deg - 360.0, np.where(deg < lo_deg, deg + 360.0,
                                                                   deg))
        heading = broken(a.heading.t_s - t0, deg, reboots, wrap=180.0)
        series_gaps += gaps(a.heading.t_s - t0)
    else:
        notes["heading"] = "no heading in this log (no ATTITUDE or GLOBAL_POSITION_INT hdg)"
    ground = forward = None
    speeds: list[np.ndarray] = []
    if a.track is not None and len(a.track) and np.isfinite(a.track.speed_mps).any():
        t = a.track.t_s - t0
        ground = broken(t, a.track.speed_mps, reboots)
        forward = broken(t, a.forward_speed_mps, reboots)
        speeds += [a.track.speed_mps, a.forward_speed_mps]
        series_gaps += gaps(t)
    else:
        notes["speed"] = "no speed in this log (no position with a fix)"
    s_holds = [(h.start_t_s - t0, h.end_t_s - t0, h.value) for h in a.speed_holds]
    speeds.append(np.array([h[2] for h in s_holds]))
    allv = np.concatenate(speeds)
    allv = allv[np.isfinite(allv)]
    lo = min(0.0, float(allv.min())) if allv.size else 0.0
    hi = float(allv.max()) if allv.size else MIN_SPEED_SPAN_MPS
    hi = max(hi, lo + MIN_SPEED_SPAN_MPS)
    pad = 0.05 * (hi - lo)
    return SeriesPlan(
        title=title or clock_title(a, "heading and speed"),
        t0_s=t0,
        xlim=(0.0, _end(a, t0)),
        heading=heading,
        heading_source=a.heading.source if a.heading is not None else "",
        ground=ground,
        forward=forward,
        heading_holds=[(h.start_t_s - t0, h.end_t_s - t0,
                        float(v - 360.0 if v >= lo_deg + 360.0 else v))
                       for h, v in zip(a.heading_holds, held.tolist(), strict=True)],
        heading_ylim=(lo_deg, lo_deg + 360.0),
        speed_holds=s_holds,
        speed_ylim=(lo - pad if lo < 0 else lo, hi + pad),
        modes=[(s.start_t_s - t0, s.end_t_s - t0, s.label) for s in a.modes
               if s.end_t_s > s.start_t_s],
        armed=[(s.start_t_s - t0, s.end_t_s - t0) for s in _armed(a)],
        gaps=_merge(series_gaps + _link_gaps(a, t0)),
        reboots=reboots,
        timeouts=[item["t_s"] - t0 for item in a.summary["guided_timeouts"]],
        colours=colours,
        notes=notes,
    )


def _armed(a: Analysis) -> list[Span]:
    return [Span("armed", d["start_t_s"], d["end_t_s"])
            for d in a.summary["armed"]["intervals"] if d["end_t_s"] > d["start_t_s"]]


def _link_gaps(a: Analysis, t0: float) -> list[tuple[float, float]]:
    out = []
    for g in a.summary["link"]["gaps"]:
        if g["where"] == "between" and g["vehicle_s"]:
            out.append((g["start_t_s"] - t0, g["start_t_s"] - t0 + g["vehicle_s"]))
    return out


def _merge(spans: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for lo, hi in sorted(spans):
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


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


def draw_timeseries(p: SeriesPlan) -> Any:
    """The heading and speed figure (a matplotlib Figure, no pyplot) of a plan."""
    from matplotlib.figure import Figure

    w, h = SERIES_SIZE_PX
    fig = Figure(figsize=(w / 100, h / 100), dpi=100)
    ax_h = fig.add_axes((74 / w, 1 - 300 / h, 756 / w, 266 / h))
    ax_v = fig.add_axes((74 / w, 1 - 572 / h, 756 / w, 254 / h), sharex=ax_h)
    ax_h.set_xlim(*p.xlim)
    ax_h.set_ylim(*p.heading_ylim)
    ax_v.set_ylim(*p.speed_ylim)
    ht = np.arange(p.heading_ylim[0], p.heading_ylim[1] + 1.0, 45.0)
    ax_h.set_yticks(ht, [COMPASS.get(int(v), f"{v % 360:.0f}") for v in ht])
    ax_h.tick_params(labelbottom=False)
    for ax in (ax_h, ax_v):
        ax.grid(True, color="#dddddd", lw=0.6)
        ax.set_axisbelow(True)
        ax.tick_params(labelsize=8)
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
    ax_h.set_ylabel("heading (deg, compass)", fontsize=9)
    ax_v.set_ylabel("speed (m/s)", fontsize=9)
    ax_v.set_xlabel("time since the start of the log (s, vehicle clock)", fontsize=8)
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


def plot_timeseries(a: Analysis, title: str | None, path: str | Path) -> None:
    """Write the heading and speed figure as a PNG."""
    save_png(draw_timeseries(timeseries_plan(a, title)), path)

