"""The two figures of a log: the track over the chart, and heading and speed against time.

Both use the same colour per flight mode (in order of first appearance), so a stretch of the
track and its band in the time series can be matched by eye. Legends sit beside the axes,
never on the data. Figures are drawn on matplotlib's Agg canvas directly (no pyplot state, no
GUI backend) with fixed margins: measuring every label for a tight layout cost more than the
drawing itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from papf_companion.analysis.guided import Hold
from papf_companion.analysis.heartbeats import Span, mode_at
from papf_companion.analysis.summary import Analysis
from papf_companion.analysis.track import enu_rad_to_compass_deg

PALETTE = ("#1f77b4", "#2ca02c", "#d62728", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf", "#bcbd22", "#7f7f7f")
NO_MODE = "(no heartbeat)"
DPI = 100
MAP_ASPECT = 1.2
"""Width over height of the map's axes."""
CONTACT_VIEW_M = 500.0
"""Contacts whose CPA is within this distance widen the map to show them."""
PNG_COMPRESSION = 3
"""zlib level: the default 6 takes twice as long for files a few per cent smaller."""
LEGEND_BESIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0,
                 "fontsize": 7}


def _save(fig: Figure, path: str | Path) -> None:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=DPI, pil_kwargs={"compress_level": PNG_COMPRESSION})


def mode_colours(modes: Sequence[Span]) -> dict[str, str]:
    colours: dict[str, str] = {}
    for s in modes:
        if s.label not in colours:
            colours[s.label] = PALETTE[len(colours) % len(PALETTE)]
    colours.setdefault(NO_MODE, "#444444")
    return colours


def _runs(labels: np.ndarray) -> list[tuple[int, int, str]]:
    """(start, end inclusive, label) of each run of one label."""
    out: list[tuple[int, int, str]] = []
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            out.append((start, i - 1, str(labels[start])))
            start = i
    return out


def _bounds(a: Analysis) -> tuple[float, float, float, float]:
    pts = [a.xy_m]
    for poly in a.obstacles:
        pts.append(np.asarray(poly.exterior.coords))
    if a.frame is not None:
        for _c, _cxy, doc in a.contacts:
            cpa = doc.get("cpa")
            if cpa and cpa["distance_m"] <= CONTACT_VIEW_M:
                pts.append(np.array([a.frame.to_local(**cpa["contact"])]))
    allp = np.vstack([p for p in pts if len(p)])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = max(20.0, 0.08 * float(max(hi - lo)))
    lo, hi = lo - pad, hi + pad
    # Widen the narrow side so the equal-aspect map fills the axes instead of a strip.
    width, height = hi - lo
    centre = (lo + hi) / 2.0
    if width < MAP_ASPECT * height:
        width = MAP_ASPECT * height
    else:
        height = width / MAP_ASPECT
    return (centre[0] - width / 2, centre[1] - height / 2, centre[0] + width / 2,
            centre[1] + height / 2)


def plot_track(a: Analysis, title: str, path: str | Path) -> None:
    """Write the track figure as a PNG."""
    _save(track_figure(a, title), path)


def plot_timeseries(a: Analysis, title: str, path: str | Path) -> None:
    """Write the heading and speed figure as a PNG."""
    _save(timeseries_figure(a, title), path)


def track_figure(a: Analysis, title: str) -> Figure:
    """Own track coloured by mode over obstacles, contacts and their CPA."""
    fig = Figure(figsize=(8.5, 6.5))
    ax = fig.add_subplot()
    fig.subplots_adjust(left=0.1, right=0.78, bottom=0.08, top=0.94)
    colours = mode_colours(a.modes)
    if a.track is None or not len(a.track):
        ax.text(0.5, 0.5, "no position in this log", ha="center", va="center",
                transform=ax.transAxes, fontsize=12)
        ax.set_axis_off()
    else:
        x0, y0, x1, y1 = _bounds(a)
        for poly, name in zip(a.obstacles, a.obstacle_names, strict=True):
            ax.fill(*poly.exterior.xy, color="#c8a165", alpha=0.8, ec="#6b4f2a", lw=0.8)
            c = poly.representative_point()
            ax.annotate(name, (c.x, c.y), fontsize=7, ha="center", color="#3b2a10")
        labels = mode_at(a.modes, a.track.t_s)
        labels[labels == ""] = NO_MODE
        seen: set[str] = set()
        for s, e, label in _runs(labels):
            seg = a.xy_m[max(s - 1, 0) : e + 1]
            ax.plot(seg[:, 0], seg[:, 1], color=colours[label], lw=1.6,
                    label=label if label not in seen else None)
            seen.add(label)
        ax.plot(*a.xy_m[0], "ko", ms=5, label="start")
        ax.plot(*a.xy_m[-1], "ks", ms=5, label="end")
        far = 0
        for contact, cxy, doc in a.contacts:
            ax.plot(cxy[:, 0], cxy[:, 1], "--", lw=0.9, color="#555555")
            ax.plot(*cxy[-1], ">", ms=4, color="#555555")
            cpa = doc.get("cpa")
            if cpa and cpa["distance_m"] > CONTACT_VIEW_M:
                far += 1
            elif cpa and a.frame is not None:
                own = a.frame.to_local(cpa["own"]["lat_deg"], cpa["own"]["lon_deg"])
                oth = a.frame.to_local(cpa["contact"]["lat_deg"], cpa["contact"]["lon_deg"])
                ax.plot([own[0], oth[0]], [own[1], oth[1]], ":", color="#d62728", lw=0.9)
                name = contact.name or str(contact.mmsi)
                ax.annotate(f"{name}\nCPA {cpa['distance_m']:.0f} m", oth, fontsize=6,
                            color="#555555")
        if far:
            ax.text(0.01, 0.01, f"{far} AIS contact(s) with CPA over {CONTACT_VIEW_M:.0f} m "
                    "not framed", transform=ax.transAxes, fontsize=7, color="#555555")
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        ax.set_xlabel("east (m)")
        ax.set_ylabel("north (m)")
        ax.grid(alpha=0.3)
        ax.legend(**LEGEND_BESIDE)
    ax.set_title(title, fontsize=10)
    return fig


