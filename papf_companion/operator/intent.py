"""The service's intent as STATUSTEXT lines, the way ArduPilot speaks to its operator.

The service core reports typed state changes (:data:`IntentEvent`); :func:`describe` turns one
into a line of at most 50 characters (one STATUSTEXT, never chunked) with a MAV_SEVERITY chosen
by what it means; :class:`IntentComposer` adds the rules that keep a ground station's message
list readable. Time is an argument (the service's vehicle-time clock), never read here.

Rules (:class:`RateRules`, defaults in brackets):

- a line whose text was sent less than ``repeat_s`` [30 s] ago is not sent again;
- at most ``max_lines`` [5] lines in any ``window_s`` [10 s]; more are not sent but counted;
- lines of severity CRITICAL or worse (failsafes) pass the rate limit (never the repeat rule);
- once the window has room again, the count goes out as one summary line,
  "N texts not shown (rate limit)", severity INFO (sent by :meth:`IntentComposer.poll`, or
  before the next line).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Final

# MAV_SEVERITY
EMERGENCY, ALERT, CRITICAL, ERROR, WARNING, NOTICE, INFO, DEBUG = range(8)
MAX_TEXT: Final = 50
"""STATUSTEXT.text is char[50]: a longer text would need MAVLink 2 chunks."""

ENCOUNTER_WORDS: Final = {
    "head_on": "head-on",
    "crossing_give_way": "crossing",
    "crossing_stand_on": "crossing, stand on",
    "overtaking": "overtaking",
    "overtaken": "overtaken",
    "safe": "no risk",
}
SIDE_WORDS: Final = {"port": "stbd", "starboard": "port", "astern": "astern", "ahead": "ahead",
                     "none": "stand on"}
"""PassSide value -> the way the service alters, which is what the operator watches for: a
contact passed down our port side (PORT, as in a head-on) means altering to starboard."""


@dataclass(frozen=True, slots=True)
class StatusLine:
    """One STATUSTEXT to send: ``severity`` is a MAV_SEVERITY, ``text`` <= 50 ASCII chars."""

    severity: int
    text: str


# -- the events the service core reports -------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Engaged:
    """The service has the vehicle (GUIDED, armed) and steers for goal ``goal`` (1-based)."""

    goal: int
    goals: int
    mode: str = "GUIDED"


@dataclass(frozen=True, slots=True)
class Yielded:
    """The service stopped steering because ``by`` (operator | vehicle | failsafe) changed
    the mode to ``mode``, or (``disarmed``) disarmed the vehicle."""

    mode: str
    by: str = "operator"
    disarmed: bool = False


@dataclass(frozen=True, slots=True)
class AvoidStart:
    """An encounter became active: ``encounter`` a Situation value, ``side`` a PassSide value
    (the text names the way the service alters, SIDE_WORDS), ``cpa_m`` the predicted closest
    approach."""

    mmsi: int
    encounter: str
    side: str
    cpa_m: float


@dataclass(frozen=True, slots=True)
class SideChange:
    mmsi: int
    old_side: str
    new_side: str


@dataclass(frozen=True, slots=True)
class AvoidEnd:
    """The encounter ended; ``closest_m`` the nearest it came (None: not known)."""

    mmsi: int
    closest_m: float | None = None


@dataclass(frozen=True, slots=True)
class FailsafeEnter:
    reason: str


@dataclass(frozen=True, slots=True)
class FailsafeClear:
    reason: str = ""


@dataclass(frozen=True, slots=True)
class GoalReached:
    goal: int
    goals: int


@dataclass(frozen=True, slots=True)
class Behind:
    """The service cannot keep up (a late cycle, targets further apart than the limit)."""

    reason: str


@dataclass(frozen=True, slots=True)
class Stopping:
    reason: str


@dataclass(frozen=True, slots=True)
class MissionChanged:
    """The autopilot's mission changed (see operator/mission_watch.py); ``goals`` once the new
    one is loaded, None while it is being downloaded."""

    goals: int | None = None


@dataclass(frozen=True, slots=True)
class Overridden:
    """The vehicle follows someone else's targets, not ours (mavlink/override.py); ``active``
    False when that has ended."""

    reason: str
    active: bool = True


@dataclass(frozen=True, slots=True)
class KeepingClear:
    """The planner asked for HOLD with a vessel closing: the service keeps clear first
    (guidance/keep_clear.py). ``what``: the short cause ("stall"), ``mmsi``: the nearest."""

    what: str
    mmsi: str
    range_m: float | None = None


@dataclass(frozen=True, slots=True)
class GoalKeepingClear:
    """The last goal is reached with a vessel closing: the service keeps clear of ``mmsi``
    (the nearest closing) before its HOLD instead of stopping in the vessel's path."""

    mmsi: str


