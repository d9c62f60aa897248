"""Parameter reads by name over a lossy link, and the plausibility of the values that come.

PARAM_REQUEST_READ is re-sent until the PARAM_VALUE arrives or the retries run out (a
`ParamRequestFailed` then). A value outside the range the service can use is kept as NaN and
explained, so a WP_SPEED of 1e30 cannot silently scale thrust to nothing. Used by
`vehicle.VehicleLink`, which knows the autopilot's ids and whether the link is up.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Any

from papf_companion.mavlink import messages
from papf_companion.mavlink.events import Event, ParamReceived, ParamRequestFailed

PARAM_RANGES: dict[str, tuple[float, float, str, bool]] = {
    "WP_SPEED": (0.0, 50.0, "m/s", False),
    "GUID_TIMEOUT": (0.0, 3600.0, "s", True),
    "CRUISE_SPEED": (0.0, 50.0, "m/s", False),
    "CRUISE_THROTTLE": (0.0, 100.0, "%", True),
}
"""Plausible ranges (low, high, unit, whether low itself is allowed) of the parameters the
service reads. A value outside is kept as NaN (callers already treat a non-finite value as
unusable), counted as ``bad_param`` and explained in ``problems``: WP_SPEED = 1e30 must not
scale thrust to 2e-30 silently."""


def check_param(name: str, value: float) -> str | None:
    """Why this parameter value is implausible, or None when it is fine (or unknown)."""
    limits = PARAM_RANGES.get(name)
    if not math.isfinite(value):
        return f"{name} is {value!r}, not a finite number"
    if limits is None:
        return None
    low, high, unit, low_ok = limits
    if low < value <= high or (low_ok and value == low):
        return None
    bracket = "[" if low_ok else "("
    return f"{name} = {value:g} {unit} is outside the plausible {bracket}{low:g}, {high:g}]"


@dataclass(slots=True)
class _PendingParam:
    retries: int
    sent_s: float | None = None
    sends: int = 0


class ParamReads:
    """The parameters asked for and not yet received, and the values that have come."""

    def __init__(self, timeout_s: float, counters: Counter[str]) -> None:
        self.timeout_s = timeout_s
        self.counters = counters
        """The link's counters: ``bad_param`` is counted here."""
        self.values: dict[str, float] = {}
        """Each parameter's value, NaN for an implausible one."""
        self.raw: dict[str, float] = {}
        """Every parameter as the vehicle reported it, implausible ones too (for preflight,
        which must name the bad value and its fix)."""
        self.problems: dict[str, str] = {}
        """Why a parameter's value was refused (see PARAM_RANGES), by name."""
        self.pending: dict[str, _PendingParam] = {}

    def want(self, names: list[str] | tuple[str, ...], retries: int) -> list[str]:
        """Mark these names to be read (with ``retries`` re-reads); the checked names."""
        checked = [messages.check_param_name(name) for name in names]
        for name in checked:
            self.pending[name] = _PendingParam(retries)
        return checked

    def on_value(self, name: str, value: float) -> ParamReceived:
        """A PARAM_VALUE: stored (NaN when implausible) and no longer pending."""
        self.raw[name] = value
        problem = check_param(name, value)
        if problem is not None:
            self.counters["bad_param"] += 1
            self.problems[name] = problem
            value = math.nan
        else:
            self.problems.pop(name, None)
        self.values[name] = value
        self.pending.pop(name, None)
        return ParamReceived(name, value)

    def requests(self, now_s: float, names: list[str], target_system: int,
                 target_component: int) -> tuple[list[Event], list[Any]]:
        """PARAM_REQUEST_READs due by ``now_s`` for these names, and a failure for each read
        whose retries have run out."""
        events: list[Event] = []
        out: list[Any] = []
        for name in names:
            pending = self.pending.get(name)
            if pending is None:
                continue
            if pending.sent_s is not None and now_s - pending.sent_s < self.timeout_s:
                continue
            if pending.sends > pending.retries:
                del self.pending[name]
                events.append(ParamRequestFailed(name, pending.sends))
                continue
            pending.sends += 1
            pending.sent_s = now_s
            out.append(messages.param_request_read(target_system, target_component, name))
        return events, out
