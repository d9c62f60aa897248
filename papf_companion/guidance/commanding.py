"""Commanding: the guided target, and the mode and arm requests, as MAVLink messages.

Everything that would move the vehicle leaves through `Commander`, so `shadow` is checked in
one place (`_emit`): in shadow mode the service decides, logs and counts exactly as it would
when steering, but no target, mode change or arm command is sent.

A HOLD the service asks for is watched (`HoldWatch`) until the vehicle has acknowledged it
and its heartbeat shows it: leaving before that can lose it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from papf_companion.guidance.engagement import GUIDED, HOLD
from papf_companion.mavlink import messages as mm
from papf_companion.mavlink.vehicle import VehicleLink


@dataclass
class HoldWatch:
    """A HOLD we asked for, until acknowledged and shown (or `deadline_s` passes)."""

    deadline_s: float
    acked: bool = False
    refused: bool = False


class Commander:
    """Builds what is sent to steer the vehicle; `shadow`: build nothing, send nothing."""

    def __init__(self, link: VehicleLink, command: str, *, shadow: bool = False) -> None:
        if command not in ("attitude", "velocity"):
            raise ValueError(f"guidance.command must be attitude or velocity, got {command!r}")
        self.link = link
        self.command = command
        self.shadow = shadow
        self.hold: HoldWatch | None = None

    @property
    def target(self) -> tuple[int, int] | None:
        ts, tc = self.link.target_system, self.link.target_component
        return None if ts is None or tc is None else (ts, tc)

    def _emit(self, msgs: list[Any]) -> list[Any]:
        """The one gate of shadow mode for messages sent once."""
        return [] if self.shadow else msgs

    def _command(self, msg: Any, now_s: float) -> list[Any]:
        """A COMMAND_LONG the link resends until answered (in shadow mode never registered,
        so no retry or answer follows)."""
        return [] if self.shadow else self.link.send_command(msg, now_s)

    def steer(self, heading_enu_rad: float, speed_mps: float, wp_speed_mps: float,
              now_s: float) -> list[Any]:
        """The guided target for a heading and speed (capped at WP_SPEED, the autopilot's
        full-throttle speed, which also scales the attitude target's thrust)."""
        target = self.target
        assert target is not None
        speed = min(speed_mps, wp_speed_mps)
        boot_ms = int(now_s * 1000) & 0xFFFFFFFF
        if self.command == "attitude":
            msg = mm.attitude_target_heading(*target, heading_enu_rad, speed, wp_speed_mps,
                                             boot_ms)
        else:
            msg = mm.position_target_velocity_yaw(*target, heading_enu_rad, speed, boot_ms)
        return self._emit([msg])

    def request_mode(self, mode: str, now_s: float) -> list[Any]:
        """DO_SET_MODE (resent by the link until answered); the pending one is this now."""
        target = self.target
        assert target is not None
        self.hold = None
        return self._command(mm.set_mode(*target, mm.mode_number(mode)), now_s)

    def request_hold(self, now_s: float, confirm_s: float) -> list[Any]:
        """DO_SET_MODE HOLD, watched for `confirm_s` of vehicle time."""
        msgs = self.request_mode(HOLD, now_s)
        if not self.shadow:
            self.hold = HoldWatch(now_s + confirm_s)
        return msgs

    def request_arm(self, now_s: float) -> list[Any]:
        target = self.target
        assert target is not None
        return self._command(mm.arm(*target, True), now_s)

    def mode_result(self, accepted: bool, timed_out: bool) -> None:
        """The answer to our DO_SET_MODE."""
        if self.hold is not None:
            self.hold.acked = accepted
            self.hold.refused = not accepted and not timed_out

    def hold_settled(self, now_s: float) -> bool:
        """No HOLD of ours is in doubt: none asked for, acknowledged and shown in the
        heartbeat (or the vehicle left GUIDED otherwise), refused, or given up on."""
        w = self.hold
        if w is None or w.refused or now_s >= w.deadline_s:
            return True
        return w.acked and self.link.mode_name != GUIDED

    def rebase(self, step_s: float) -> None:
        if self.hold is not None:
            self.hold.deadline_s += step_s
