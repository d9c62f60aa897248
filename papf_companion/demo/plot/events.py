"""The run's events worth a marker on the track figure, in time order, with their labels.

Collisions and near misses (from truth), failsafes, HOLD requests and the vehicle's guided
timeouts; the map marks them and the panel lists them, both from `event_points`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from papf_companion.demo.plot.style import MARKS

STOP_RUN_GAP_S = 20.0
"""Vehicle stops this close together share one label."""


def event_points(summary: dict[str, Any]) -> list[tuple[str, float, str | None]]:
    """(kind, t_s, label) of everything worth a marker, in time order; a run of stops shares
    one label (the others have None)."""
    names = vessel_names(summary)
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
    for run in runs_of(summary.get("guided_timeout_t_s") or [], STOP_RUN_GAP_S):
        what = "vehicle stop" if len(run) == 1 else f"vehicle stop x{len(run)}"
        when = f"{run[0]:.0f} s" if len(run) == 1 else f"{run[0]:.0f}-{run[-1]:.0f} s"
        out.append(("guided_timeout", run[0], f"{what}, {when}"))
        out += [("guided_timeout", t, None) for t in run[1:]]
    return sorted(out, key=lambda e: e[1])


def runs_of(times: Sequence[float], gap_s: float) -> list[list[float]]:
    """Times grouped into runs whose neighbours are at most `gap_s` apart."""
    runs: list[list[float]] = []
    for t in sorted(times):
        if runs and t - runs[-1][-1] <= gap_s:
            runs[-1].append(t)
        else:
            runs.append([t])
    return runs


def vessel_names(summary: dict[str, Any]) -> dict[str, str]:
    return {mmsi: v["name"] for mmsi, v in summary.get("vessels", {}).items()}
