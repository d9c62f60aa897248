"""What the track figure draws and labels on its map, one function per layer.

Land (with its planning margin), vessel tracks, goals, event markers, closest approaches with
both hulls to scale, and the labels (names, goals, events, times) placed by `LabelPlacer` so
they never overlap each other or land.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import shapely
from shapely.geometry import Polygon

from papf_companion.demo.labels import LabelPlacer
from papf_companion.demo.plot.events import event_points, vessel_names
from papf_companion.demo.plot.frame import Bounds, inside
from papf_companion.demo.plot.style import (
    APPROACH_DRAWN_WITHIN_M,
    GOAL,
    LAND,
    LAND_EDGE,
    MARKS,
    OWN,
    VESSEL_COLOURS,
)
from papf_companion.demo.summary import hull, position_at

TIME_LABEL_SPACING_PT = 40.0
"""A time label is skipped when its point is closer than this to one already labelled."""
TIME_CANDIDATES = 120
"""Candidate time-label positions, evenly spaced by distance travelled."""
AVOID_GRID = 150
"""Land is sampled this many times across the frame for the label placer."""


def draw_chart(ax: Any, cfg: Any) -> None:
    for poly in cfg.chart.polygons:
        ax.fill(*poly.exterior.xy, color=LAND, ec=LAND_EDGE, lw=1.0, zorder=2)
        if cfg.chart.margin_m > 0:
            ax.plot(*poly.buffer(cfg.chart.margin_m).exterior.xy, color=LAND_EDGE, lw=0.6,
                    ls=":", zorder=2)


def label_obstacles(placer: LabelPlacer, cfg: Any, bounds: Bounds) -> None:
    """Each obstacle's name beside its outline (above it where there is room)."""
    for name, poly in zip(cfg.chart.names, cfg.chart.polygons, strict=True):
        minx, _, maxx, maxy = poly.bounds
        x = 0.5 * (minx + maxx)
        if inside(x, maxy, bounds):
            placer.place(name, (x, maxy), prefer=(0.0, 1.0), fontsize=7.5, color="#4a3d1c",
                         style="italic", zorder=3)


def outline_points(poly: Polygon, bounds: Bounds) -> list[tuple[float, float]]:
    """Points along an outline and across its inside (within the frame), so no label is drawn
    over land."""
    step = (bounds[1] - bounds[0]) / AVOID_GRID
    ring = poly.exterior
    n = min(max(int(ring.length / step), 8), 50 * AVOID_GRID)
    pts = [(p.x, p.y) for p in (ring.interpolate(i / n, normalized=True) for i in range(n))]
    minx, miny, maxx, maxy = poly.bounds
    xs = np.arange(max(minx, bounds[0]), min(maxx, bounds[1]) + step, step)
    ys = np.arange(max(miny, bounds[2]), min(maxy, bounds[3]) + step, step)
    if xs.size and ys.size:
        gx, gy = (a.ravel() for a in np.meshgrid(xs, ys))
        inside = shapely.contains_xy(poly, gx, gy)
        pts += list(zip(gx[inside].tolist(), gy[inside].tolist(), strict=True))
    return pts


def vessel_tracks(states: Sequence[dict[str, Any]]) -> dict[int, list[tuple[float, ...]]]:
    tracks: dict[int, list[tuple[float, ...]]] = {}
    for s in states:
        for v in s.get("vessels", []):
            tracks.setdefault(v["mmsi"], []).append(
                (s["t_s"], v["x_m"], v["y_m"], v.get("heading_deg", 0.0)))
    return tracks


