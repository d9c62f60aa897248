"""The track figure: own track by mode over obstacles and AIS contacts, with its direction.

Planned first (`track_plan`: what is drawn where, in local metres, with everything the
drawing needs, so a plan can be handed to the drawing process) and then drawn with matplotlib;
the legend lists only what is drawn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from papf_companion.analysis.figures import (
    NO_MODE,
    NO_MODE_COLOUR,
    TIMEOUT,
    LegendEntry,
    clock_title,
    legend_handles,
    mode_colours,
    mode_runs,
    save_png,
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


def _contact_line(a: Analysis, contact: Any, cxy: np.ndarray, doc: dict[str, Any]
                  ) -> ContactLine:
    heading = None
    if len(cxy) >= 2:
        d = cxy[-1] - cxy[-2]
        heading = math.atan2(float(d[1]), float(d[0]))
    line = ContactLine(str(contact.name or contact.mmsi), np.asarray(cxy, float), heading)
    cpa = doc.get("cpa")
    if cpa and cpa["distance_m"] <= CONTACT_VIEW_M and a.frame is not None:
        own = a.frame.to_local(cpa["own"]["lat_deg"], cpa["own"]["lon_deg"])
        oth = a.frame.to_local(cpa["contact"]["lat_deg"], cpa["contact"]["lon_deg"])
        line.cpa = ((float(own[0]), float(own[1])), (float(oth[0]), float(oth[1])))
        line.cpa_m = float(cpa["distance_m"])
    return line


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
    plan.obstacles = [(np.asarray(poly.exterior.coords), name,
                       (poly.representative_point().x, poly.representative_point().y))
                      for poly, name in zip(a.obstacles, a.obstacle_names, strict=True)]
    plan.contacts = [_contact_line(a, c, cxy, doc) for c, cxy, doc in a.contacts]
    plan.far_contacts = sum(1 for _c, _xy, doc in a.contacts
                            if doc.get("cpa") and doc["cpa"]["distance_m"] > CONTACT_VIEW_M)
    return plan


def draw_track(p: TrackPlan) -> Any:
    """The track figure (a matplotlib Figure, no pyplot) of a plan."""
    from matplotlib.figure import Figure

    w, h = TRACK_SIZE_PX
    fig = Figure(figsize=(w / 100, h / 100), dpi=100)
    fig.text(70 / w, 1 - 10 / h, p.title, fontsize=9, fontweight="bold", va="top")
    map_h = 590 / MAP_ASPECT
    ax = fig.add_axes((70 / w, 1 - (34 + map_h) / h, 590 / w, map_h / h))
    if p.bounds is None:
        ax.set_axis_off()
        ax.text(0.5, 0.5, "no position in this log", transform=ax.transAxes, ha="center",
                va="center", fontsize=12)
        return fig
    x0, y0, x1, y1 = p.bounds
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.grid(True, color="#dddddd", lw=0.6)
    ax.set_axisbelow(True)
    ax.tick_params(labelsize=8)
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
    ax.set_xlabel("east (m)", fontsize=8)
    ax.set_ylabel("north (m)", fontsize=8)
    ax.legend(handles=legend_handles(p.legend), loc="upper left", bbox_to_anchor=(1.02, 1.0),
              fontsize=7.5, frameon=False, borderaxespad=0.0)
    return fig


def plot_track(a: Analysis, title: str | None, path: str | Path) -> None:
    """Write the track figure as a PNG."""
    save_png(draw_track(track_plan(a, title)), path)
