"""The demo's track figure: the true own track over the chart, vessel tracks, time marks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

MARK_EVERY_S = 60.0


def plot_track(path: Path, scenario: Path, states: list[dict[str, Any]], cfg: Any,
               summary: dict[str, Any]) -> None:
    """Own track (truth), obstacles (with the planning margin), vessels and marks each minute."""
    fig, ax = plt.subplots(figsize=(7.5, 9.0), dpi=110)
    for name, poly in zip(cfg.chart.names, cfg.chart.polygons, strict=True):
        x, y = poly.exterior.xy
        ax.fill(x, y, color="#c8b27d", ec="#6b5a2e", lw=1.0, zorder=2)
        if cfg.chart.margin_m > 0:
            gx, gy = poly.buffer(cfg.chart.margin_m).exterior.xy
            ax.plot(gx, gy, color="#6b5a2e", lw=0.6, ls=":", zorder=2)
        c = poly.representative_point()
        ax.annotate(name, (c.x, c.y), fontsize=7, ha="center", zorder=5)
    vessels: dict[int, list[tuple[float, float, float]]] = {}
    own = [(s["t_s"], s["own"]["x_m"], s["own"]["y_m"]) for s in states]
    for s in states:
        for v in s.get("vessels", []):
            vessels.setdefault(v["mmsi"], []).append((s["t_s"], v["x_m"], v["y_m"]))
    colours = ["#d62728", "#9467bd", "#ff7f0e", "#17becf", "#8c564b"]
    for i, (mmsi, pts) in enumerate(sorted(vessels.items())):
        col = colours[i % len(colours)]
        ax.plot([p[1] for p in pts], [p[2] for p in pts], color=col, lw=1.2, ls="--",
                label=f"vessel {mmsi} (min {summary['min_vessel_distance_m'].get(str(mmsi))} m)",
                zorder=3)
        _marks(ax, pts, col)
    if own:
        ax.plot([p[1] for p in own], [p[2] for p in own], color="#1f77b4", lw=2.0,
                label="own ship (truth)", zorder=4)
        _marks(ax, own, "#1f77b4", label=True)
    if cfg.origin is not None:
        from papf_companion.geodesy import LocalFrame
        from papf_companion.service.config import waypoint_local

        frame = LocalFrame(*cfg.origin)
        for i, wp in enumerate(cfg.goals.waypoints):
            gx, gy = waypoint_local(wp, frame)
            ax.add_patch(plt.Circle((gx, gy), wp.acceptance_radius_m, color="#2ca02c",
                                    alpha=0.4, zorder=3))
            ax.annotate(f"goal {i}", (gx, gy), fontsize=8, xytext=(6, 6),
                        textcoords="offset points")
    ok = summary["goals_reached"] == summary["goals_total"] and summary["collisions"] == 0
    ax.set_title(f"{scenario.stem}: {summary['goals_reached']}/{summary['goals_total']} goals, "
                 f"{summary['collisions']} collisions, {summary['time_s']:.0f} s, "
                 f"{summary['distance_m']:.0f} m — {'OK' if ok else 'FAILED'}", fontsize=9)
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _marks(ax: Any, pts: list[tuple[float, float, float]], colour: str,
           label: bool = False) -> None:
    next_t = 0.0
    for t, x, y in pts:
        if t >= next_t:
            ax.plot(x, y, "o", ms=3, color=colour, zorder=5)
            if label:
                ax.annotate(f"{t:.0f}s", (x, y), fontsize=6, xytext=(4, -8),
                            textcoords="offset points")
            next_t = t + MARK_EVERY_S