def _mode_bands(ax: Axes, modes: Sequence[Span], colours: dict[str, str]) -> None:
    for s in modes:
        ax.axvspan(s.start_t_s, max(s.end_t_s, s.start_t_s), color=colours[s.label], alpha=0.12,
                   lw=0)


def circular_mean_deg(deg: np.ndarray) -> float:
    """The mean direction of compass angles (0 for none)."""
    if deg.size == 0:
        return 0.0
    r = np.radians(deg)
    return float(np.degrees(math.atan2(float(np.sin(r).mean()), float(np.cos(r).mean()))))


def around(deg: np.ndarray, centre_deg: float) -> np.ndarray:
    """Compass angles as values within 180 deg of the centre (the axis runs centre +- 180)."""
    return centre_deg + np.mod(np.asarray(deg, dtype=float) - centre_deg + 180.0, 360.0) - 180.0


def _wrapped_line(t: np.ndarray, deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Break the line where the heading wraps round the axis, instead of drawing across."""
    if t.size < 2:
        return t, deg
    cut = np.flatnonzero(np.abs(np.diff(deg)) > 180.0) + 1
    return np.insert(t, cut, np.nan), np.insert(deg, cut, np.nan)


def _holds(ax: Axes, holds: Sequence[Hold], centre_deg: float | None, label: str) -> None:
    first = True
    for h in holds:
        v = h.value
        if centre_deg is not None:
            v = float(around(enu_rad_to_compass_deg(np.array([h.value])), centre_deg)[0])
        ax.plot([h.start_t_s, h.end_t_s], [v, v], color="#ff7f0e", lw=2.0,
                label=label if first else None)
        first = False


def _heading_axis(ax: Axes, centre_deg: float) -> None:
    """centre +- 180 deg, ticks on the compass points, labelled as compass headings."""
    lo = centre_deg - 180.0
    ax.set_ylim(lo, lo + 360.0)
    ticks = np.arange(math.ceil(lo / 90.0) * 90.0, lo + 360.0 + 1e-9, 90.0)
    ax.set_yticks(ticks)
    ax.set_yticklabels([f"{t % 360.0:.0f}" for t in ticks])
    ax.set_ylabel("heading (deg, compass)")


def timeseries_figure(a: Analysis, title: str) -> Figure:
    """Heading and speed against vehicle time, commanded over achieved, on mode bands.

    The heading axis is centred on the mean heading, so a run about north (or any heading)
    stays in one piece instead of jumping between 0 and 360.
    """
    fig = Figure(figsize=(10.5, 6))
    ax_h, ax_v = fig.subplots(2, 1, sharex=True)
    fig.subplots_adjust(left=0.07, right=0.8, bottom=0.09, top=0.94, hspace=0.08)
    colours = mode_colours(a.modes)
    for ax in (ax_h, ax_v):
        _mode_bands(ax, a.modes, colours)
        for item in a.summary["guided_timeouts"]:
            ax.axvline(item["t_s"], color="#d62728", ls="--", lw=0.8)
        ax.grid(alpha=0.3)
    deg = np.zeros(0)
    if a.heading is not None and a.heading.t_s.size:
        deg = enu_rad_to_compass_deg(a.heading.heading_enu_rad)
    held = enu_rad_to_compass_deg(np.array([h.value for h in a.heading_holds]))
    centre = circular_mean_deg(np.concatenate((deg, held)))
    if deg.size and a.heading is not None:
        t, d = _wrapped_line(a.heading.t_s, around(deg, centre))
        ax_h.plot(t, d, color="#1f3a5f", lw=0.9, label=f"achieved ({a.heading.source})")
    _holds(ax_h, a.heading_holds, centre, "commanded")
    _heading_axis(ax_h, centre)
    if a.track is not None and len(a.track):
        ax_v.plot(a.track.t_s, a.track.speed_mps, color="#9aa5b1", lw=0.8, label="ground speed")
        ax_v.plot(a.track.t_s, a.forward_speed_mps, color="#1f3a5f", lw=0.9,
                  label="achieved (along heading)")
    _holds(ax_v, a.speed_holds, None, "commanded")
    ax_v.set_ylabel("speed (m/s)")
    ax_v.set_xlabel("vehicle time (s)")
    handles = [Patch(color=colours[m], alpha=0.3, label=m) for m in colours if m != NO_MODE
               and any(s.label == m for s in a.modes)]
    line_handles, _ = ax_h.get_legend_handles_labels()
    if line_handles or handles:
        ax_h.legend(handles=line_handles + handles, **LEGEND_BESIDE)
    if a.summary["guided_timeouts"]:
        ax_v.plot([], [], color="#d62728", ls="--", lw=0.8, label="guided timeout")
    if ax_v.get_legend_handles_labels()[0]:
        ax_v.legend(**LEGEND_BESIDE)
    ax_h.set_title(title, fontsize=10)
    return fig
