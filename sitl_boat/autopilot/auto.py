"""AUTO: running the autopilot's mission item by item, as ArduRover's ModeAuto does.

A mixin of `core.Autopilot`: DO items run inline, the first NAV item becomes the navigation
demand, a reached item is reported (MISSION_ITEM_REACHED, "Reached waypoint #n") and the end
of the mission follows MIS_DONE_BEHAVE. The mission protocol itself (upload, download,
current item) is `mission.MissionProtocol`'s.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot import telemetry
from sitl_boat.autopilot.ids import BROADCAST, SEV_INFO, SEV_NOTICE
from sitl_boat.autopilot.mission import (
    DO_CHANGE_SPEED,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_WAYPOINT,
)
from sitl_boat.autopilot.modes import Mode
from sitl_boat.autopilot.state import Nav

# MIS_DONE_BEHAVE (ModeAuto::DoneBehaviour, Rover/mode.h)
DONE_HOLD, DONE_LOITER, DONE_ACRO, DONE_MANUAL = 0, 1, 2, 3


class AutoMission:
    """ModeAuto's mission running, on the autopilot's mission, navigation and mode."""

    def _init_auto(self) -> None:
        self.auto_seq = 0
        self.auto_hold_until_s: float | None = None
        self.auto_complete = False
        self.auto_speed_mps: float | None = None
        self.auto_reached_pending: int | None = None
        """A waypoint with a hold time: MISSION_ITEM_REACHED goes out when the hold ends."""
        self.auto_waiting = False
        """AUTO was entered before there was an EKF origin: the mission starts with it."""

    def _auto_start(self) -> None:
        if self.auto_complete or not 0 < self.mission.current_seq < self.mission.count:
            self.mission.current_seq = 1
        self.auto_complete = False
        self.auto_speed_mps = None
        self._auto_run_from(self.mission.current_seq)

    def _auto_run_from(self, seq: int) -> None:
        """Run DO items inline from ``seq`` and start the first NAV item found."""
        self.auto_hold_until_s = None
        self.auto_reached_pending = None
        while seq < self.mission.count:
            item = self.mission.item(seq)
            if item is None:
                break
            if item.command == DO_CHANGE_SPEED:
                if item.param2 > 0.0:
                    self.auto_speed_mps = item.param2
                seq += 1
                continue
            if item.command in (NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH):
                self._set_auto_seq(seq)
                speed = self.auto_speed_mps or self.wp_speed_mps
                if item.command == NAV_RETURN_TO_LAUNCH:
                    home = self.home or self.est.location()
                    dest = (home.x_east_m, home.y_north_m)
                    speed = self._rtl_speed()
                elif item.x == 0 and item.y == 0:
                    dest = self._here()
                else:
                    dest = self.frame.to_local_xy(item.x * 1e-7, item.y * 1e-7)
                origin = self.nav.dest if self.nav.submode == "wp" and self.nav.dest else \
                    self._here()
                self.nav = Nav(submode="wp", dest=dest, origin=origin, speed_mps=speed,
                               held_heading_rad=self.est.heading_rad)
                return
            seq += 1  # commands this emulation does not act on are skipped
        self._auto_finish()

    def _set_auto_seq(self, seq: int) -> None:
        if seq != self.mission.current_seq:
            self.mission.current_seq = seq
            self._send(BROADCAST, telemetry.mission_current(self))
        self.auto_seq = seq

    def _auto_finish(self) -> None:
        """ModeAuto::exit_mission: "Mission Complete", then MIS_DONE_BEHAVE.

        0 stops and 1 loiters *within AUTO* (custom_mode stays 10); 2 switches to ACRO and 3
        to MANUAL, falling back to the stop if that mode cannot start.
        """
        self.auto_complete = True
        self.auto_hold_until_s = None
        self.statustext(SEV_NOTICE, "Mission Complete")
        behave = int(self.params.get("MIS_DONE_BEHAVE"))
        if behave == DONE_LOITER:
            self.start_loiter()
            return
        if behave == DONE_ACRO and self.set_mode(Mode.ACRO):
            return
        if behave == DONE_MANUAL and self.set_mode(Mode.MANUAL):
            return
        self.nav = Nav(submode="stop", held_heading_rad=self.est.heading_rad)

    def _auto_reached(self, dist_m: float) -> None:
        seq = self.mission.current_seq
        item = self.mission.item(seq)
        if item is None:
            self._auto_finish()
            return
        if item.command == NAV_LOITER_UNLIM:
            dest = self.nav.dest
            self.start_loiter()
            if dest is not None:
                self.nav.dest = dest
            self.auto_hold_until_s = math.inf
            return
        delay = item.param1 if item.command == NAV_WAYPOINT and item.param1 > 0 else 0.0
        if item.command == NAV_WAYPOINT:
            # ModeAuto::verify_nav_wp is the only sender of this text (not verify_RTL)
            text = f"Reached waypoint #{seq}"
            if delay > 0.0:
                text += f". Loiter for {int(delay)} seconds"
            self.statustext(SEV_INFO, text)
        if delay > 0.0:
            # the command completes (MISSION_ITEM_REACHED) when the hold ends
            self.auto_hold_until_s = self.now_s + delay
            self.auto_reached_pending = seq
            self.nav = Nav(submode="stop", held_heading_rad=self.est.heading_rad,
                           dest=self.nav.dest)
            return
        self._send(BROADCAST, mavlink.MAVLink_mission_item_reached_message(seq))
        self._auto_run_from(seq + 1)

    def _auto_hold_done(self) -> None:
        seq = self.mission.current_seq
        if self.auto_reached_pending is not None:
            self._send(BROADCAST, mavlink.MAVLink_mission_item_reached_message(
                self.auto_reached_pending))
            self.auto_reached_pending = None
        self._auto_run_from(seq + 1)

    def _on_mission_changed(self) -> None:
        self.auto_complete = False
        if self.mode == Mode.AUTO:
            if self.mission.count <= 1:
                self.mode = Mode.HOLD
                self._enter_mode_state(Mode.HOLD)
            else:
                self._auto_run_from(self.mission.current_seq)

    def set_mission_current(self, seq: int) -> bool:
        if not self.mission.set_current(seq):
            return False
        self.auto_complete = False
        if self.mode == Mode.AUTO:
            self._auto_run_from(seq)
        self._send(BROADCAST, telemetry.mission_current(self))
        return True

    def _is_last_nav(self) -> bool:
        for seq in range(self.mission.current_seq + 1, self.mission.count):
            item = self.mission.item(seq)
            if item is not None and item.command in (NAV_WAYPOINT, NAV_LOITER_UNLIM,
                                                     NAV_RETURN_TO_LAUNCH):
                return False
        return True

