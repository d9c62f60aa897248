"""The track figure: own track by mode over obstacles and AIS contacts, with its direction.

Planned first (`track_plan`: what is drawn where, in local metres) and then drawn on the
Pillow canvas; the legend lists only what is drawn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from papf_companion.analysis.canvas import Axes, Canvas, LegendEntry, nice_ticks, tick_label
from papf_companion.analysis.figures import (
    NO_MODE,
    NO_MODE_COLOUR,
    TIMEOUT,
    clock_title,
    mode_colours,
    mode_runs,
)
from papf_companion.analysis.heartbeats import mode_at
from papf_companion.analysis.summary import Analysis

MAP_ASPECT = 1.2
"""Width over height of the map's axes."""
CONTACT_VIEW_M = 500.0
"""Contacts whose CPA is within this distance widen the map to show them."""
SHORT_SHARE = 0.01
"""A mode whose stretch of track spans less than this share of the map is listed "(short)"."""
ARROWS = 10
"""Direction arrows along the track, evenly by distance."""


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
    width, height = hi - lo
    centre = (lo + hi) / 2.0
    if width < MAP_ASPECT * height:
        width = MAP_ASPECT * height
    else:
        height = width / MAP_ASPECT
    return (centre[0] - width / 2, centre[1] - height / 2, centre[0] + width / 2,
            centre[1] + height / 2)


def _arrows(xy: np.ndarray, labels: np.ndarray) -> list[tuple[float, float, float, str]]:
    """ARROWS points evenly along the path, each pointing the way the track goes there."""
    if len(xy) < 2:
        return []
    step = np.hypot(*np.diff(xy, axis=0).T)
    along = np.r_[0.0, np.cumsum(step)]
    total = float(along[-1])
    if total < 1.0:
        return []
    out = []
    for k in range(ARROWS):
        d = total * (k + 0.5) / ARROWS
        i = int(np.clip(np.searchsorted(along, d), 1, len(xy) - 1))
        # The direction over a stretch around the point, not one noisy fix to the next.
        j0 = int(np.searchsorted(along, d - total / (4 * ARROWS)))
        j1 = int(np.searchsorted(along, d + total / (4 * ARROWS)))
        j0, j1 = max(0, min(j0, i - 1)), min(len(xy) - 1, max(j1, i))
        dx, dy = xy[j1] - xy[j0]
        if math.hypot(dx, dy) == 0.0:
            continue
        share = (d - along[i - 1]) / max(along[i] - along[i - 1], 1e-9)
        x, y = xy[i - 1] + share * (xy[i] - xy[i - 1])
        out.append((float(x), float(y), math.atan2(dy, dx), str(labels[i])))
    return out


def track_plan(a: Analysis, title: str | None = None) -> TrackPlan:
    """What the track figure shows; the legend lists only what is drawn."""
    colours = mode_colours(a.modes)
    plan = TrackPlan(title or clock_title(a, "track"), None, colours=colours)
    if a.track is None or not len(a.track) or not len(a.xy_m):
        return plan
    plan.bounds = _bounds(a)
    labels = mode_at(a.modes, a.track.t_s)
    labels[labels == ""] = NO_MODE
    for s, e, label in mode_runs(labels):
        plan.segments.append((a.xy_m[max(s - 1, 0) : e + 1], label))
    plan.arrows = _arrows(a.xy_m, labels)
    plan.start = (float(a.xy_m[0, 0]), float(a.xy_m[0, 1]))
    plan.end = (float(a.xy_m[-1, 0]), float(a.xy_m[-1, 1]))
    view = plan.bounds[2] - plan.bounds[0]
    extent: dict[str, float] = {}
    for seg, label in plan.segments:
        size = float(np.hypot(*(seg.max(axis=0) - seg.min(axis=0))))
        extent[label] = max(extent.get(label, 0.0), size)
    plan.legend = [LegendEntry(m if e >= SHORT_SHARE * view else f"{m} (short)",
                               colours[m], "thick") for m, e in extent.items()]
    plan.legend += [LegendEntry("start", "#1a9850", "O"), LegendEntry("end", "#000000", "s"),
                    LegendEntry("direction", NO_MODE_COLOUR, ">")]
    if a.obstacles:
        plan.legend.append(LegendEntry("obstacle", "#c8a165", "patch", 0.8))
    if a.contacts:
        plan.legend.append(LegendEntry("AIS contact (last report >)", "#555555", "dash"))
    if any((doc.get("cpa") or {}).get("distance_m", math.inf) <= CONTACT_VIEW_M
           for _c, _xy, doc in a.contacts):
        plan.legend.append(LegendEntry("CPA", TIMEOUT, "dash"))
    plan.far_contacts = sum(1 for _c, _xy, doc in a.contacts
                            if doc.get("cpa") and doc["cpa"]["distance_m"] > CONTACT_VIEW_M)
    return plan


