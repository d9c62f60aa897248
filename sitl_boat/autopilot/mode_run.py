"""The current mode's demand each physics step: the ControlTarget the hull is given.

A mixin of `core.Autopilot`: stop or idle in the modes that do not navigate, the guided
heading / turn-rate target until GUIDED's 3 s timeout, track following to a waypoint (and
what reaching it means in each mode), loitering about a point.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot.ids import BROADCAST, SEV_INFO, SEV_WARNING
from sitl_boat.autopilot.modes import Mode
from sitl_boat.autopilot.navigation import NavOutput, follow_track, loiter
from sitl_boat.autopilot.state import Nav
from sitl_boat.control import STOP, ControlTarget

GUIDED_TIMEOUT_S = 3.0
"""ModeGuided::update stops a heading, turn-rate or velocity target 3 s after the last one.
Rover has no parameter for it (GUID_TIMEOUT is Copter's): the 3000 ms is in the firmware."""
GUIDED_TIMEOUT_TEXT = "target not received last 3secs, stopping"

_MANUAL_IDLE = ControlTarget("manual", throttle=0.0, steering=0.0)
# one hashed lookup per frame instead of building a tuple of enum members and comparing each
_STOPPED_MODES = frozenset({Mode.HOLD, Mode.INITIALISING})
_MANUAL_MODES = frozenset({Mode.MANUAL, Mode.ACRO, Mode.STEERING, Mode.SIMPLE})


class ModeRun:
    """The per-step mode logic, on the autopilot's mode, navigation and estimate."""

    def _run_mode(self, now_s: float) -> ControlTarget:
        mode = self.mode
        nav = self.nav
        if mode in _STOPPED_MODES:
            return STOP
        if mode in _MANUAL_MODES:
            return _MANUAL_IDLE
        sub = nav.submode
        if sub in ("heading", "turn_rate"):
            if now_s - nav.target_time_s > GUIDED_TIMEOUT_S:
                self.statustext(SEV_WARNING, GUIDED_TIMEOUT_TEXT)
                self.start_loiter()
            else:
                return self._guided_target(nav)
        nav = self.nav
        x, y = self._here()
        if nav.submode == "wp" and nav.dest is not None and nav.origin is not None:
            final = mode != Mode.AUTO or self._is_last_nav()
            out = follow_track(x, y, nav.origin, nav.dest, nav.speed_mps,
                               self.params.get("WP_RADIUS"), slow_at_end=final)
            nav.last = out
            if out.reached:
                self._wp_reached(out)
                return self._run_mode_after_reach(now_s)
            return ControlTarget("heading", heading_rad=out.heading_rad,
                                 speed_mps=out.speed_mps)
        if nav.submode == "loiter" and nav.dest is not None:
            return self._loiter_target(x, y)
        if mode == Mode.AUTO and self.auto_hold_until_s is not None and \
                now_s >= self.auto_hold_until_s:
            self._auto_hold_done()
        return STOP

    def _guided_target(self, nav: Nav) -> ControlTarget:
        """The demand of a guided heading / turn-rate target: the same every frame until the
        next command, so it is built once. The values are compared by identity, an exact test
        (-0.0 and NaN included) of whether ``nav`` still holds the floats it was built from."""
        last = self._guided_last
        if nav.submode == "heading":
            if last is None or last.kind != "heading" or last.heading_rad is not \
                    nav.heading_rad or last.speed_mps is not nav.speed_mps:
                last = ControlTarget("heading", heading_rad=nav.heading_rad,
                                     speed_mps=nav.speed_mps)
        elif last is None or last.kind != "turn_rate" or last.turn_rate_radps is not \
                nav.turn_rate_radps or last.speed_mps is not nav.speed_mps:
            last = ControlTarget("turn_rate", turn_rate_radps=nav.turn_rate_radps,
                                 speed_mps=nav.speed_mps)
        self._guided_last = last
        return last

    def _run_mode_after_reach(self, now_s: float) -> ControlTarget:
        if self.nav.submode == "loiter" and self.nav.dest is not None:
            x, y = self._here()
            return self._loiter_target(x, y)
        if self.nav.submode == "wp":
            return ControlTarget("heading", heading_rad=self.est.heading_rad, speed_mps=0.0)
        return STOP

    def _loiter_target(self, x: float, y: float) -> ControlTarget:
        nav = self.nav
        assert nav.dest is not None
        out = loiter(x, y, self.est.heading_rad, nav.held_heading_rad, nav.dest,
                     self.params.get("LOIT_RADIUS"), self.params.get("LOIT_SPEED_GAIN"),
                     self.guided_speed_mps or self.wp_speed_mps,
                     forward_only=int(self.params.get("LOIT_TYPE")) == 1)
        nav.last = out
        if not out.reached:
            nav.held_heading_rad = out.heading_rad
        return ControlTarget("heading", heading_rad=out.heading_rad, speed_mps=out.speed_mps)

    def _wp_reached(self, out: NavOutput) -> None:
        mode = self.mode
        if mode == Mode.AUTO:
            self._auto_reached(out.wp_distance_m)
            return
        if mode == Mode.GUIDED:
            if self.nav.notify_reached:
                self._send(BROADCAST, mavlink.MAVLink_mission_item_reached_message(0))
            self.start_loiter()
            return
        if mode in (Mode.RTL, Mode.SMART_RTL):
            if self.nav.notify_reached:
                self.statustext(SEV_INFO, "Reached destination")
            self.start_loiter()
            return
        self.start_loiter()

