"""What the guidance core hands back: messages to send, events to log, lines and intent for
the operator. The core appends to one `Outbox`; the shell takes its contents after every input
and does the I/O (sans-IO, as h11 and the MAVLink layer: the core never touches a socket, a
file or a clock).

Order matters and is kept: messages go out first, in the order decided, then the log records
(a cycle's `plan`/`behind` records come after the others of that cycle, see `Outbox.defer`),
so writing the event log never delays a target.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True, slots=True)
class LogRecord:
    """One event-log line: `kind` at vehicle time `t_s` with its fields (docs/deploy.md)."""

    t_s: float
    kind: str
    fields: dict[str, Any]


@dataclass(frozen=True, slots=True)
class Intent:
    """A change of what the service is doing, worth telling the operator (the ground station
    shows it once it is sent as STATUSTEXT / NAMED_VALUE_FLOAT).

    `kind` names the change (`engaged`, `disengaged`, `failsafe`, `failsafe_clear`,
    `goal_reached`, `finished`); `text` is the line for a person (<= 50 characters fits one
    STATUSTEXT); `severity` is MAV_SEVERITY (6 info, 4 warning); `value` an optional figure
    (e.g. the goal index) for a NAMED_VALUE_FLOAT.
    """

    t_s: float
    kind: str
    text: str
    severity: int = 6
    value: float | None = None


@dataclass(frozen=True, slots=True)
class Outputs:
    """Everything one input produced. `messages` are pymavlink messages (encode, send, tlog);
    `cycled` says a guidance cycle ran (progress displays); `done` that the core has decided
    to leave (the goals are done, see GuidanceCore.finish)."""

    messages: list[Any] = field(default_factory=list)
    logs: list[LogRecord] = field(default_factory=list)
    notices: list[str] = field(default_factory=list)
    intents: list[Intent] = field(default_factory=list)
    cycled: bool = False
    done: bool = False


class Outbox:
    """Where the core's pieces put what they decide; `take()` empties it into an `Outputs`."""

    __slots__ = ("_deferred", "cycled", "done", "intents", "logs", "messages", "notices")

    def __init__(self) -> None:
        self.messages: list[Any] = []
        self.logs: list[LogRecord] = []
        self.notices: list[str] = []
        self.intents: list[Intent] = []
        self._deferred: list[LogRecord] = []
        self.cycled = False
        self.done = False

    def send(self, msg: Any) -> None:
        self.messages.append(msg)

    def send_all(self, msgs: list[Any]) -> None:
        self.messages.extend(msgs)

    def log(self, t_s: float, kind: str, **fields: Any) -> None:
        self.logs.append(LogRecord(t_s, kind, fields))

    def defer(self, t_s: float, kind: str, **fields: Any) -> None:
        """A record for after the cycle's other records (the per-cycle `plan`, `behind`)."""
        self._deferred.append(LogRecord(t_s, kind, fields))

    def flush_deferred(self) -> None:
        self.logs.extend(self._deferred)
        self._deferred.clear()

    def notice(self, text: str) -> None:
        """A line for the operator's console (the shell prints it on stderr)."""
        self.notices.append(text)

    def intent(self, intent: Intent) -> None:
        self.intents.append(intent)

    def take(self) -> Outputs:
        out = Outputs(self.messages, self.logs, self.notices, self.intents, self.cycled,
                      self.done)
        self.messages, self.logs, self.notices, self.intents = [], [], [], []
        self.cycled = False
        return out