def draw_track(a: Analysis, p: TrackPlan, path: str | Path) -> None:
    canvas = Canvas(850, 590)
    rect = (70, 34, 660, 34 + 590 / MAP_ASPECT)
    canvas.text(rect[0], 10, p.title, 9, bold=True)
    if p.bounds is None:
        canvas.text(425, 325, "no position in this log", 12, anchor="mm")
        canvas.save(path)
        return
    x0, y0, x1, y1 = p.bounds
    ax = Axes(canvas, rect, (x0, x1), (y0, y1))
    xt = nice_ticks(x0, x1, 7)
    yt = nice_ticks(y0, y1, 6)
    xt, yt = xt[(xt >= x0) & (xt <= x1)], yt[(yt >= y0) & (yt <= y1)]
    ax.grid(xt, yt)
    for poly, name in zip(a.obstacles, a.obstacle_names, strict=True):
        ox, oy = poly.exterior.xy
        ax.fill(np.asarray(ox), np.asarray(oy), "#c8a165", 0.8, "#6b4f2a")
        c = poly.representative_point()
        ax.text(c.x, c.y, name, 7, "#3b2a10", anchor="mm")
    for contact, cxy, doc in a.contacts:
        ax.line(cxy[:, 0], cxy[:, 1], "#555555", 0.9, dash=True)
        if len(cxy) >= 2:
            d = cxy[-1] - cxy[-2]
            ax.marker(cxy[-1, 0], cxy[-1, 1], ">", 3.5, "#555555", math.atan2(d[1], d[0]))
        cpa = doc.get("cpa")
        if cpa and cpa["distance_m"] <= CONTACT_VIEW_M and a.frame is not None:
            own = a.frame.to_local(cpa["own"]["lat_deg"], cpa["own"]["lon_deg"])
            oth = a.frame.to_local(cpa["contact"]["lat_deg"], cpa["contact"]["lon_deg"])
            ax.line(np.array([own[0], oth[0]]), np.array([own[1], oth[1]]), TIMEOUT, 1.0,
                    dash=True)
            name = contact.name or str(contact.mmsi)
            ax.text(oth[0], oth[1], f"{name}", 6.5, "#555555", dx_px=4, dy_px=-10)
            ax.text(oth[0], oth[1], f"CPA {cpa['distance_m']:.0f} m", 6.5, "#555555",
                    dx_px=4, dy_px=0)
    for seg, label in p.segments:
        ax.line(seg[:, 0], seg[:, 1], p.colours[label], 1.8)
    for x, y, angle, label in p.arrows:
        ax.marker(x, y, ">", 5, p.colours[label], angle, outline="#000000")
    if p.start is not None and p.end is not None:
        # A ring round the start and a small square at the end: on a loop both show.
        ax.marker(*p.start, "O", 8, "#1a9850")
        ax.text(*p.start, "start", 7, "#1a6630", dx_px=9, dy_px=-16)
        ax.marker(*p.end, "s", 3.5, "#000000")
        ax.text(*p.end, "end", 7, "#000000", dx_px=9, dy_px=4)
    if p.far_contacts:
        ax.text(x0, y0, f"{p.far_contacts} AIS contact(s) with CPA over "
                f"{CONTACT_VIEW_M:.0f} m not framed", 7, "#555555", dx_px=6, dy_px=-16)
    canvas.clip()
    ax.finish()
    sx, sy = float(xt[1] - xt[0]) if xt.size > 1 else 1.0, float(yt[1] - yt[0]) \
        if yt.size > 1 else 1.0
    ax.ticks(xt, [tick_label(v, sx) for v in xt], yt, [tick_label(v, sy) for v in yt])
    canvas.text((rect[0] + rect[2]) / 2, rect[3] + 20, "east (m)", 8, anchor="ma")
    canvas.vertical_text(16, (rect[1] + rect[3]) / 2, "north (m)")
    canvas.legend(rect[2] + 12, rect[1], p.legend)
    canvas.save(path)


def plot_track(a: Analysis, title: str | None, path: str | Path) -> None:
    """Write the track figure as a PNG."""
    draw_track(a, track_plan(a, title), path)


