"""What the operator sees of the service in the ground station: intent as STATUSTEXT lines
and live figures as NAMED_VALUE_FLOAT (docs/deploy.md, "What the operator sees"). Pure.

The core and the cycle report typed state changes (operator.intent events) here; each
cycle's plan goes through `EncounterWatch` (avoid start, side change, clear) and `MarginWatch`
(a vessel margin cut in a channel, and restored) and, once a vehicle second, through
`figures`. The lines pass the composer's rate limit and repeat rule.
Everything is timed on the vehicle's clock, so a replay sends the same texts at the same
point. Sent in shadow mode too: the operator is the one who must see what would be done.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.guidance.outputs import Outbox
from papf_companion.operator.encounters import EncounterView, EncounterWatch
from papf_companion.operator.figures import EncounterFigure, FigureClock, figures
from papf_companion.operator.intent import IntentComposer, IntentEvent, StatusLine
from papf_companion.operator.margins import MarginWatch
from papf_companion.planning.encounters import Encounter
from papf_companion.service.status import ServiceStatus


def statustext(line: StatusLine) -> Any:
    return mavlink.MAVLink_statustext_message(line.severity, line.text.encode("ascii"))


def named_value(now_s: float, name: str, value: float) -> Any:
    boot_ms = int(now_s * 1000) & 0xFFFFFFFF
    return mavlink.MAVLink_named_value_float_message(boot_ms, name.encode("ascii"), value)


class OperatorView:
    """Typed events and each cycle's plan in, STATUSTEXT / NAMED_VALUE_FLOAT into the outbox."""

    def __init__(self, out: Outbox, status: ServiceStatus) -> None:
        self.out = out
        self.status = status
        self.composer = IntentComposer()
        self.watch = EncounterWatch()
        self.margins = MarginWatch()
        self.clock = FigureClock()
        self.texts_sent = 0

    def event(self, event: IntentEvent, now_s: float) -> None:
        self._send(self.composer.compose(event, now_s), now_s)

    def _send(self, lines: Sequence[StatusLine], now_s: float) -> None:
        for line in lines:
            self.out.send(statustext(line))
            self.out.log(now_s, "intent", severity=line.severity, text=line.text)
            self.texts_sent += 1

    def cycle(self, now_s: float, planned: Any | None, encounters: Sequence[Encounter]) -> None:
        """End of a guidance cycle: `planned` the planner's output if it ran this cycle."""
        self._send(self.composer.poll(now_s), now_s)
        if planned is not None:
            views = [EncounterView(e.contact_id, str(e.situation), str(e.pass_side), e.cpa_m,
                                   e.active, e.range_m) for e in encounters]
            for event in (*self.watch.update(views),
                          *self.margins.update(planned.channel.margins_m)):
                self.event(event, now_s)
        if not self.clock.due(now_s):
            return
        if planned is not None:
            status = str(planned.status.value)
            clearance = planned.min_clearance_m
            goal = planned.goal_distance_m
            figs = [EncounterFigure(e.cpa_m, e.tcpa_s, e.active) for e in encounters]
        else:
            status = "failsafe" if self.status.failsafe else "yielded"
            clearance, goal, figs = None, None, []
        if clearance is not None and not math.isfinite(clearance):
            clearance = None
        for v in figures(figs, clearance, goal, status):
            self.out.send(named_value(now_s, v.name, v.value))
