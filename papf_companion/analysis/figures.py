"""Planning the heading and speed figure, and what both figures' plans share (mode colours,
titles).

Each figure is planned first (`timeseries_plan` here, `track_plan` in `track_figure`: what is
drawn where, in data units, testable without pixels) and then drawn from the plan alone
(`series_drawing.draw_timeseries`, `track_drawing.draw_track`), with matplotlib's object
interface: `analysis.painter` does that in a process of its own while the log is read.
Both use the same colour per flight mode (in order of first appearance), so a stretch of the
track and its band in the time series can be matched by eye. Legends sit beside the axes and
list only what is drawn.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from papf_companion.analysis.heartbeats import Span
from papf_companion.analysis.series_drawing import (
    ACHIEVED,
    ARMED_COLOUR,
    ARMED_SHARE,
    COMMANDED,
    COMPASS,
    GAP_COLOUR,
    PNG_OPTIONS,
    SERIES_COLUMNS,
    SERIES_SIZE_PX,
    TIMEOUT,
    LegendEntry,
    SeriesPlan,
    decimate,
    draw_timeseries,
    heading_legend,
    legend_handles,
    save_png,
    speed_legend,
)
from papf_companion.analysis.summary import Analysis
from papf_companion.analysis.track import enu_rad_to_compass_deg

__all__ = [
    "ACHIEVED", "ARMED_COLOUR", "ARMED_SHARE", "COMMANDED", "COMPASS", "GAP_COLOUR",
    "MIN_SPEED_SPAN_MPS", "NO_MODE", "NO_MODE_COLOUR", "PALETTE", "PNG_OPTIONS",
    "SERIES_COLUMNS", "SERIES_SIZE_PX", "TIMEOUT", "LegendEntry", "SeriesPlan", "broken",
    "clock_title", "decimate", "draw_timeseries", "gaps", "heading_floor", "heading_legend",
    "legend_handles", "mode_colours", "mode_runs", "plot_timeseries", "save_png",
    "speed_legend", "timeseries_plan",
]

PALETTE = ("#1f77b4", "#2ca02c", "#d62728", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf", "#bcbd22", "#7f7f7f")
NO_MODE = "(no heartbeat)"
NO_MODE_COLOUR = "#444444"
GAP_MIN_S = 2.0
GAP_MEDIANS = 10.0
"""A series is broken (and the gap marked) where samples are further apart than this many
times their usual spacing, and at least GAP_MIN_S."""
MIN_SPEED_SPAN_MPS = 1.0
"""The speed axis spans at least this much, so centimetre noise at rest looks like rest."""


def mode_colours(modes: Sequence[Span]) -> dict[str, str]:
    colours: dict[str, str] = {}
    for s in modes:
        if s.label not in colours:
            colours[s.label] = PALETTE[len(colours) % len(PALETTE)]
    colours.setdefault(NO_MODE, NO_MODE_COLOUR)
    return colours


def mode_runs(labels: np.ndarray) -> list[tuple[int, int, str]]:
    """(start, end inclusive, label) of each run of one label."""
    out: list[tuple[int, int, str]] = []
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            out.append((start, i - 1, str(labels[start])))
            start = i
    return out


def gaps(t_s: np.ndarray) -> list[tuple[float, float]]:
    """Where a series has no samples for much longer than usual: (from, to) vehicle s."""
    if t_s.size < 3:
        return []
    dt = np.diff(t_s)
    usual = float(np.median(dt[dt > 0])) if np.any(dt > 0) else 0.0
    limit = max(GAP_MIN_S, GAP_MEDIANS * usual)
    return [(float(t_s[i]), float(t_s[i + 1])) for i in np.flatnonzero(dt > limit)]


def broken(t_s: np.ndarray, y: np.ndarray, cuts: Sequence[float] = (),
           wrap: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The series with NaN inserted at its gaps, at `cuts` (reboots) and, for an angle, where
    it wraps (a step of more than `wrap`), so no line is drawn across any of them."""
    if t_s.size < 2:
        return t_s, y
    dt = np.diff(t_s)
    usual = float(np.median(dt[dt > 0])) if np.any(dt > 0) else 0.0
    cut = dt > max(GAP_MIN_S, GAP_MEDIANS * usual)
    for c in cuts:
        cut |= (t_s[:-1] < c) & (t_s[1:] >= c)
    if wrap is not None:
        cut |= np.abs(np.diff(y)) > wrap
    at = np.flatnonzero(cut) + 1
    return np.insert(t_s.astype(float), at, np.nan), np.insert(y.astype(float), at, np.nan)


# --- heading and speed ---------------------------------------------------------------------


def clock_title(a: Analysis, what: str) -> str:
    log = a.summary["log"]
    start = log.get("wall_start_utc")
    when = f", from {start[:19].replace('T', ' ')} UTC" if start else ""
    rate = log.get("vehicle_per_wall")
    fast = f" (vehicle clock x{rate:.3g})" if rate and abs(rate - 1.0) > 0.1 else ""
    return f"{log.get('file') or 'log'}: {what}{when}{fast}"


def _origin(a: Analysis) -> float:
    starts = [s.start_t_s for s in a.modes[:1]]
    log_start = a.summary["log"].get("start_t_s")
    if log_start is not None:
        starts.append(float(log_start))
    if a.track is not None and len(a.track):
        starts.append(float(a.track.t_s[0]))
    return min(starts) if starts else 0.0


