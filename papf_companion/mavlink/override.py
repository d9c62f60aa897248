"""Is the vehicle following our targets, or someone else's? Evidence from its own reports.

A second client on the autopilot's links can send its own GUIDED targets; the autopilot takes
the newest, so the boat turns away while the service believes it is steering. ArduRover does
not echo heading targets back (its NAV_CONTROLLER_OUTPUT reads 0 under guided heading control),
so the detector uses what it does report:

- a POSITION_TARGET_GLOBAL_INT, or a NAV_CONTROLLER_OUTPUT with a non-zero nav_bearing, while
  the service sends only heading/velocity targets: the vehicle is navigating to a point the
  service never sent (ArduRover reports both only in its waypoint and loiter sub-modes);
- its heading stays more than `tolerance_rad` off the service's newest target for longer than
  `confirm_s` although targets keep going out (a turn towards the target is allowed for:
  while the error shrinks at `min_turn_radps` or better it is a turn, not an override).

`update_*` return an `Override` once when it is confirmed and a cleared one (``active`` False)
when the vehicle is back on our targets. Pure: times are passed in (vehicle seconds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def _wrap(angle_rad: float) -> float:
    return math.remainder(angle_rad, math.tau)


@dataclass(frozen=True, slots=True)
class Override:
    active: bool
    reason: str
    since_s: float


class OverrideDetector:
    def __init__(self, *, tolerance_rad: float = math.radians(30.0), confirm_s: float = 3.0,
                 min_turn_radps: float = math.radians(5.0), stale_s: float = 1.0) -> None:
        if not (tolerance_rad > 0 and confirm_s > 0 and min_turn_radps >= 0 and stale_s > 0):
            raise ValueError("tolerance_rad, confirm_s and stale_s must be > 0, "
                             "min_turn_radps >= 0")
        self.tolerance_rad = tolerance_rad
        self.confirm_s = confirm_s
        self.min_turn_radps = min_turn_radps
        self.stale_s = stale_s
        self.active: Override | None = None
        self.count = 0
        """Overrides confirmed so far."""
        self._target_rad: float | None = None
        self._target_s = -math.inf
        self._off_since_s: float | None = None
        self._last_error: tuple[float, float] | None = None

    def target_sent(self, heading_enu_rad: float, now_s: float) -> None:
        """The service sent a heading (or velocity) target with this direction."""
        self._target_rad = heading_enu_rad
        self._target_s = now_s

    def _steering(self, now_s: float) -> bool:
        return self._target_rad is not None and now_s - self._target_s <= self.stale_s

    def _raise(self, reason: str, since_s: float) -> Override | None:
        if self.active is not None:
            return None
        self.count += 1
        self.active = Override(True, reason, since_s)
        return self.active

    def _clear(self, now_s: float) -> Override | None:
        if self.active is None:
            return None
        self.active = None
        return Override(False, "the vehicle follows the service's targets again", now_s)

    def update_position_target(self, now_s: float) -> Override | None:
        """The vehicle reported a POSITION_TARGET_GLOBAL_INT (a point it navigates to)."""
        if not self._steering(now_s):
            return None
        return self._raise("the vehicle reports a position target the service did not send",
                           now_s)

    def update_nav_bearing(self, nav_bearing_deg: float, now_s: float) -> Override | None:
        """NAV_CONTROLLER_OUTPUT.nav_bearing: 0 under ArduRover's guided heading control."""
        if not self._steering(now_s) or nav_bearing_deg == 0:
            return None
        return self._raise(f"the vehicle navigates on bearing {nav_bearing_deg:g} deg, not "
                           "on the service's heading targets", now_s)

    def update_heading(self, heading_enu_rad: float, now_s: float) -> Override | None:
        """The vehicle's measured heading (from its ATTITUDE)."""
        if not self._steering(now_s):
            self._off_since_s = None
            self._last_error = None
            return None
        assert self._target_rad is not None
        error = abs(_wrap(heading_enu_rad - self._target_rad))
        last, self._last_error = self._last_error, (error, now_s)
        if error <= self.tolerance_rad:
            self._off_since_s = None
            return self._clear(now_s)
        if last is not None and now_s > last[1]:
            closing_radps = (last[0] - error) / (now_s - last[1])
            if closing_radps >= self.min_turn_radps:
                self._off_since_s = None  # still turning towards the target
                return None
        if self._off_since_s is None:
            self._off_since_s = now_s
            return None
        if now_s - self._off_since_s >= self.confirm_s:
            return self._raise(
                f"the heading has stayed {math.degrees(error):.0f} deg off the service's "
                f"target for {now_s - self._off_since_s:.1f} s", self._off_since_s)
        return None
