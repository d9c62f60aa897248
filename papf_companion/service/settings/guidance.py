"""How the service steers: the `guidance` and `keepup` sections and their choices."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from papf_companion.config.yamlio import Section

COMMAND_KINDS = ("attitude", "velocity")
"""`attitude`: SET_ATTITUDE_TARGET (heading quaternion + thrust = speed / WP_SPEED);
`velocity`: SET_POSITION_TARGET_GLOBAL_INT velocity + yaw."""


ENGAGEMENTS = ("wait", "takeover")


GUIDANCE_MODES = ("steer", "shadow")
"""steer: the service commands the vehicle; shadow: it plans, logs and tells the operator, but
never sends a target, a mode change or an arm command (first sea trials)."""


HOLD_CHOICES = ("hold", "none")


@dataclass(frozen=True)
class KeepUpConfig:
    """When the service counts itself behind, on the vehicle's clock."""

    max_telemetry_age_s: float = 0.5
    """A cycle acting on a position older than this is late (a `behind` event)."""
    max_target_interval_s: float = 1.0
    """Targets further apart than this while steering are a gap (a `behind` event)."""
    failsafe_gap_fraction: float = 0.5
    """A gap of this fraction of the guided timeout is a failsafe cause: the vehicle is about to
    stop on its own, so the service stops steering and holds rather than race it."""


@dataclass(frozen=True)
class GuidanceConfig:
    mode: str = "steer"
    """One of GUIDANCE_MODES (`run --shadow` sets shadow)."""
    rate_hz: float = 5.0
    command: str = "attitude"
    engagement: str = "wait"
    arm: bool = True
    """Under `takeover`, also arm the vehicle (never under `wait`)."""
    arm_attempts: int = 5
    """Under `takeover`: arm commands the vehicle may refuse, although it reports itself
    armable, before the service leaves arming to the operator."""
    arm_retry_s: float = 2.0
    """Vehicle seconds after the first refusal before asking again; doubles each time."""
    arm_retry_max_s: float = 30.0
    """The longest wait between two arm attempts."""
    at_last_goal: str = "hold"
    on_exit: str = "hold"
    on_failsafe: str = "hold"
    max_estimate_age_s: float = 1.0
    """Own-ship position older than this (vehicle time) stops the steering."""
    max_heading_lag_rad: float = math.radians(30.0)
    """The planner's heading reference is re-anchored to the measured heading beyond this."""
    keep_clear_max_s: float = 120.0
    """A planner HOLD (stall, no way through, unreachable goal) with a vessel closing: keep
    clear of it for at most this long before holding (guidance/keep_clear.py); 0: hold at
    once."""
    last_goal_keep_clear_max_s: float = 120.0
    """The last goal reached (`at_last_goal: hold`) with a vessel closing: keep clear of it
    for at most this long before the HOLD, so the boat does not stop in its path; 0: hold at
    once."""


def parse_keepup(sec: Section | None, period_s: float) -> KeepUpConfig:
    """The keep-up limits; the default target interval is at least two guidance periods."""
    d = KeepUpConfig()
    interval_s = max(d.max_target_interval_s, 2.0 * period_s)
    if sec is None:
        return dataclasses.replace(d, max_target_interval_s=interval_s)
    out = KeepUpConfig(
        max_telemetry_age_s=sec.number("max_telemetry_age_s", d.max_telemetry_age_s,
                                       min_value=0.01, max_value=10.0),
        max_target_interval_s=sec.number("max_target_interval_s", interval_s,
                                         min_value=0.05, max_value=10.0),
        failsafe_gap_fraction=sec.number("failsafe_gap_fraction", d.failsafe_gap_fraction,
                                         min_value=0.05, max_value=1.0),
    )
    sec.done()
    return out


def parse_guidance(sec: Section | None) -> GuidanceConfig:
    if sec is None:
        return GuidanceConfig()
    d = GuidanceConfig()
    out = GuidanceConfig(
        mode=sec.text("mode", d.mode, GUIDANCE_MODES),
        rate_hz=sec.number("rate_hz", d.rate_hz, min_value=1.0, max_value=20.0),
        command=sec.text("command", d.command, COMMAND_KINDS),
        engagement=sec.text("engagement", d.engagement, ENGAGEMENTS),
        arm=sec.boolean("arm", d.arm),
        arm_attempts=sec.integer("arm_attempts", d.arm_attempts, min_value=1, max_value=100),
        arm_retry_s=sec.number("arm_retry_s", d.arm_retry_s, min_value=0.5, max_value=300.0),
        arm_retry_max_s=sec.number("arm_retry_max_s", d.arm_retry_max_s, min_value=0.5,
                                   max_value=3600.0),
        at_last_goal=sec.text("at_last_goal", d.at_last_goal, HOLD_CHOICES),
        on_exit=sec.text("on_exit", d.on_exit, HOLD_CHOICES),
        on_failsafe=sec.text("on_failsafe", d.on_failsafe, HOLD_CHOICES),
        max_estimate_age_s=sec.number(
            "max_estimate_age_s", d.max_estimate_age_s, min_value=0.1, max_value=10.0
        ),
        max_heading_lag_rad=math.radians(
            sec.number("max_heading_lag_deg", math.degrees(d.max_heading_lag_rad),
                       min_value=1.0, max_value=180.0)
        ),
        keep_clear_max_s=sec.number("keep_clear_max_s", d.keep_clear_max_s, min_value=0.0,
                                    max_value=3600.0),
        last_goal_keep_clear_max_s=sec.number(
            "last_goal_keep_clear_max_s", d.last_goal_keep_clear_max_s, min_value=0.0,
            max_value=3600.0),
    )
    if out.mode == "shadow" and out.engagement == "takeover":
        sec.fail("engagement", "takeover changes the mode and arms, which shadow mode never does",
                 "use engagement: wait with mode: shadow (or mode: steer to take over)")
    if out.arm_retry_max_s < out.arm_retry_s:
        sec.fail("arm_retry_max_s", f"{out.arm_retry_max_s:g} s is shorter than arm_retry_s "
                 f"{out.arm_retry_s:g} s", "make the longest back-off at least the first")
    sec.done()
    return out
