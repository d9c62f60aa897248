"""Mode changes and what each mode starts with: Rover::set_mode and the modes' _enter.

A mixin of `core.Autopilot`. Whether a mode can start (estimate, home, mission), the
navigation demand it starts with (loiter, a waypoint home, the mission, stop), and the
commands that change that demand within a mode: guided targets and DO_CHANGE_SPEED.
"""

from __future__ import annotations

import math

from sitl_boat.autopilot import guided
from sitl_boat.autopilot.estimate import EKF_VELOCITY_HORIZ
from sitl_boat.autopilot.ids import SEV_INFO, SEV_NOTICE, SEV_WARNING
from sitl_boat.autopilot.modes import ENTERABLE, POSITION_MODES, VELOCITY_MODES, Mode
from sitl_boat.autopilot.state import Nav


class ModeEntry:
    """Entering modes and setting their navigation demand, on the autopilot's state."""

    def set_mode(self, number: int) -> bool:
        """Rover::set_mode: False (with ArduRover's STATUSTEXT) when the mode cannot start."""
        if number not in ENTERABLE or self.mode == Mode.INITIALISING:
            return False
        mode = Mode(number)
        if mode == self.mode:
            return True
        if not self._mode_can_start(mode):
            self.statustext(SEV_WARNING, "Flight mode change failed")
            return False
        self.mode = mode
        self._enter_mode_state(mode)
        return True

    def _mode_can_start(self, mode: Mode) -> bool:
        """Mode::enter, then the mode's own _enter.

        Mode::enter checks the estimate only while armed ("allow switching to any mode if
        disarmed. We rely on the arming check"): a position for POSITION_MODES
        (Rover::ekf_position_ok), a velocity (the EKF's horizontal velocity flag, set from its
        alignment) for VELOCITY_MODES. Then, armed or not: LOITER needs a location (the AHRS
        has one from the GPS fix on), RTL home, SMART_RTL an EKF origin and the path started at
        arming, AUTO a mission ("No Mission. Can't set AUTO."). GUIDED always starts: a boat
        loiters where it is, or holds still while there is no location yet.
        """
        est = self.est
        if self.armed:
            if mode in POSITION_MODES and not est.position_ok:
                return False
            if mode in VELOCITY_MODES and not est.position_ok and \
                    not est.ekf_flags & EKF_VELOCITY_HORIZ:
                return False
        if mode == Mode.LOITER:
            return self._have_location()
        if mode == Mode.RTL:
            return self.home is not None
        if mode == Mode.SMART_RTL:
            return est.origin is not None and self.smart_rtl_active
        if mode == Mode.AUTO and self.mission.count <= 1:
            self.statustext(SEV_NOTICE, "No Mission. Can't set AUTO.")
            return False
        return True

    def _have_location(self) -> bool:
        """AP_AHRS::get_location succeeds: before the EKF uses the GPS, its DCM fallback takes
        the location from the GPS fix."""
        return self.est.position_ok or self.est.have_fix

    def _here(self) -> tuple[float, float]:
        return self.est.x_east_m, self.est.y_north_m

    def start_loiter(self) -> None:
        """ModeLoiter::_enter about the boat's position; without a location it cannot start
        and the boat stops instead (ModeGuided::start_loiter failing -> start_stop)."""
        if not self._have_location():
            self.nav = Nav(submode="stop", held_heading_rad=self.est.heading_rad)
            return
        self.nav = Nav(submode="loiter", dest=self._here(),
                       held_heading_rad=self.est.heading_rad)

    def _start_wp(self, dest: tuple[float, float], speed_mps: float, notify: bool) -> None:
        self.nav = Nav(submode="wp", dest=dest, origin=self._here(), speed_mps=speed_mps,
                       notify_reached=notify, held_heading_rad=self.est.heading_rad)

    def _enter_mode_state(self, mode: Mode) -> None:
        self.guided_speed_mps = None
        self.auto_waiting = False
        if mode == Mode.GUIDED or mode == Mode.LOITER:
            self.start_loiter()
        elif mode in (Mode.RTL, Mode.SMART_RTL) and self.home is not None:
            self._start_wp((self.home.x_east_m, self.home.y_north_m), self._rtl_speed(), True)
        elif mode == Mode.AUTO:
            if self.est.origin is None:
                # ModeAuto::update: "don't start the mission until we have an origin"
                self.auto_waiting = True
                self.start_loiter()
            else:
                self._auto_start()
        else:
            self.nav = Nav(submode="stop", held_heading_rad=self.est.heading_rad)

    def _rtl_speed(self) -> float:
        rtl = self.params.get("RTL_SPEED")
        return rtl if rtl > 0.0 else self.wp_speed_mps

    # -- guided -----------------------------------------------------------------------------
    def apply_guided(self, target: guided.GuidedTarget | None) -> None:
        """Act on a parsed guided target (the caller has checked the mode is GUIDED)."""
        if target is None:
            self.counters.dropped_guided += 1
            return
        now = self.now_s
        if isinstance(target, guided.Refused):
            self.statustext(SEV_INFO, target.text)
        elif isinstance(target, guided.HeadingSpeed):
            self.nav = Nav(submode="heading", heading_rad=target.heading_rad,
                           speed_mps=target.speed_mps, target_time_s=now)
        elif isinstance(target, guided.TurnRateSpeed):
            self.nav = Nav(submode="turn_rate", turn_rate_radps=target.turn_rate_radps,
                           speed_mps=target.speed_mps, target_time_s=now)
        elif isinstance(target, guided.PositionTarget):
            self.guided_goto(target)

    def guided_goto(self, target: guided.PositionTarget) -> None:
        if target.lat_e7 is not None and target.lon_e7 is not None:
            x, y = self.frame.to_local_xy(target.lat_e7 * 1e-7, target.lon_e7 * 1e-7)
        elif target.x_east_m is not None and target.y_north_m is not None:
            x, y = target.x_east_m, target.y_north_m
        else:
            return
        speed = self.guided_speed_mps if self.guided_speed_mps is not None else \
            self.wp_speed_mps
        self._start_wp((x, y), speed, True)

    def set_desired_speed(self, speed_mps: float) -> bool:
        """DO_CHANGE_SPEED: Mode::set_desired_speed of the current mode."""
        if not math.isfinite(speed_mps) or speed_mps < 0.0:
            return False
        sub = self.nav.submode
        if self.mode == Mode.GUIDED:
            if sub in ("heading", "turn_rate", "stop"):
                return False
            self.guided_speed_mps = speed_mps
            if sub == "wp":
                self.nav.speed_mps = speed_mps
            return True
        if self.mode == Mode.AUTO:
            self.auto_speed_mps = speed_mps
            if sub == "wp":
                self.nav.speed_mps = speed_mps
            return True
        if self.mode in (Mode.RTL, Mode.SMART_RTL, Mode.LOITER):
            if sub == "wp":
                self.nav.speed_mps = speed_mps
            return True
        return False
