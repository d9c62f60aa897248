"""The demo's track figure: what the own ship did, framed on its voyage, judged by truth.

The frame is the own ship's voyage (its track, its goals, the obstacles near it, with a margin),
never a vessel's whole route: traffic that spans kilometres would otherwise squeeze the voyage
into a strip. On it: each closest approach as a line between the two nearest hull/outline points,
labelled with distance and time; collisions, near misses, failsafes, HOLD requests and the
vehicle's guided-timeout stops; the goals with their acceptance circles; and time labels placed
by distance travelled so they never pile up. The title says OK, or why the run failed.
"""

from __future__ import annotations

import itertools
import math
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import shapely
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from shapely.geometry import LineString, Point, Polygon

from papf_companion.demo.labels import LabelPlacer
from papf_companion.demo.summary import hull, position_at

NEAR_MIN_M = 100.0
"""An obstacle or vessel within this of the own track belongs in the frame..."""
NEAR_FRACTION = 0.2
"""...or within this fraction of the voyage's larger extent, when that is more."""
MARGIN_FRACTION = 0.08
MARGIN_MIN_M = 25.0
MIN_ASPECT = 0.6
"""Neither side of the frame is shorter than this fraction of the other."""
APPROACH_DRAWN_WITHIN_M = 100.0
"""Closest approaches farther than this are listed beside the map but not drawn on it."""
TIME_LABEL_SPACING_PT = 40.0
"""A time label is skipped when its point is closer than this to one already labelled."""
TIME_CANDIDATES = 120
"""Candidate time-label positions, evenly spaced by distance travelled."""
STOP_RUN_GAP_S = 20.0
"""Vehicle stops this close together share one label."""
PANEL_EVENTS = 14
"""Events listed beside the map (the rest are counted)."""
AVOID_GRID = 150
"""Land is sampled this many times across the frame for the label placer."""
MAP_HEIGHT_IN = 8.6
PANEL_WIDTH_IN = 3.6
DPI = 110

OWN = "#1f5fa8"
VESSEL_COLOURS = ("#d62728", "#8e44ad", "#e67e22", "#16a085", "#8c564b")
LAND, LAND_EDGE = "#d8c48f", "#6b5a2e"
GOAL = "#2ca02c"
MARKS = {
    "collision": ("X", "#c0392b", 13, "collision"),
    "near_miss": ("^", "#e67e22", 10, "near miss"),
    "failsafe": ("D", "#c2185b", 9, "failsafe"),
    "hold": ("s", "#222222", 8, "HOLD requested"),
    "guided_timeout": ("v", "#7f4f24", 8, "vehicle stop: no guided target"),
}

Bounds = tuple[float, float, float, float]


def frame_bounds(own_xy: Sequence[tuple[float, float]], goals: Sequence[dict[str, float]],
                 obstacles: Sequence[Polygon], vessel_points: Sequence[tuple[float, float]]
                 ) -> Bounds:
    """(x0, x1, y0, y1) framing the voyage: own track, goals, and what came near it."""
    pts = [*own_xy]
    for g in goals:
        r = g["acceptance_radius_m"]
        pts += [(g["x_m"] - r, g["y_m"] - r), (g["x_m"] + r, g["y_m"] + r)]
    if not pts:  # no voyage at all: show the chart
        for poly in obstacles:
            minx, miny, maxx, maxy = poly.bounds
            pts += [(minx, miny), (maxx, maxy)]
    if not pts:
        pts = [(-100.0, -100.0), (100.0, 100.0)]
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    span = max(max(xs) - min(xs), max(ys) - min(ys), 1.0)
    near_m = max(NEAR_MIN_M, NEAR_FRACTION * span)
    track = LineString(own_xy) if len(own_xy) > 1 else Point(own_xy[0]) if own_xy else None
    if track is not None:
        for poly in obstacles:
            if track.distance(poly) <= near_m:
                minx, miny, maxx, maxy = poly.bounds
                xs += [minx, maxx]
                ys += [miny, maxy]
        for x, y in vessel_points:
            if track.distance(Point(x, y)) <= near_m:
                xs.append(x)
                ys.append(y)
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    margin = max(MARGIN_MIN_M, MARGIN_FRACTION * max(x1 - x0, y1 - y0))
    x0, x1, y0, y1 = x0 - margin, x1 + margin, y0 - margin, y1 + margin
    w, h = x1 - x0, y1 - y0
    if w < MIN_ASPECT * h:
        grow = 0.5 * (MIN_ASPECT * h - w)
        x0, x1 = x0 - grow, x1 + grow
    elif h < MIN_ASPECT * w:
        grow = 0.5 * (MIN_ASPECT * w - h)
        y0, y1 = y0 - grow, y1 + grow
    return x0, x1, y0, y1


