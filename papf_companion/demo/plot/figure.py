"""The track figure put together: the map axes, the title, then the layers in drawing order.

The order matters: land and tracks first, then the canvas is drawn once so the label placer
works in the final transforms, then everything labelled, most important first.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt

from papf_companion.demo.labels import LabelPlacer
from papf_companion.demo.plot.frame import Bounds, frame_bounds
from papf_companion.demo.plot.layers import (
    draw_approaches,
    draw_chart,
    draw_events,
    draw_goals,
    draw_vessels,
    label_goals,
    label_obstacles,
    label_times,
    label_vessels,
    outline_points,
)
from papf_companion.demo.plot.panel import draw_panel, title_lines
from papf_companion.demo.plot.style import DPI, MAP_HEIGHT_IN, OWN, PANEL_WIDTH_IN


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

    draw_chart(ax, cfg)
    colours = draw_vessels(ax, states, bounds)
    draw_goals(ax, summary.get("goals", []))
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
        placer.avoid_points(outline_points(poly, bounds))
    label_goals(placer, summary.get("goals", []))
    marks = draw_events(ax, placer, states, summary)
    draw_approaches(ax, placer, states, summary, colours)
    label_vessels(placer, states, summary, colours, bounds)
    label_obstacles(placer, cfg, bounds)
    if own_xy:
        placer.place(f"start {states[0]['t_s']:.0f} s", own_xy[0], fontsize=8, color=OWN,
                     weight="bold", zorder=9)
    label_times(ax, placer, states)
    draw_panel(fig, ax, summary, colours, marks)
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