def draw_vessels(ax: Any, states: Sequence[dict[str, Any]], bounds: Bounds) -> dict[str, str]:
    """Vessel tracks (clipped by the frame) with direction arrows; their colours by MMSI."""
    colours: dict[str, str] = {}
    for i, (mmsi, pts) in enumerate(sorted(vessel_tracks(states).items())):
        col = VESSEL_COLOURS[i % len(VESSEL_COLOURS)]
        colours[str(mmsi)] = col
        ax.plot([p[1] for p in pts], [p[2] for p in pts], color=col, lw=1.3, ls="--",
                zorder=4, clip_on=True)
        visible = [p for p in pts if inside(p[1], p[2], bounds)]
        if inside(pts[-1][1], pts[-1][2], bounds):
            ax.plot(pts[-1][1], pts[-1][2], marker="o", ms=6, color=col, mec="white", mew=0.8,
                    zorder=5)
        moving = [(a, b) for a, b in zip(visible, visible[8:], strict=False)
                  if math.hypot(b[1] - a[1], b[2] - a[2]) > 1.0]
        for frac in (0.25, 0.75):
            if moving:
                a, b = moving[int(frac * (len(moving) - 1))]
                ax.annotate("", (b[1], b[2]), xytext=(a[1], a[2]), zorder=4,
                            arrowprops={"arrowstyle": "-|>", "color": col, "lw": 1.3,
                                        "mutation_scale": 14})
    return colours


def draw_goals(ax: Any, goals: Sequence[dict[str, float]]) -> None:
    for g in goals:
        ax.add_patch(plt.Circle((g["x_m"], g["y_m"]), g["acceptance_radius_m"], fc=GOAL,
                                alpha=0.25, ec=GOAL, lw=1.2, zorder=5))
        ax.plot(g["x_m"], g["y_m"], marker="*", ms=13, color=GOAL, mec="#145a14", zorder=7)


def label_goals(placer: LabelPlacer, goals: Sequence[dict[str, float]]) -> None:
    placer.avoid_points([(g["x_m"], g["y_m"]) for g in goals])
    for i, g in enumerate(goals):
        placer.place(f"goal {i + 1} (within {g['acceptance_radius_m']:g} m)",
                     (g["x_m"], g["y_m"]), prefer=(1.0, 0.0), fontsize=8, color="#145a14",
                     weight="bold", zorder=11)


def draw_events(ax: Any, placer: LabelPlacer, states: Sequence[dict[str, Any]],
            summary: dict[str, Any]) -> set[str]:
    """Markers (and labels where they fit) for every event; the kinds drawn, for the legend."""
    kinds: set[str] = set()
    priority = {"collision": 0, "near_miss": 1, "failsafe": 2, "hold": 3, "guided_timeout": 4}
    points = []
    for kind, t, label in event_points(summary):
        xy = position_at(states, t)
        if xy is None:
            continue
        marker, colour, size, _ = MARKS[kind]
        ax.plot(*xy, marker=marker, ms=size, color=colour, mec="white", mew=0.8, zorder=10,
                ls="none")
        kinds.add(kind)
        points.append((priority[kind], t, kind, xy, label))
    placer.avoid_points([p[3] for p in points])
    for _, _, kind, xy, label in sorted(points, key=lambda p: (p[0], p[1])):
        if label is None:
            continue
        placer.place(label, xy, fontsize=7.5, color=MARKS[kind][1], weight="bold", zorder=11,
                     bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                           "alpha": 0.8})
    return kinds


def draw_approaches(ax: Any, placer: LabelPlacer, states: Sequence[dict[str, Any]],
                summary: dict[str, Any], colours: dict[str, str]) -> None:
    """The closest approach to each vessel and obstacle: hulls, the gap, distance and time."""
    geo_hull = _own_hull_size(summary)
    for key, a in sorted(summary.get("closest_approaches", {}).items()):
        if a["distance_m"] > APPROACH_DRAWN_WITHIN_M:
            continue
        kind, _, ident = key.partition(":")
        (ox, oy), (tx, ty) = a["own_xy_m"], a["other_xy_m"]
        col = colours.get(ident, LAND_EDGE) if kind == "vessel" else "#5d4a1f"
        ax.plot([ox, tx], [oy, ty], color=col, lw=1.4, zorder=9, solid_capstyle="butt")
        ax.plot([ox, tx], [oy, ty], ls="none", marker="o", ms=3.5, color=col, zorder=9)
        if kind == "vessel":
            _draw_hulls_at(ax, states, a["t_s"], int(ident), col, geo_hull, summary)
        label = f"{a['name']}: {a['distance_m']:.1f} m at {a['t_s']:.0f} s"
        placer.avoid_points([(ox + f * (tx - ox), oy + f * (ty - oy))
                             for f in (i / 12 for i in range(13))])
        placer.place(label, (0.5 * (ox + tx), 0.5 * (oy + ty)), prefer=(ty - oy, ox - tx),
                     leader=col, fontsize=7.5, color=col, zorder=11,
                     bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": col, "lw": 0.6,
                           "alpha": 0.9})


