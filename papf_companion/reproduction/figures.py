"""Figures of planner runs (the paper's figures 6, 7, 10 and 13-17), written with matplotlib."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import shapely

from papf_companion.planning import Goal, ObstacleSet, PlannerParams
from papf_companion.planning.fields import repulsive_potential
from papf_companion.reproduction.kinematic import Run


def static_potential_grid(
    obstacles: ObstacleSet, goal: Goal, params: PlannerParams, bounds: Sequence[float], n: int = 160
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """U_att + sum U_rep on a grid (eqs 1a, 2a); the predictive part depends on the heading."""
    x0, y0, x1, y1 = bounds
    xs, ys = np.linspace(x0, x1, n), np.linspace(y0, y1, n)
    gx, gy = np.meshgrid(xs, ys)
    d = np.hypot(gx - goal.x_m, gy - goal.y_m)
    k, dg = params.k_att, params.d_goal_parabolic_m
    u = np.where(d <= dg, 0.5 * k * d * d, dg * k * d - 0.5 * k * dg * dg)
    pts = shapely.points(gx.ravel(), gy.ravel())
    for poly in obstacles.polygons:
        rho = shapely.distance(pts, poly).reshape(gx.shape)
        rep = (
            repulsive_potential(
                np.maximum(rho, 0.5), 1.0, params.k_rep, params.d_rep_m, params.rep_goal_exponent
            )
            * d**params.rep_goal_exponent
        )
        u = u + np.where(rho > 0, rep, np.nan)
    return gx, gy, u


def _bounds(runs: Sequence[Run], obstacles: ObstacleSet, goals: Sequence[Goal]) -> list[float]:
    pts = [r.xy_m for r in runs] + [np.array([[g.x_m, g.y_m] for g in goals])]
    for p in obstacles.polygons:
        pts.append(np.asarray(p.exterior.coords))
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.08 * max(hi - lo) + 10.0
    return [lo[0] - pad, lo[1] - pad, hi[0] + pad, hi[1] + pad]


def _draw_map(ax, runs, labels, obstacles, goals, params, contours: bool = True) -> None:
    bounds = _bounds(runs, obstacles, goals)
    if contours and goals:
        gx, gy, u = static_potential_grid(obstacles, goals[0], params, bounds)
        levels = np.nanpercentile(u, np.linspace(2, 98, 18))
        ax.contour(gx, gy, u, levels=np.unique(levels), linewidths=0.5, cmap="viridis", alpha=0.6)
    for poly in obstacles.polygons:
        ax.fill(*poly.exterior.xy, color="#c8a165", alpha=0.8, ec="#6b4f2a")
    for run, label in zip(runs, labels, strict=True):
        ax.plot(run.xy_m[:, 0], run.xy_m[:, 1], lw=1.4, label=label)
    if runs:
        ax.plot(*runs[0].xy_m[0], "ko", ms=5, label="start")
    for g in goals:
        ax.plot(g.x_m, g.y_m, "r*", ms=9)
    ax.set_aspect("equal")
    ax.set_xlim(bounds[0], bounds[2])
    ax.set_ylim(bounds[1], bounds[3])
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.grid(alpha=0.3)


def plot_runs(
    runs: Sequence[Run],
    labels: Sequence[str],
    obstacles: ObstacleSet,
    goals: Sequence[Goal],
    params: PlannerParams,
    title: str,
    path: str | Path,
    profiles: bool = True,
) -> None:
    """Paths over obstacles and potential contours; heading and speed against step beside."""
    if profiles:
        fig = plt.figure(figsize=(13, 5.5))
        ax = fig.add_subplot(1, 2, 1)
        ax_h = fig.add_subplot(2, 2, 2)
        ax_v = fig.add_subplot(2, 2, 4, sharex=ax_h)
    else:
        fig, ax = plt.subplots(figsize=(7.5, 6))
    _draw_map(ax, runs, labels, obstacles, goals, params)
    ax.set_title(title)
    if len(runs) <= 6:
        ax.legend(loc="best", fontsize=8)
    if profiles:
        for run, label in zip(runs, labels, strict=True):
            ax_h.plot(np.degrees(run.heading_enu_rad), lw=1.1, label=label)  # (-180, 180]
            ax_v.plot(run.speed_mps, lw=1.1, label=label)
        ax_h.set_ylabel("heading (deg, ENU)")
        ax_v.set_ylabel("speed (m/s)")
        ax_v.set_xlabel("step")
        ax_h.grid(alpha=0.3)
        ax_v.grid(alpha=0.3)
        ax_h.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
