"""The summary's plainer sections, written out from what the other modules found.

Kept apart from `summary.analyze` so that it reads as the order of the analysis, and so that
every section's keys (docs/analysis.md lists them) are spelled out in one place each.
"""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from papf_companion.analysis.events import EventSummary
from papf_companion.analysis.heartbeats import LinkReport, Span
from papf_companion.analysis.timebase import TimeBase
from papf_companion.analysis.tlog_scan import TlogScan
from papf_companion.analysis.vehicle import enum_name


def utc_text(wall_s: float | None) -> str | None:
    """ISO 8601 UTC to the millisecond ("...Z"); None for no stamp or one out of range."""
    if wall_s is None or not math.isfinite(wall_s):
        return None
    try:
        stamp = dt.datetime.fromtimestamp(wall_s, tz=dt.UTC)
    except (OverflowError, OSError, ValueError):
        return None
    return stamp.isoformat(timespec="milliseconds").replace("+00:00", "Z")


def log_doc(scan: TlogScan, file_name: str, share: float, wall_first: float | None,
            wall_last: float | None, tb: TimeBase) -> dict[str, Any]:
    """The `log` section: the file, its wall-clock span and its span in vehicle time."""
    t_all = tb.t_s
    return {
        "file": file_name,
        "size_bytes": scan.size_bytes,
        "messages": scan.message_total,
        "decoded_share": share,
        "wall_start_utc": utc_text(wall_first),
        "wall_end_utc": utc_text(wall_last),
        "wall_duration_s": (wall_last - wall_first
                            if wall_first is not None and wall_last is not None else None),
        "time_base": "vehicle time_boot_ms" if tb.vehicle_clock else "tlog wall clock",
        "start_t_s": float(t_all[0]) if t_all.size else None,
        "end_t_s": float(t_all[-1]) if t_all.size else None,
        "duration_s": float(t_all[-1] - t_all[0]) if t_all.size else None,
        "vehicle_per_wall": tb.vehicle_per_wall,
        "reboots": tb.reboots,
        "frames": {"mavlink1": scan.frames_v1, "mavlink2": scan.frames_v2,
                   "signed": scan.signed_frames},
    }


def span_dicts(spans: Sequence[Span], key: str) -> list[dict[str, Any]]:
    """Mode spans (`key` "mode", with the custom mode) or armed spans (`key` "")."""
    out = []
    for s in spans:
        d: dict[str, Any] = {key: s.label} if key else {}
        if key == "mode":
            d["custom_mode"] = s.custom_mode
        d.update({"start_t_s": s.start_t_s, "end_t_s": s.end_t_s, "duration_s": s.duration_s})
        out.append(d)
    return out


def time_in_mode(modes: Sequence[Span]) -> dict[str, float]:
    """Seconds spent in each mode, over all its spans."""
    out: dict[str, float] = {}
    for s in modes:
        out[s.label] = out.get(s.label, 0.0) + s.duration_s
    return out


def link_doc(link: LinkReport, threshold_s: float) -> dict[str, Any]:
    """The `link` section: heartbeat gaps, the longest, and wall-clock steps that were not."""
    longest = max(link.gaps, key=lambda g: g.wall_s, default=None)
    return {
        "heartbeat_interval_s": link.heartbeat_interval_s,
        "gap_threshold_s": threshold_s,
        "gaps": [{"where": g.where, "start_t_s": g.start_t_s,
                  "wall_start_utc": utc_text(g.start_wall_s), "wall_s": g.wall_s,
                  "vehicle_s": g.vehicle_s, "clock_step_s": g.clock_step_s} for g in link.gaps],
        "longest_gap_wall_s": longest.wall_s if longest else None,
        "longest_gap_where": longest.where if longest else None,
        "clock_steps_not_gaps": link.clock_steps,
    }


def statustexts(msgs: Sequence[Any], t_s: np.ndarray) -> list[dict[str, Any]]:
    """Every STATUSTEXT with its vehicle time, severity and sender."""
    return [{"t_s": float(t), "severity": int(m.severity),
             "severity_name": enum_name("MAV_SEVERITY", int(m.severity), "MAV_SEVERITY_"),
             "source": f"{m.get_srcSystem()}/{m.get_srcComponent()}", "text": str(m.text)}
            for m, t in zip(msgs, t_s, strict=True)]


def events_doc(events: EventSummary | None) -> dict[str, Any] | None:
    """The `events` section: what the service's event log held (None without one)."""
    if events is None:
        return None
    return {
        "lines": events.lines, "kinds": dict(events.kinds.most_common()),
        "problems": events.problem_count, "problem_lines": events.problems,
        "plan_status": dict(events.plan_status), "failsafes": events.failsafes,
        "commands": events.commands,
    }