def _own_hull_size(summary: dict[str, Any]) -> tuple[float, float]:
    own = summary.get("own_hull") or {"length_m": 2.0, "beam_m": 1.0}
    return float(own["length_m"]), float(own["beam_m"])


def _draw_hulls_at(ax: Any, states: Sequence[dict[str, Any]], t_s: float, mmsi: int,
                   colour: str, own_size: tuple[float, float], summary: dict[str, Any]) -> None:
    """Both hulls to scale at the moment of closest approach, the vessel's as a filled shape."""
    state = min(states, key=lambda s: abs(s["t_s"] - t_s), default=None)
    if state is None:
        return
    size = summary.get("vessels", {}).get(str(mmsi))
    for v in state.get("vessels", []):
        if v["mmsi"] == mmsi and size:
            poly = hull(v["x_m"], v["y_m"], v.get("heading_deg", 0.0), size["length_m"],
                        size["beam_m"])
            ax.fill(*poly.exterior.xy, color=colour, alpha=0.8, zorder=8)
    own = state["own"]
    poly = hull(own["x_m"], own["y_m"], own.get("heading_deg", 0.0), *own_size)
    ax.fill(*poly.exterior.xy, color=OWN, zorder=8)


def label_vessels(placer: LabelPlacer, states: Sequence[dict[str, Any]],
                  summary: dict[str, Any], colours: dict[str, str], bounds: Bounds) -> None:
    """Each vessel's name where its track first shows in the frame."""
    names = vessel_names(summary)
    for mmsi, pts in sorted(vessel_tracks(states).items()):
        visible = [p for p in pts if inside(p[1], p[2], bounds)]
        if not visible:
            continue
        _, x, y, _ = visible[min(len(visible) - 1, 4)]
        placer.place(names.get(str(mmsi), str(mmsi)), (x, y), fontsize=8.5, weight="bold",
                     color=colours.get(str(mmsi), "black"), zorder=11)


def label_times(ax: Any, placer: LabelPlacer, states: Sequence[dict[str, Any]]) -> None:
    """Elapsed time along the own track, by distance travelled, skipping crowded spots."""
    if len(states) < 2:
        return
    cum = [0.0]
    for a, b in itertools.pairwise(states):
        cum.append(cum[-1] + math.hypot(b["own"]["x_m"] - a["own"]["x_m"],
                                        b["own"]["y_m"] - a["own"]["y_m"]))
    step = cum[-1] / TIME_CANDIDATES
    if step <= 0.0:
        return
    next_m = step  # the start has its own label
    placed_px: list[tuple[float, float]] = [placer.to_px(states[0]["own"]["x_m"],
                                                         states[0]["own"]["y_m"])]
    min_px = TIME_LABEL_SPACING_PT * placer.px_per_pt()
    for i, (s, d) in enumerate(zip(states, cum, strict=True)):
        if d < next_m:
            continue
        next_m = d + step
        x, y = s["own"]["x_m"], s["own"]["y_m"]
        px, py = placer.to_px(x, y)
        if any(math.hypot(px - qx, py - qy) < min_px for qx, qy in placed_px):
            continue
        a, b = states[max(i - 2, 0)]["own"], states[min(i + 2, len(states) - 1)]["own"]
        normal = (b["y_m"] - a["y_m"], a["x_m"] - b["x_m"])  # to starboard of the track
        if placer.place(f"{s['t_s']:.0f} s", (x, y), prefer=normal, fontsize=6.5, color=OWN,
                        zorder=7, gid="time", bbox={"boxstyle": "square,pad=0.05", "fc": "white",
                                                    "ec": "none", "alpha": 0.7}):
            placed_px.append((px, py))
            ax.plot(x, y, marker="o", ms=3, color=OWN, mec="white", mew=0.5, zorder=7)