def title_lines(name: str, summary: dict[str, Any]) -> tuple[str, list[str], str]:
    """(verdict, reasons wrapped to lines, figures) for the figure's title."""
    ok = summary.get("ok", not summary.get("failure_reasons"))
    verdict = f"{name}: {'OK' if ok else 'FAILED'}"
    reasons = summary.get("failure_reasons", [])
    wrapped = textwrap.wrap("; ".join(reasons), 95) if reasons else []
    d = summary.get("final_goal_distance_m")
    figures = (f"{summary['goals_reached']}/{summary['goals_total']} goals, "
               f"{summary['time_s']:.0f} s simulated, {summary['distance_m']:.0f} m travelled, "
               f"{summary['collisions']} collisions, {summary['near_misses']} near misses, "
               f"{len(summary.get('failsafe_events', []))} failsafes"
               + ("" if d is None or reasons else f", final distance to goal {d:.1f} m"))
    return verdict, wrapped, figures


def plot_track(path: Path, scenario: Path, states: list[dict[str, Any]], cfg: Any,
               summary: dict[str, Any]) -> None:
    """Write the track figure of one demo run to `path` (PNG)."""
    fig = track_figure(scenario.stem, states, cfg, summary)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def track_figure(name: str, states: Sequence[dict[str, Any]], cfg: Any,
                 summary: dict[str, Any]) -> Any:
    """The figure itself; the title texts carry gid "title", the map is the first axes."""
    own_xy = [(s["own"]["x_m"], s["own"]["y_m"]) for s in states]
    approaches = summary.get("closest_approaches", {})
    vessel_pts = [tuple(a["other_xy_m"]) for k, a in approaches.items()
                  if k.startswith("vessel:")]
    bounds = frame_bounds(own_xy, summary.get("goals", []), cfg.chart.polygons, vessel_pts)
    verdict, reasons, figures = title_lines(name, summary)
    fig, ax = _figure(bounds, title_in=0.75 + 0.17 * len(reasons))
    ok = not reasons
    fig.text(0.5, 1 - 0.12 / fig.get_figheight(), verdict, ha="center", va="top",
             fontsize=13, weight="bold", color="#1e7d32" if ok else "#b71c1c", gid="title")
    top_in = 0.42
    for line, colour in [*((r, "#b71c1c") for r in reasons), (figures, "#333333")]:
        fig.text(0.5, 1 - top_in / fig.get_figheight(), line, ha="center", va="top",
                 fontsize=8.5, color=colour, gid="title")
        top_in += 0.17

    _chart(ax, cfg)
    colours = _vessels(ax, states, bounds)
    _goals(ax, summary.get("goals", []))
    if own_xy:
        ax.plot(*zip(*own_xy, strict=True), color=OWN, lw=2.2, zorder=6, solid_capstyle="round")
        ax.plot(*own_xy[0], marker="o", ms=8, mfc="white", mec=OWN, mew=2, zorder=8)
        ax.plot(*own_xy[-1], marker="o", ms=6, color=OWN, zorder=8)
    ax.set_xlim(bounds[0], bounds[1])
    ax.set_ylim(bounds[2], bounds[3])
    fig.canvas.draw()  # fixes the transforms the label placer works in
    placer = LabelPlacer(ax)
    placer.avoid_points(own_xy)
    for poly in cfg.chart.polygons:
        placer.avoid_points(_outline_points(poly, bounds))
    _goal_labels(placer, summary.get("goals", []))
    marks = _events(ax, placer, states, summary)
    _approaches(ax, placer, states, summary, colours)
    _vessel_names(placer, states, summary, colours, bounds)
    _obstacle_names(placer, cfg, bounds)
    if own_xy:
        placer.place(f"start {states[0]['t_s']:.0f} s", own_xy[0], fontsize=8, color=OWN,
                     weight="bold", zorder=9)
    _time_labels(ax, placer, states)
    _panel(fig, ax, summary, colours, marks)
    return fig


