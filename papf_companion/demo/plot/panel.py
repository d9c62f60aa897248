"""The text around the track figure's map: the title, the legend and the run's numbers.

The title says OK or why the run failed; the panel beside the map lists the legend (only the
event kinds drawn), the closest approaches, the goal distance, the events and the service's
keep-up figures.
"""

from __future__ import annotations

import math
import textwrap
from typing import Any

from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from papf_companion.demo.plot.events import event_points, vessel_names
from papf_companion.demo.plot.style import (
    APPROACH_DRAWN_WITHIN_M,
    GOAL,
    LAND,
    LAND_EDGE,
    MARKS,
    OWN,
)

PANEL_EVENTS = 14
"""Events listed beside the map (the rest are counted)."""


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


def draw_panel(fig: Any, ax: Any, summary: dict[str, Any], colours: dict[str, str],
           marks: set[str]) -> None:
    """The legend and the run's numbers beside the map."""
    box = ax.get_position()
    x = box.x1 + 0.25 / fig.get_figwidth()
    names = vessel_names(summary)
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
    fig.text(x, leg_box.y0 - 0.02, "\n".join(panel_lines(summary)), va="top", ha="left",
             fontsize=7.2, family="monospace", linespacing=1.4)


def panel_lines(summary: dict[str, Any]) -> list[str]:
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
    events = [label for _, _, label in event_points(summary) if label is not None]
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
