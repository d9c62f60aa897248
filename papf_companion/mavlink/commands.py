"""Commands kept alive over a lossy link: resent until their COMMAND_ACK, or given up.

The MAVLink command protocol: a COMMAND_LONG / COMMAND_INT is resent after a timeout (a
COMMAND_LONG with its confirmation counted up), an IN_PROGRESS ack stops the resends and waits
longer for the final one, and after the retries a failed `CommandResult` says so. Used by
`vehicle.VehicleLink`, which decides which acks are the autopilot's.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink.events import CommandResult, Event


@dataclass(slots=True)
class _PendingCommand:
    msg: Any
    sent_s: float
    sends: int = 1
    in_progress: bool = False


class PendingCommands:
    """The commands sent and not yet acknowledged, keyed by command id (all an ack carries)."""

    def __init__(self, timeout_s: float, retries: int, counters: Counter[str]) -> None:
        self.timeout_s = timeout_s
        self.retries = retries
        self.counters = counters
        """The link's counters: ``ack_not_for_us``, ``ack_unexpected`` are counted here."""
        self.pending: dict[int, _PendingCommand] = {}

    def send(self, msg: Any, now_s: float) -> list[Any]:
        """Keep a COMMAND_LONG/COMMAND_INT until its ack or timeout; a new command with the
        same id replaces the pending one."""
        if msg.get_type() not in ("COMMAND_LONG", "COMMAND_INT"):
            raise ValueError(f"send_command takes COMMAND_LONG or COMMAND_INT, got "
                             f"{msg.get_type()}")
        self.pending[msg.command] = _PendingCommand(msg, now_s)
        return [msg]

    def cancel(self, command: int) -> bool:
        """No more resends and no result for this command; True if one was pending."""
        return self.pending.pop(command, None) is not None

    def on_ack(self, msg: Any, now_s: float, system_id: int,
               component_id: int) -> list[Event]:
        """A COMMAND_ACK from the autopilot: the result of a pending command, if it is ours."""
        # the autopilot addresses its ack to the command's sender; behind a router we also
        # see acks meant for ground stations
        if msg.target_system not in (0, system_id) or \
                msg.target_component not in (0, component_id):
            self.counters["ack_not_for_us"] += 1
            return []
        pending = self.pending.get(msg.command)
        if pending is None:
            # e.g. the second ack when both the first send and a retry got through
            self.counters["ack_unexpected"] += 1
            return []
        if msg.result == mavlink.MAV_RESULT_IN_PROGRESS:
            # resending would restart it: wait for the final ack instead
            pending.in_progress = True
            pending.sent_s = now_s
            return []
        del self.pending[msg.command]
        return [CommandResult(msg.command, msg.result,
                              msg.result == mavlink.MAV_RESULT_ACCEPTED, False)]

    def due(self, now_s: float) -> tuple[list[Event], list[Any]]:
        """The resends due by ``now_s``, and a failed result for each command given up."""
        events: list[Event] = []
        out: list[Any] = []
        for command, pending in list(self.pending.items()):
            waited = now_s - pending.sent_s
            if pending.in_progress:
                give_up = waited >= self.timeout_s * (self.retries + 1)
            elif waited < self.timeout_s:
                continue
            else:
                give_up = pending.sends > self.retries
            if give_up:
                del self.pending[command]
                events.append(CommandResult(command, -1, False, True))
                continue
            if pending.in_progress:
                continue
            pending.msg = _retransmission(pending.msg)
            pending.sends += 1
            pending.sent_s = now_s
            out.append(pending.msg)
        return events, out


def _retransmission(msg: Any) -> Any:
    """COMMAND_LONG resends carry confirmation + 1, as the MAVLink command protocol asks, so
    the autopilot can tell a retry from a new command; COMMAND_INT has no such field."""
    if msg.get_type() != "COMMAND_LONG":
        return msg
    return mavlink.MAVLink_command_long_message(
        msg.target_system, msg.target_component, msg.command, min(msg.confirmation + 1, 255),
        msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