def _figure(bounds: Bounds, title_in: float) -> tuple[Any, Any]:
    """A figure whose map axes has the frame's aspect ratio, a title band and a side panel."""
    x0, x1, y0, y1 = bounds
    aspect = (x1 - x0) / (y1 - y0)
    map_h = MAP_HEIGHT_IN
    map_w = map_h * aspect
    if map_w > 11.0:
        map_w, map_h = 11.0, 11.0 / aspect
    left, bottom, top = 0.8, 0.55, title_in
    fig_w = left + map_w + 0.3 + PANEL_WIDTH_IN
    fig_h = bottom + map_h + top
    fig = plt.figure(figsize=(fig_w, fig_h), dpi=DPI)
    ax = fig.add_axes((left / fig_w, bottom / fig_h, map_w / fig_w, map_h / fig_h))
    ax.set_aspect("equal", adjustable="box")
    ax.set_autoscale_on(False)
    ax.set_xlabel("x east (m)", fontsize=8)
    ax.set_ylabel("y north (m)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.25, lw=0.6)
    ax.set_facecolor("#f4f8fb")
    return fig, ax


def _chart(ax: Any, cfg: Any) -> None:
    for poly in cfg.chart.polygons:
        ax.fill(*poly.exterior.xy, color=LAND, ec=LAND_EDGE, lw=1.0, zorder=2)
        if cfg.chart.margin_m > 0:
            ax.plot(*poly.buffer(cfg.chart.margin_m).exterior.xy, color=LAND_EDGE, lw=0.6,
                    ls=":", zorder=2)


def _obstacle_names(placer: LabelPlacer, cfg: Any, bounds: Bounds) -> None:
    """Each obstacle's name beside its outline (above it where there is room)."""
    for name, poly in zip(cfg.chart.names, cfg.chart.polygons, strict=True):
        minx, _, maxx, maxy = poly.bounds
        x = 0.5 * (minx + maxx)
        if _inside(x, maxy, bounds):
            placer.place(name, (x, maxy), prefer=(0.0, 1.0), fontsize=7.5, color="#4a3d1c",
                         style="italic", zorder=3)


def _outline_points(poly: Polygon, bounds: Bounds) -> list[tuple[float, float]]:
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


def _vessel_tracks(states: Sequence[dict[str, Any]]) -> dict[int, list[tuple[float, ...]]]:
    tracks: dict[int, list[tuple[float, ...]]] = {}
    for s in states:
        for v in s.get("vessels", []):
            tracks.setdefault(v["mmsi"], []).append(
                (s["t_s"], v["x_m"], v["y_m"], v.get("heading_deg", 0.0)))
    return tracks


def _inside(x: float, y: float, b: Bounds) -> bool:
    return b[0] <= x <= b[1] and b[2] <= y <= b[3]


def _vessels(ax: Any, states: Sequence[dict[str, Any]], bounds: Bounds) -> dict[str, str]:
    """Vessel tracks (clipped by the frame) with direction arrows; their colours by MMSI."""
    colours: dict[str, str] = {}
    for i, (mmsi, pts) in enumerate(sorted(_vessel_tracks(states).items())):
        col = VESSEL_COLOURS[i % len(VESSEL_COLOURS)]
        colours[str(mmsi)] = col
        ax.plot([p[1] for p in pts], [p[2] for p in pts], color=col, lw=1.3, ls="--",
                zorder=4, clip_on=True)
        visible = [p for p in pts if _inside(p[1], p[2], bounds)]
        if _inside(pts[-1][1], pts[-1][2], bounds):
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


def _goals(ax: Any, goals: Sequence[dict[str, float]]) -> None:
    for g in goals:
        ax.add_patch(plt.Circle((g["x_m"], g["y_m"]), g["acceptance_radius_m"], fc=GOAL,
                                alpha=0.25, ec=GOAL, lw=1.2, zorder=5))
        ax.plot(g["x_m"], g["y_m"], marker="*", ms=13, color=GOAL, mec="#145a14", zorder=7)


def _goal_labels(placer: LabelPlacer, goals: Sequence[dict[str, float]]) -> None:
    placer.avoid_points([(g["x_m"], g["y_m"]) for g in goals])
    for i, g in enumerate(goals):
        placer.place(f"goal {i + 1} (within {g['acceptance_radius_m']:g} m)",
                     (g["x_m"], g["y_m"]), prefer=(1.0, 0.0), fontsize=8, color="#145a14",
                     weight="bold", zorder=11)


def _event_points(summary: dict[str, Any]) -> list[tuple[str, float, str | None]]:
    """(kind, t_s, label) of everything worth a marker, in time order; a run of stops shares
    one label (the others have None)."""
    names = _names(summary)
    out = []
    for e in summary.get("truth_events", []):
        kind = e.get("event")
        if kind in ("collision", "near_miss"):
            key = e.get("with", "")
            ident = key.partition(":")[2]
            who = names.get(ident, ident)
            dist = "" if kind == "collision" else f" {e.get('distance_m', 0.0):.1f} m"
            out.append((kind, e["t_s"], f"{MARKS[kind][3]}: {who}{dist}, {e['t_s']:.0f} s"))
    for f in summary.get("failsafe_events", []):
        out.append(("failsafe", f["t_s"], f"failsafe: {f['reason']}, {f['t_s']:.0f} s"))
    for h in summary.get("hold_requests", []):
        out.append(("hold", h["t_s"], f"HOLD ({h['reason']}), {h['t_s']:.0f} s"))
    for run in _runs(summary.get("guided_timeout_t_s") or [], STOP_RUN_GAP_S):
        what = "vehicle stop" if len(run) == 1 else f"vehicle stop x{len(run)}"
        when = f"{run[0]:.0f} s" if len(run) == 1 else f"{run[0]:.0f}-{run[-1]:.0f} s"
        out.append(("guided_timeout", run[0], f"{what}, {when}"))
        out += [("guided_timeout", t, None) for t in run[1:]]
    return sorted(out, key=lambda e: e[1])


def _runs(times: Sequence[float], gap_s: float) -> list[list[float]]:
    """Times grouped into runs whose neighbours are at most `gap_s` apart."""
    runs: list[list[float]] = []
    for t in sorted(times):
        if runs and t - runs[-1][-1] <= gap_s:
            runs[-1].append(t)
        else:
            runs.append([t])
    return runs


def _events(ax: Any, placer: LabelPlacer, states: Sequence[dict[str, Any]],
            summary: dict[str, Any]) -> set[str]:
    """Markers (and labels where they fit) for every event; the kinds drawn, for the legend."""
    kinds: set[str] = set()
    priority = {"collision": 0, "near_miss": 1, "failsafe": 2, "hold": 3, "guided_timeout": 4}
    points = []
    for kind, t, label in _event_points(summary):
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


def _approaches(ax: Any, placer: LabelPlacer, states: Sequence[dict[str, Any]],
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


def _names(summary: dict[str, Any]) -> dict[str, str]:
    return {mmsi: v["name"] for mmsi, v in summary.get("vessels", {}).items()}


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


def _vessel_names(placer: LabelPlacer, states: Sequence[dict[str, Any]],
                  summary: dict[str, Any], colours: dict[str, str], bounds: Bounds) -> None:
    """Each vessel's name where its track first shows in the frame."""
    names = _names(summary)
    for mmsi, pts in sorted(_vessel_tracks(states).items()):
        visible = [p for p in pts if _inside(p[1], p[2], bounds)]
        if not visible:
            continue
        _, x, y, _ = visible[min(len(visible) - 1, 4)]
        placer.place(names.get(str(mmsi), str(mmsi)), (x, y), fontsize=8.5, weight="bold",
                     color=colours.get(str(mmsi), "black"), zorder=11)


def _time_labels(ax: Any, placer: LabelPlacer, states: Sequence[dict[str, Any]]) -> None:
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


def _panel(fig: Any, ax: Any, summary: dict[str, Any], colours: dict[str, str],
           marks: set[str]) -> None:
    """The legend and the run's numbers beside the map."""
    box = ax.get_position()
    x = box.x1 + 0.25 / fig.get_figwidth()
    names = _names(summary)
    handles: list[Any] = [Line2D([], [], color=OWN, lw=2.2, label="own ship (truth)")]
    for mmsi, col in colours.items():
        handles.append(Line2D([], [], color=col, lw=1.3, ls="--",
                              label=f"{names.get(mmsi, mmsi)} (MMSI {mmsi})"))
    if colours:
        handles.append(Line2D([], [], marker="o", color="#777777", ms=6, ls="none",
                              label="vessel at the end of the run"))
    handles.append(Patch(fc=LAND, ec=LAND_EDGE, label="obstacle (dotted: planning margin)"))
    handles.append(Line2D([], [], color=GOAL, marker="*", ms=11, ls="none",
                          label="goal and acceptance circle"))
    handles.append(Line2D([], [], color="#555555", lw=1.4, marker="o", ms=3.5,
                          label="closest approach (hull to outline)"))
    for kind in MARKS:
        if kind in marks:
            marker, colour, size, label = MARKS[kind]
            handles.append(Line2D([], [], marker=marker, color=colour, ms=size * 0.8, ls="none",
                                  label=label))
    leg = fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(x, box.y1),
                     fontsize=7.5, frameon=False, borderaxespad=0.0)
    fig.canvas.draw()
    leg_box = leg.get_window_extent().transformed(fig.transFigure.inverted())
    fig.text(x, leg_box.y0 - 0.02, "\n".join(_panel_lines(summary)), va="top", ha="left",
             fontsize=7.2, family="monospace", linespacing=1.4)


def _panel_lines(summary: dict[str, Any]) -> list[str]:
    lines = ["closest approach", f"(hull to outline, truth; drawn within "
                                 f"{APPROACH_DRAWN_WITHIN_M:g} m)"]
    for a in sorted(summary.get("closest_approaches", {}).values(), key=lambda a: a["t_s"]):
        lines.append(f" {a['name'][:14]:<14} {a['distance_m']:6.1f} m {a['t_s']:5.0f} s")
    d = summary.get("final_goal_distance_m")
    if d is not None:
        i = summary.get("final_goal_index", 0)
        r = summary["goals"][i]["acceptance_radius_m"] if summary.get("goals") else math.nan
        lines += ["", f"goal {i + 1}: final distance", f" {d:.1f} m (accept within {r:g} m)"]
    lines += ["", "events"]
    events = [label for _, _, label in _event_points(summary) if label is not None]
    for label in events[:PANEL_EVENTS]:
        lines.append(" " + textwrap.shorten(label, 48, placeholder="..."))
    if len(events) > PANEL_EVENTS:
        lines.append(f" ... and {len(events) - PANEL_EVENTS} more")
    if not events:
        lines.append(" none")
    keep = summary.get("keepup")
    lines += ["", "service keep-up"]
    if keep:
        age = keep.get("telemetry_age_s") or {}
        gap = keep.get("target_interval_s") or {}
        lines += [f" telemetry age p99 {_num(age.get('p99'))} s, max {_num(age.get('max'))} s",
                  f"   (limit {_num(keep.get('limit_telemetry_age_s'))} s)",
                  f" target interval p99 {_num(gap.get('p99'))} s,",
                  f"   max {_num(gap.get('max'))} s (limit "
                  f"{_num(keep.get('limit_target_interval_s'))} s)",
                  f" late cycles {keep.get('late_cycles')}, gaps {keep.get('target_gaps')}"]
    else:
        lines.append(" not reported")
    lines.append(f" behind events {summary.get('behind_events', 0)}")
    n = summary.get("guided_timeouts")
    lines.append(f" vehicle guided timeouts {'unknown' if n is None else n}")
    return lines


def _num(v: Any) -> str:
    return "-" if not isinstance(v, int | float) else f"{v:.3g}"
