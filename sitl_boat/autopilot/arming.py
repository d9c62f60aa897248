"""Arming: the pre-arm checks, arm / disarm, and the 1 Hz pre-arm update SYS_STATUS reports.

A mixin of `core.Autopilot`: it reads the autopilot's mode, estimate, home and parameters and
sends STATUSTEXT through it. Apart because AP_Arming's rules are a job of their own.
"""

from __future__ import annotations

from sitl_boat.autopilot.ids import SEV_CRITICAL, SEV_INFO, SEV_WARNING
from sitl_boat.autopilot.modes import NOT_ARMABLE_MODES, POSITION_MODES, VELOCITY_MODES, Mode

# ARMING_CHECK bits (AP_Arming::ArmingChecks) that the emulated checks belong to
ARMING_CHECK_ALL, ARMING_CHECK_GPS, ARMING_CHECK_PARAMETERS = 1, 8, 32
PREARM_DISPLAY_PERIOD_S = 30.0
"""AP_Arming::update repeats failing pre-arm checks as "PreArm: ..." texts this often ..."""
PREARM_REPORT_AGAIN_S = 4.0
"""... and sooner, this long after the last display, when the checks have just started to
fail."""


class Arming:
    """AP_Arming_Rover's checks and the pre-arm flag, on the autopilot's state."""

    def _init_arming(self, first_update_s: float) -> None:
        """The state of the 1 Hz update, whose first run is at ``first_update_s`` (boot)."""
        self.prearm_ok = False
        """The pre-arm checks' result at the last 1 Hz update (AP_Notify::flags.pre_arm_check,
        which SYS_STATUS reports)."""
        self._prearm_last_result = False
        self._prearm_report_soon = False
        self._prearm_last_display_s = 0.0
        self._arming_update_s = first_update_s

    def _check_enabled(self, bit: int) -> bool:
        """AP_Arming::check_enabled: ARMING_CHECK 1 (all) or the check's own bit."""
        checks = int(self.params.get("ARMING_CHECK"))
        return bool(checks & ARMING_CHECK_ALL or checks & bit)

    def prearm_failures(self) -> list[str]:
        """The failing pre-arm checks in AP_Arming's words (sent after "PreArm: " or "Arm: ").

        AP_Arming_Rover::pre_arm_checks runs every group and reports every failure; within a
        group the first failure ends it. Emulated: the GPS group (AP_Arming::gps_checks, then
        the AHRS check of AP_Arming_Rover::gps_checks, skipped in a mode that needs neither a
        position nor a velocity), WP_SPEED (parameter_checks) and the mode (mode_checks).
        ARMING_CHECK 0 leaves only the mandatory checks, which always pass here.
        """
        if int(self.params.get("ARMING_CHECK")) == 0:
            return []
        failures: list[str] = []
        est = self.est
        if self.mode in POSITION_MODES or self.mode in VELOCITY_MODES:
            if self._check_enabled(ARMING_CHECK_GPS) and not est.have_fix:
                failures.append("GPS 1: Bad fix")
            elif self._check_enabled(ARMING_CHECK_GPS) and self.home is None:
                failures.append("AHRS: waiting for home")
            elif not est.position_ok:
                # AP_AHRS::pre_arm_check: the AHRS runs on DCM until the EKF uses the GPS
                failures.append("AHRS: not using configured AHRS type")
        if self._check_enabled(ARMING_CHECK_PARAMETERS) and self.wp_speed_mps <= 0.0:
            failures.append("WP_SPEED too low")
        if self.mode in NOT_ARMABLE_MODES:
            failures.append("Mode not armable")
        return failures

    def arm(self, force: bool) -> bool:
        """AP_Arming_Rover::arm: the checks (unless forced), each failure as "Arm: ..."."""
        if self.armed:
            return True
        if self.mode == Mode.INITIALISING:
            if not force:
                self.statustext(SEV_CRITICAL, "Arm: System not initialised")
            return False  # the vehicle is still booting; nothing can arm it
        if not force:
            failures = self.prearm_failures()
            for failure in failures:
                self.statustext(SEV_CRITICAL, f"Arm: {failure}")
            if failures:
                return False
        self.armed = True
        # AP_SmartRTL::set_home: the return path starts here if there is a position
        self.smart_rtl_active = self.smart_rtl_active or self.est.position_ok
        if not force and int(self.params.get("ARMING_CHECK")) == 0:
            self.statustext(SEV_WARNING, "Warning: Arming Checks Disabled")
        self.statustext(SEV_INFO, "Throttle armed")
        return True

    def disarm(self) -> bool:
        if self.armed:
            self.armed = False
            self.statustext(SEV_INFO, "Throttle disarmed")
        return True

    def _update_arming(self, now_s: float) -> None:
        """The 1 Hz pre-arm update: Rover::one_second_loop sets the pre-arm flag SYS_STATUS
        reports (always passing while armed), and AP_Arming::update shows the failures as
        "PreArm: ..." every 30 s, or 4 s after the last display when the checks have just
        started failing."""
        if now_s < self._arming_update_s - 1e-9:
            return
        self._arming_update_s += 1.0
        if self._arming_update_s <= now_s:  # a long step: no catching up
            self._arming_update_s = now_s + 1.0
        if self.armed:
            self.prearm_ok = True
            return
        display = (self._prearm_report_soon and
                   now_s - self._prearm_last_display_s > PREARM_REPORT_AGAIN_S) or \
            now_s - self._prearm_last_display_s > PREARM_DISPLAY_PERIOD_S
        if display:
            self._prearm_report_soon = False
            self._prearm_last_display_s = now_s
        failures = self.prearm_failures()
        if display:
            for failure in failures:
                self.statustext(SEV_CRITICAL, f"PreArm: {failure}")
        passed = not failures
        if not passed and self._prearm_last_result:
            self._prearm_report_soon = True
        self._prearm_last_result = passed
        self.prearm_ok = passed