@dataclass(frozen=True, slots=True)
class GoalHold:
    """The HOLD at the last goal after keeping clear for ``kept_s``: ``mmsi`` is clear, or
    (``limited``) still closing when the bound ran out."""

    mmsi: str
    kept_s: float
    limited: bool = False


@dataclass(frozen=True, slots=True)
class MarginCut:
    """In a charted channel the safety margin kept round vessel ``mmsi`` is cut to
    ``margin_m`` (planning/lanes.py: speed first, then the margin, never the outline)."""

    mmsi: int
    margin_m: float


@dataclass(frozen=True, slots=True)
class MarginRestored:
    mmsi: int


IntentEvent = (Engaged | Yielded | AvoidStart | SideChange | AvoidEnd | FailsafeEnter
               | FailsafeClear | GoalReached | Behind | Stopping | MissionChanged | Overridden
               | KeepingClear | GoalKeepingClear | GoalHold | MarginCut | MarginRestored)


def fit(text: str) -> str:
    """ASCII, at most 50 characters (a cut text ends in "..")."""
    raw = text.encode("ascii", "replace").decode("ascii")
    return raw if len(raw) <= MAX_TEXT else raw[:MAX_TEXT - 2].rstrip() + ".."


def _metres(value: float | None) -> str:
    if value is None or not math.isfinite(value):
        return "?"
    return f"{max(value, 0.0):.0f}m"


def describe(event: IntentEvent) -> StatusLine:
    """The line for one event (no rate limit): severity by meaning.

    NOTICE: the service's own decisions (engage, yield, avoid, stop, mission reload); WARNING:
    a change of plan or a shortfall the operator should look at (side change, behind, a vessel
    margin cut in a channel); CRITICAL:
    a failsafe; INFO: a completion (goal reached, clear of a vessel, failsafe cleared).
    """
    match event:
        case Engaged(goal, goals, mode):
            return StatusLine(NOTICE, fit(f"Engaged: {mode}, goal {goal}/{goals}"))
        case Yielded(mode, by, disarmed):
            return StatusLine(NOTICE, fit(f"Yielded: disarmed ({by})" if disarmed else
                                          f"Yielded to {mode} ({by})"))
        case AvoidStart(mmsi, encounter, side, cpa_m):
            words = ENCOUNTER_WORDS.get(encounter, encounter.replace("_", " "))
            return StatusLine(NOTICE, fit(f"Avoid {mmsi} {words}: "
                                          f"{SIDE_WORDS.get(side, side)}, CPA {_metres(cpa_m)}"))
        case SideChange(mmsi, old_side, new_side):
            return StatusLine(WARNING, fit(f"Avoid {mmsi}: now {SIDE_WORDS.get(new_side, new_side)}"
                                           f" (was {SIDE_WORDS.get(old_side, old_side)})"))
        case AvoidEnd(mmsi, closest_m):
            text = f"Clear of {mmsi}" + ("" if closest_m is None else
                                         f", closest {_metres(closest_m)}")
            return StatusLine(INFO, fit(text))
        case FailsafeEnter(reason):
            return StatusLine(CRITICAL, fit(f"Failsafe: {reason}" if reason else "Failsafe"))
        case FailsafeClear(reason):
            return StatusLine(INFO, fit(f"Failsafe cleared: {reason}" if reason else
                                        "Failsafe cleared"))
        case GoalReached(goal, goals):
            done = ", all done" if goal >= goals else ""
            return StatusLine(INFO, fit(f"Goal {goal}/{goals} reached{done}"))
        case Behind(reason):
            return StatusLine(WARNING, fit(f"Behind: {reason}"))
        case Stopping(reason):
            return StatusLine(NOTICE, fit(f"Stopping: {reason}"))
        case KeepingClear(what, mmsi, range_m):
            return StatusLine(WARNING, fit(f"{what.capitalize()}: keep clear of {mmsi} "
                                           f"({_metres(range_m)}), then HOLD"))
        case GoalKeepingClear(mmsi):
            return StatusLine(WARNING, fit(f"Goal reached: keep clear of {mmsi}, then HOLD"))
        case GoalHold(mmsi, kept_s, limited):
            if limited:
                return StatusLine(WARNING, fit(f"Limit {kept_s:.0f}s: HOLD with {mmsi} closing"))
            return StatusLine(INFO, fit(f"Clear of {mmsi} after {kept_s:.0f}s: HOLD, all done"))
        case MarginCut(mmsi, margin_m):
            return StatusLine(WARNING, fit(f"Margin to {mmsi} cut to {_metres(margin_m)} "
                                           "(channel)"))
        case MarginRestored(mmsi):
            return StatusLine(INFO, fit(f"Margin to {mmsi} restored"))
        case Overridden(reason, active):
            return StatusLine(WARNING if active else INFO,
                              fit(f"Overridden: {reason}" if active else "Override ended"))
        case MissionChanged(goals):
            text = "Mission changed: reloading" if goals is None else \
                f"Mission reloaded: {goals} goal{'s' if goals != 1 else ''}"
            return StatusLine(NOTICE, fit(text))
    raise TypeError(f"not an intent event: {event!r}")


