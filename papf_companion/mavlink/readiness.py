"""Whether the autopilot says it can arm and navigate: its EKF flags and its pre-arm bit.

Apart from the link state machine (`vehicle.VehicleLink` keeps the newest reports) because
preflight judges the same flags without a link.
"""

from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

EKF_POSITION_NEEDED = (mavlink.EKF_ATTITUDE | mavlink.EKF_VELOCITY_HORIZ
                       | mavlink.EKF_POS_HORIZ_ABS)
"""EKF_STATUS_REPORT flags a Rover needs before GUIDED and arming can work: attitude,
horizontal velocity and an absolute horizontal position (not constant-position mode)."""


@dataclass(frozen=True, slots=True)
class Readiness:
    """Whether the autopilot reports itself able to arm and navigate now.

    ``ready`` is None while it has reported neither EKF_STATUS_REPORT nor the SYS_STATUS
    pre-arm bit (an autopilot that sends neither can only be asked).
    """

    ready: bool | None
    reason: str


def ekf_problem(flags: int) -> str | None:
    """Why these EKF_STATUS_REPORT flags cannot navigate, or None when they can."""
    if flags & mavlink.EKF_UNINITIALIZED:
        return "EKF not initialised"
    missing = EKF_POSITION_NEEDED & ~flags
    if missing or flags & mavlink.EKF_CONST_POS_MODE:
        return f"EKF has no absolute position yet (EKF_STATUS_REPORT flags {flags})"
    return None


def readiness(ekf_flags: int | None, prearm_ok: bool | None) -> Readiness:
    """What the newest EKF flags and the pre-arm check bit ArduPilot keeps in SYS_STATUS
    (healthy while armed) say about arming now; None for a report not yet received."""
    reasons = []
    if ekf_flags is not None:
        problem = ekf_problem(ekf_flags)
        if problem is not None:
            reasons.append(problem)
    if prearm_ok is False:
        reasons.append("pre-arm checks failing (SYS_STATUS)")
    if reasons:
        return Readiness(False, "; ".join(reasons))
    if ekf_flags is None and prearm_ok is None:
        return Readiness(None, "no EKF_STATUS_REPORT or SYS_STATUS pre-arm report")
    return Readiness(True, "ready to arm")
