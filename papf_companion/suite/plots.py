"""Figures: per-run track.png (the demo's track figure) and the sweep's score-per-parameter."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from papf_companion.suite.score import severity


def runs_to_plot(rows: Sequence[Mapping[str, Any]], worst_n: int) -> list[str]:
    """The failed runs and the worst `worst_n`, worst first."""
    ordered = sorted(rows, key=severity)
    keep = [r["run"] for r in ordered if not r["ok"]]
    keep += [r["run"] for r in ordered[:worst_n] if r["run"] not in keep]
    return keep


def plot_run(run_dir: Path) -> Path | None:
    """track.png of one run from its truth log, summary and config; None without them."""
    from papf_companion.demo import run as demo
    from papf_companion.demo.plot import DPI, track_figure
    from papf_companion.service.config import load_service_config

    summary_path = run_dir / "summary.json"
    if not summary_path.exists() or not (run_dir / "truth.jsonl").exists():
        return None
    states, _ = demo.read_truth(run_dir / "truth.jsonl")
    cfg = load_service_config(run_dir / "service.yaml")
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    path = run_dir / "track.png"
    fig = track_figure(run_dir.name, states, cfg, summary)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


SWEEP_SCORES = (("ok_rate", "runs ok (fraction)"), ("collisions", "collisions"),
                ("near_misses", "near misses"), ("colregs_pass_rate", "COLREGs pass (fraction)"),
                ("min_vessel_m", "closest vessel, m (min)"),
                ("mean_min_vessel_m", "closest vessel, m (mean)"),
                ("mean_path_ratio", "path / straight line (mean)"))


def plot_sweep(path: Path, combos: Sequence[Mapping[str, Any]], param_names: Sequence[str]
               ) -> None:
    """Every score against every parameter: one point per parameter combination."""
    n_rows, n_cols = len(SWEEP_SCORES), max(1, len(param_names))
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(3.6 * n_cols + 1, 2.0 * n_rows),
                             squeeze=False, sharex="col")
    for j, name in enumerate(param_names):
        for i, (key, label) in enumerate(SWEEP_SCORES):
            ax = axes[i][j]
            pts = [(float(c["values"][name]), c[key]) for c in combos
                   if c.get(key) is not None and not (isinstance(c[key], float)
                                                       and math.isnan(c[key]))]
            if pts:
                xs, ys = zip(*pts, strict=True)
                ax.scatter(xs, ys, s=18)
                by_x: dict[float, list[float]] = {}
                for x, y in pts:
                    by_x.setdefault(x, []).append(y)
                mx = sorted(by_x)
                ax.plot(mx, [sum(by_x[x]) / len(by_x[x]) for x in mx], lw=1, alpha=0.6)
            if j == 0:
                ax.set_ylabel(label, fontsize=8)
            if i == n_rows - 1:
                ax.set_xlabel(name)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
    fig.suptitle("sweep: each score against each parameter (line: mean over the others)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