def _end(a: Analysis, t0: float) -> float:
    ends = [s.end_t_s for s in a.modes[-1:]]
    log_end = a.summary["log"].get("end_t_s")
    if log_end is not None:
        ends.append(float(log_end))
    end = max(ends) if ends else t0 + 1.0
    return max(end - t0, 1.0)


def heading_floor(deg: np.ndarray) -> float:
    """0 (an axis 0..360) or -180 (-180..180, north in the middle), whichever has the line
    cross its edge less often: a boat pointing about north would otherwise jump between the
    bottom and the top of a 0..360 axis."""
    if deg.size < 2:
        return 0.0
    wraps_0 = int(np.sum(np.abs(np.diff(deg)) > 180.0))
    signed = np.where(deg >= 180.0, deg - 360.0, deg)
    wraps_180 = int(np.sum(np.abs(np.diff(signed)) > 180.0))
    return -180.0 if wraps_180 < wraps_0 else 0.0


def timeseries_plan(a: Analysis, title: str | None = None) -> SeriesPlan:
    """What the heading and speed figure shows (series broken at gaps, reboots and wraps)."""
    t0 = _origin(a)
    colours = mode_colours(a.modes)
    reboots = [t - t0 for t in a.reboot_t_s]
    series_gaps: list[tuple[float, float]] = []
    heading = None
    notes: dict[str, str] = {}
    lo_deg = 0.0
    held = enu_rad_to_compass_deg(np.array([h.value for h in a.heading_holds]))
    if a.heading is not None and a.heading.t_s.size:
        deg = enu_rad_to_compass_deg(a.heading.heading_enu_rad)
        lo_deg = heading_floor(np.concatenate((deg, held)))
        deg = np.where(deg >= lo_deg + 360.0, deg - 360.0, np.where(deg < lo_deg, deg + 360.0,
                                                                   deg))
        heading = broken(a.heading.t_s - t0, deg, reboots, wrap=180.0)
        series_gaps += gaps(a.heading.t_s - t0)
    else:
        notes["heading"] = "no heading in this log (no ATTITUDE or GLOBAL_POSITION_INT hdg)"
    ground = forward = None
    speeds: list[np.ndarray] = []
    if a.track is not None and len(a.track) and np.isfinite(a.track.speed_mps).any():
        t = a.track.t_s - t0
        ground = broken(t, a.track.speed_mps, reboots)
        forward = broken(t, a.forward_speed_mps, reboots)
        speeds += [a.track.speed_mps, a.forward_speed_mps]
        series_gaps += gaps(t)
    else:
        notes["speed"] = "no speed in this log (no position with a fix)"
    s_holds = [(h.start_t_s - t0, h.end_t_s - t0, h.value) for h in a.speed_holds]
    speeds.append(np.array([h[2] for h in s_holds]))
    allv = np.concatenate(speeds)
    allv = allv[np.isfinite(allv)]
    lo = min(0.0, float(allv.min())) if allv.size else 0.0
    hi = float(allv.max()) if allv.size else MIN_SPEED_SPAN_MPS
    hi = max(hi, lo + MIN_SPEED_SPAN_MPS)
    pad = 0.05 * (hi - lo)
    return SeriesPlan(
        title=title or clock_title(a, "heading and speed"),
        t0_s=t0,
        xlim=(0.0, _end(a, t0)),
        heading=heading,
        heading_source=a.heading.source if a.heading is not None else "",
        ground=ground,
        forward=forward,
        heading_holds=[(h.start_t_s - t0, h.end_t_s - t0,
                        float(v - 360.0 if v >= lo_deg + 360.0 else v))
                       for h, v in zip(a.heading_holds, held.tolist(), strict=True)],
        heading_ylim=(lo_deg, lo_deg + 360.0),
        speed_holds=s_holds,
        speed_ylim=(lo - pad if lo < 0 else lo, hi + pad),
        modes=[(s.start_t_s - t0, s.end_t_s - t0, s.label) for s in a.modes
               if s.end_t_s > s.start_t_s],
        armed=[(s.start_t_s - t0, s.end_t_s - t0) for s in _armed(a)],
        gaps=_merge(series_gaps + _link_gaps(a, t0)),
        reboots=reboots,
        timeouts=[item["t_s"] - t0 for item in a.summary["guided_timeouts"]],
        colours=colours,
        notes=notes,
    )


def _armed(a: Analysis) -> list[Span]:
    return [Span("armed", d["start_t_s"], d["end_t_s"])
            for d in a.summary["armed"]["intervals"] if d["end_t_s"] > d["start_t_s"]]


def _link_gaps(a: Analysis, t0: float) -> list[tuple[float, float]]:
    out = []
    for g in a.summary["link"]["gaps"]:
        if g["where"] == "between" and g["vehicle_s"]:
            out.append((g["start_t_s"] - t0, g["start_t_s"] - t0 + g["vehicle_s"]))
    return out


def _merge(spans: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for lo, hi in sorted(spans):
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


def plot_timeseries(a: Analysis, title: str | None, path: str | Path) -> None:
    """Write the heading and speed figure as a PNG."""
    save_png(draw_timeseries(timeseries_plan(a, title)), path)

