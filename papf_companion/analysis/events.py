"""The service's event log (JSON lines) as far as log analysis needs it.

Each line is an object with `t_s` (vehicle seconds), `wall_time_s` and `event` (the kind).
Every key is optional and unknown kinds are ignored, so event logs from older or newer
versions still load; a line that is not a JSON object, or a value of the wrong type, is counted
as a problem with its line number, never fatal. Only a missing or unreadable file is an error.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from papf_companion.analysis.errors import LogError

MAX_PROBLEM_LINES = 20


@dataclass
class EventSummary:
    """What the event log says about the run."""

    lines: int = 0
    kinds: Counter[str] = field(default_factory=Counter)
    problems: list[str] = field(default_factory=list)
    problem_count: int = 0
    origin: tuple[float, float] | None = None
    obstacles: list[tuple[str, list[tuple[float, float]]]] = field(default_factory=list)
    safety_margin_m: float | None = None
    contacts: dict[int, list[tuple[float, float, float]]] = field(default_factory=dict)
    contact_names: dict[int, str] = field(default_factory=dict)
    predicted_cpa: dict[int, tuple[float, float]] = field(default_factory=dict)
    """MMSI -> (smallest predicted CPA m, its t_s) over reports with TCPA >= 0."""
    plan_status: Counter[str] = field(default_factory=Counter)
    failsafes: list[dict[str, Any]] = field(default_factory=list)
    modes: list[dict[str, Any]] = field(default_factory=list)
    commands: int = 0

    def problem(self, line: int, text: str) -> None:
        self.problem_count += 1
        if len(self.problems) < MAX_PROBLEM_LINES:
            self.problems.append(f"line {line}: {text}")


def _num(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    v = float(value)
    return v if math.isfinite(v) else None


def _lat_lon(obj: Any) -> tuple[float, float] | None:
    if isinstance(obj, dict):
        lat, lon = _num(obj.get("lat_deg")), _num(obj.get("lon_deg"))
    elif isinstance(obj, list | tuple) and len(obj) == 2:
        lat, lon = _num(obj[0]), _num(obj[1])
    else:
        return None
    if lat is None or lon is None or abs(lat) > 90.0 or abs(lon) > 180.0:
        return None
    return lat, lon


def _chart(ev: dict[str, Any], out: EventSummary, line: int) -> None:
    obstacles = ev.get("obstacles")
    if not isinstance(obstacles, list):
        out.problem(line, "chart event without an obstacles list")
        return
    parsed = []
    for i, ob in enumerate(obstacles):
        ring = ob.get("polygon_ll") if isinstance(ob, dict) else None
        points = [_lat_lon(p) for p in ring] if isinstance(ring, list) else []
        if len(points) < 3 or any(p is None for p in points):
            out.problem(line, f"chart obstacle {i} has no valid polygon_ll "
                              "[[lat_deg, lon_deg], ...]")
            continue
        name = ob.get("name") if isinstance(ob.get("name"), str) else f"obstacle {i}"
        parsed.append((name, [p for p in points if p is not None]))
    out.obstacles = parsed  # the latest chart wins
    margin = _num(ev.get("safety_margin_m"))
    if margin is not None:
        out.safety_margin_m = margin


def _contact(ev: dict[str, Any], t: float | None, out: EventSummary, line: int) -> None:
    mmsi = ev.get("mmsi")
    if isinstance(mmsi, bool) or not isinstance(mmsi, int):
        out.problem(line, "contact event without an integer mmsi")
        return
    pos = _lat_lon(ev)
    if pos is not None and t is not None:
        out.contacts.setdefault(mmsi, []).append((t, pos[0], pos[1]))
    if isinstance(ev.get("name"), str) and ev["name"]:
        out.contact_names[mmsi] = ev["name"]
    cpa, tcpa = _num(ev.get("cpa_m")), _num(ev.get("tcpa_s"))
    if cpa is not None and tcpa is not None and tcpa >= 0.0:
        best = out.predicted_cpa.get(mmsi)
        if best is None or cpa < best[0]:
            out.predicted_cpa[mmsi] = (cpa, t if t is not None else math.nan)


def _one(ev: dict[str, Any], out: EventSummary, line: int) -> None:
    kind = ev.get("event")
    if not isinstance(kind, str):
        out.problem(line, "no `event` kind")
        return
    out.kinds[kind] += 1
    t = _num(ev.get("t_s"))
    if kind == "start":
        origin = _lat_lon(ev.get("origin"))
        if origin is not None:
            out.origin = origin
    elif kind == "origin" and out.origin is None:
        out.origin = _lat_lon(ev)
    elif kind == "chart":
        _chart(ev, out, line)
    elif kind == "contact":
        _contact(ev, t, out, line)
    elif kind == "plan":
        status = ev.get("status")
        out.plan_status[status if isinstance(status, str) else "unknown"] += 1
    elif kind == "failsafe":
        out.failsafes.append({"t_s": t, "state": ev.get("state"), "reason": ev.get("reason"),
                              "action": ev.get("action")})
    elif kind == "mode":
        out.modes.append({"t_s": t, "old": ev.get("old"), "new": ev.get("new"),
                          "by": ev.get("by")})
    elif kind == "command":
        out.commands += 1


def read_events(path: str | Path) -> EventSummary:
    """Read an event log; LogError only when the file cannot be read at all."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        raise LogError(f"{p}: no such event log (check the --events path)") from None
    except IsADirectoryError:
        raise LogError(f"{p}: is a directory, not an event log (JSON lines)") from None
    except OSError as exc:
        raise LogError(f"{p}: cannot read the event log ({exc.strerror or exc})") from None
    out = EventSummary()
    for number, raw in enumerate(text.splitlines(), start=1):
        if not raw.strip():
            continue
        out.lines += 1
        try:
            ev = json.loads(raw)
        except json.JSONDecodeError as exc:
            out.problem(number, f"not JSON ({exc.msg})")
            continue
        if not isinstance(ev, dict):
            out.problem(number, "not a JSON object")
            continue
        _one(ev, out, number)
    return out
