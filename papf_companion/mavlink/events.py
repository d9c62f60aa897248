"""What the vehicle link reports to the service: small immutable facts, one class each."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class LinkUp:
    """An autopilot heartbeat arrived after silence (or for the first time)."""

    target_system: int
    target_component: int


@dataclass(frozen=True, slots=True)
class LinkLost:
    """No autopilot heartbeat for ``silence_s`` (longer than the link timeout)."""

    silence_s: float


@dataclass(frozen=True, slots=True)
class ModeChanged:
    """The heartbeat's custom_mode changed; ``old`` is None on the first heartbeat.

    ``reboot`` is True when the vehicle itself did it by restarting: the new mode is
    INITIALISING (ArduPilot enters it only at boot) while it was in another mode. Nobody's
    decision, so never an operator's action."""

    old: str | None
    new: str
    reboot: bool = False


@dataclass(frozen=True, slots=True)
class ArmedChanged:
    """The heartbeat's SAFETY_ARMED flag changed (also reported on the first heartbeat).

    ``reboot`` is True for the disarm that comes with a restart (the same heartbeat says
    INITIALISING, or a booting system status)."""

    armed: bool
    reboot: bool = False


@dataclass(frozen=True, slots=True)
class CommandResult:
    """The outcome of a command sent with retries: its final COMMAND_ACK, or no answer."""

    command: int
    result: int
    """MAV_RESULT: ACCEPTED 0, TEMPORARILY_REJECTED 1, DENIED 2, UNSUPPORTED 3, FAILED 4;
    -1 when it timed out."""
    accepted: bool
    timed_out: bool


@dataclass(frozen=True, slots=True)
class ParamReceived:
    name: str
    value: float


@dataclass(frozen=True, slots=True)
class ParamRequestFailed:
    """A requested parameter never arrived: the vehicle does not have it, or the link is
    losing every answer. The caller must not guess its value."""

    name: str
    attempts: int


@dataclass(frozen=True, slots=True)
class StatusText:
    """A STATUSTEXT from the autopilot, MAVLink 2 chunks joined. Severity is MAV_SEVERITY
    (0 emergency .. 7 debug)."""

    severity: int
    text: str


@dataclass(frozen=True, slots=True)
class VehicleRebooted:
    """time_boot_ms went backwards by more than a few seconds: the autopilot restarted, so
    its mode, arming, parameters and mission may all have changed."""


Event = (LinkUp | LinkLost | ModeChanged | ArmedChanged | CommandResult | ParamReceived
         | ParamRequestFailed | StatusText | VehicleRebooted)
