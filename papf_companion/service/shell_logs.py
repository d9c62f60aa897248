"""The shell's logs: the tlog of every byte sent and received, the event log, and the
periodic `bad_data` report of every bad-data counter (the shell's and the core's).

Kept apart from service.app so what is written where, and when the logs close, is in one
place; the records themselves are decided by the core (or, for the link, by the shell).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from papf_companion.mavlink.tlog import TlogWriter
from papf_companion.service.baddata import BadDataSummary, flatten
from papf_companion.service.eventlog import EventLog

if TYPE_CHECKING:
    from papf_companion.mavlink.codec import MavCodec
    from papf_companion.service.clock import VehicleClock
    from papf_companion.service.config import LogsConfig
    from papf_companion.service.core import GuidanceCore

BAD_DATA_PERIOD_S = 60.0
"""Vehicle seconds between `bad_data` reports (only when something grew; always at exit)."""


def open_logs(logs: LogsConfig, log_dir: Path | None) -> tuple[TlogWriter | None, EventLog]:
    """The tlog (None when off or no folder) and the event log (writes nothing without a
    folder), rotated as `logs` says."""
    tlog = (TlogWriter(log_dir / "companion.tlog", max_bytes=logs.max_bytes,
                       keep=logs.keep) if (log_dir and logs.tlog) else None)
    events = EventLog(log_dir / "events.jsonl" if (log_dir and logs.events) else None,
                      max_bytes=logs.max_bytes, keep=logs.keep,
                      min_interval_s={"plan": logs.plan_every_s})
    return tlog, events


class ShellLogsMixin:
    """Log writing for CompanionService."""

    core: GuidanceCore
    codec: MavCodec
    clock: VehicleClock
    tlog: TlogWriter | None
    events: EventLog

    if TYPE_CHECKING:  # the shell's, used here
        def now_s(self) -> float: ...

    def _event(self, kind: str, **fields: Any) -> None:
        """The shell's own records (transport, lockstep): written at once."""
        self.events.write(self.now_s(), kind, **fields)

    def bad_data_counts(self) -> dict[str, int]:
        """Every bad-data counter, shell's and core's, as `group.name` -> count."""
        core = self.core
        judge = self.clock.judge
        f = core.sensing.filter
        return flatten(codec=self.codec.counters, link=core.link.counters,
                       rejected=core.sensing.rejected_counts,
                       time={"ahead": judge.rejected_ahead, "behind": judge.rejected_behind},
                       filter={"rejected_times": f.rejected_times if f is not None else 0})

    def _log_bad_data(self, report: BadDataSummary) -> None:
        self.events.write(report.t_s, "bad_data", totals=report.totals,
                          since_last=report.since_last, final=report.final)

    def close_logs(self) -> None:
        self.events.close()
        if self.tlog is not None:
            self.tlog.close()