@dataclass(frozen=True, slots=True)
class RateRules:
    repeat_s: float = 30.0
    max_lines: int = 5
    window_s: float = 10.0

    def __post_init__(self) -> None:
        if not (self.repeat_s >= 0.0 and self.window_s > 0.0 and self.max_lines >= 2):
            raise ValueError("RateRules: repeat_s >= 0, window_s > 0 and max_lines >= 2 "
                             "(one line is kept for the summary)")


class IntentComposer:
    """Events in, lines to send out, under :class:`RateRules` (see the module doc)."""

    def __init__(self, rules: RateRules | None = None) -> None:
        self.rules = rules or RateRules()
        self._last_sent: dict[str, float] = {}
        self._window: deque[float] = deque()
        self.suppressed = 0
        """Lines held back by the rate limit and not yet summarised."""
        self.repeats_dropped = 0
        self.sent = 0

    def compose(self, event: IntentEvent, now_s: float) -> list[StatusLine]:
        """The lines to send now for ``event`` (a summary may come first)."""
        out = self.poll(now_s)
        line = describe(event)
        last = self._last_sent.get(line.text)
        if last is not None and now_s - last < self.rules.repeat_s:
            self.repeats_dropped += 1
            return out
        if line.severity > CRITICAL and not self._room(now_s, reserve=1 if self.suppressed else 0):
            self.suppressed += 1
            return out
        return [*out, self._emit(line, now_s)]

    def poll(self, now_s: float) -> list[StatusLine]:
        """Call about once a second: the summary of suppressed lines once there is room."""
        if len(self._last_sent) > 64:  # forget texts that may be sent again anyway
            self._last_sent = {t: s for t, s in self._last_sent.items()
                               if now_s - s < self.rules.repeat_s}
        if self.suppressed and self._room(now_s, reserve=0):
            n, self.suppressed = self.suppressed, 0
            return [self._emit(StatusLine(INFO, f"{n} text{'s' if n != 1 else ''} not shown "
                                                "(rate limit)"), now_s, remember=False)]
        return []

    def _room(self, now_s: float, reserve: int) -> bool:
        """Whether the window has a place, ``reserve`` kept back (for a pending summary)."""
        window = self._window
        while window and now_s - window[0] >= self.rules.window_s:
            window.popleft()
        return len(window) < self.rules.max_lines - reserve

    def _emit(self, line: StatusLine, now_s: float, remember: bool = True) -> StatusLine:
        self._window.append(now_s)
        if remember:
            self._last_sent[line.text] = now_s
        self.sent += 1
        return line
