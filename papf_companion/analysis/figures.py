"""The two figures of a log: the track over the chart, and heading and speed against time.

Both use the same colour per flight mode (in order of first appearance), so a stretch of the
track and its band in the time series can be matched by eye.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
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
    """Own track coloured by mode over obstacles, contacts and their CPA."""
    fig, ax = plt.subplots(figsize=(7.5, 6.5))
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
        ax.legend(loc="best", fontsize=7)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _mode_bands(ax: Axes, modes: Sequence[Span], colours: dict[str, str]) -> None:
    for s in modes:
        ax.axvspan(s.start_t_s, max(s.end_t_s, s.start_t_s), color=colours[s.label], alpha=0.12,
                   lw=0)


def _wrapped_line(t: np.ndarray, deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Break the line where the heading wraps through north, instead of drawing across."""
    if t.size < 2:
        return t, deg
    cut = np.flatnonzero(np.abs(np.diff(deg)) > 180.0) + 1
    return np.insert(t, cut, np.nan), np.insert(deg, cut, np.nan)


def _holds(ax: Axes, holds: Sequence[Hold], compass: bool, label: str) -> None:
    first = True
    for h in holds:
        v = float(enu_rad_to_compass_deg(np.array([h.value]))[0]) if compass else h.value
        ax.plot([h.start_t_s, h.end_t_s], [v, v], color="#ff7f0e", lw=2.0,
                label=label if first else None)
        first = False


def plot_timeseries(a: Analysis, title: str, path: str | Path) -> None:
    """Heading and speed against vehicle time, commanded over achieved, on mode bands."""
    fig, (ax_h, ax_v) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    colours = mode_colours(a.modes)
    for ax in (ax_h, ax_v):
        _mode_bands(ax, a.modes, colours)
        for item in a.summary["guided_timeouts"]:
            ax.axvline(item["t_s"], color="#d62728", ls="--", lw=0.8)
        ax.grid(alpha=0.3)
    if a.heading is not None and a.heading.t_s.size:
        t, deg = _wrapped_line(a.heading.t_s, enu_rad_to_compass_deg(a.heading.heading_enu_rad))
        ax_h.plot(t, deg, color="#1f3a5f", lw=0.9, label=f"achieved ({a.heading.source})")
    _holds(ax_h, a.heading_holds, True, "commanded")
    ax_h.set_ylim(0, 360)
    ax_h.set_yticks(range(0, 361, 90))
    ax_h.set_ylabel("heading (deg, compass)")
    if a.track is not None and len(a.track):
        ax_v.plot(a.track.t_s, a.track.speed_mps, color="#9aa5b1", lw=0.8, label="ground speed")
        ax_v.plot(a.track.t_s, a.forward_speed_mps, color="#1f3a5f", lw=0.9,
                  label="achieved (along heading)")
    _holds(ax_v, a.speed_holds, False, "commanded")
    ax_v.set_ylabel("speed (m/s)")
    ax_v.set_xlabel("vehicle time (s)")
    handles = [Patch(color=colours[m], alpha=0.3, label=m) for m in colours if m != NO_MODE
               and any(s.label == m for s in a.modes)]
    line_handles, _ = ax_h.get_legend_handles_labels()
    if line_handles or handles:
        ax_h.legend(handles=line_handles + handles, fontsize=7, loc="upper right", ncol=2)
    if a.summary["guided_timeouts"]:
        ax_v.plot([], [], color="#d62728", ls="--", lw=0.8, label="guided timeout")
    if ax_v.get_legend_handles_labels()[0]:
        ax_v.legend(fontsize=7, loc="upper right")
    ax_h.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
