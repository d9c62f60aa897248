"""The autopilot emulation: MAVLink messages in, MAVLink messages and a ControlTarget out.

Sans-IO: nothing here opens a socket or reads a clock. The caller feeds decoded messages with
the id of the link they came on, sensor samples from the world, and the simulated time; it
collects the queued outgoing messages (each addressed to one link, or to all) and the
ControlTarget for the next physics step. Behaviour follows ArduRover (see docs/sitl_boat.md).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot import commands, guided, telemetry
from sitl_boat.autopilot.ais import AisSender, AisTable
from sitl_boat.autopilot.estimate import (
    DEFAULT_EKF_SETTLE_S,
    EKF_VELOCITY_HORIZ,
    Estimator,
    GpsSample,
    Location,
)
from sitl_boat.autopilot.mission import (
    DO_CHANGE_SPEED,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_WAYPOINT,
    MissionItem,
    MissionProtocol,
)
from sitl_boat.autopilot.modes import (
    ENTERABLE,
    NOT_ARMABLE_MODES,
    POSITION_MODES,
    VELOCITY_MODES,
    Mode,
)
from sitl_boat.autopilot.navigation import NavOutput, follow_track, loiter
from sitl_boat.autopilot.params import (
    STREAM_CHANNELS,
    STREAM_PARAM_DEFAULTS,
    ParamSpec,
    ParamStore,
    autopilot_param_specs,
)
from sitl_boat.autopilot.state import Counters, LinkState, Nav, Outgoing
from sitl_boat.autopilot.streams import (
    AIS_VESSEL,
    DATA_STREAM_GROUPS,
    GROUPS,
    HEARTBEAT,
    LinkStreams,
)
from sitl_boat.control import STOP, ControlTarget
from sitl_boat.geodesy import LocalFrame

SYSID = 1
COMPID = 1
BROADCAST: None = None

# MAV_SEVERITY
SEV_CRITICAL = 2
SEV_WARNING = 4
SEV_NOTICE = 5
SEV_INFO = 6

HOME_MIN_CHANGE_M = 0.5
"""Rover moves home to the vehicle while disarmed when it drifts further than this."""

BOOT_INIT_S = 1.0
"""Simulated seconds spent in INITIALISING (custom_mode 16, MAV_STATE_CALIBRATING) before the
boot mode. The real vehicle spends 1-2.5 s there calibrating its gyros; it sends only
HEARTBEAT (and STATUSTEXT) meanwhile, and takes no mode change or arming."""

# MIS_DONE_BEHAVE (ModeAuto::DoneBehaviour, Rover/mode.h)
DONE_HOLD, DONE_LOITER, DONE_ACRO, DONE_MANUAL = 0, 1, 2, 3

GUIDED_TIMEOUT_S = 3.0
"""ModeGuided::update stops a heading, turn-rate or velocity target 3 s after the last one.
Rover has no parameter for it (GUID_TIMEOUT is Copter's): the 3000 ms is in the firmware."""
GUIDED_TIMEOUT_TEXT = "target not received last 3secs, stopping"

# ARMING_CHECK bits (AP_Arming::ArmingChecks) that the emulated checks belong to
ARMING_CHECK_ALL, ARMING_CHECK_GPS, ARMING_CHECK_PARAMETERS = 1, 8, 32
PREARM_DISPLAY_PERIOD_S = 30.0
"""AP_Arming::update repeats failing pre-arm checks as "PreArm: ..." texts this often ..."""
PREARM_REPORT_AGAIN_S = 4.0
"""... and sooner, this long after the last display, when the checks have just started to
fail."""

BUILD_ERRORS = (ValueError, TypeError, OverflowError, ArithmeticError, AttributeError)
"""What a telemetry builder can raise on a nonsense state value (e.g. round(nan))."""


class Autopilot:
    """ArduRover-like autopilot over a LocalFrame; one instance per simulated vehicle."""

    def __init__(self, frame: LocalFrame, *, param_overrides: Mapping[str, float] | None = None,
                 extra_params: Iterable[ParamSpec] = (), epoch_unix_s: float = 0.0,
                 ekf_settle_s: float = DEFAULT_EKF_SETTLE_S,
                 params_source: str = "params") -> None:
        self.frame = frame
        self.params = ParamStore([*autopilot_param_specs(), *extra_params])
        if param_overrides:
            self.params.apply_overrides(param_overrides, params_source)
        self.params.subscribe(self._on_param_changed)
        self.est = Estimator(frame, settle_s=ekf_settle_s)
        self.epoch_unix_s = epoch_unix_s
        self.now_s = 0.0
        self.armed = False
        self.counters = Counters()
        self.links: dict[int, LinkState] = {}
        self.outbox: list[Outgoing] = []
        self._statustext_id = 0
        self.home: Location | None = None
        self.nav = Nav()
        self.ais = AisTable()
        self.ais_sender = AisSender()
        """One send cursor for every link, as AP_AIS keeps one _send_index."""
        self.throttle_pct = 0
        self.mission = MissionProtocol(self._home_item, self._send, self._on_mission_changed,
                                       self.statustext)
        self.auto_seq = 0
        self.auto_hold_until_s: float | None = None
        self.auto_complete = False
        self.auto_speed_mps: float | None = None
        self.guided_speed_mps: float | None = None
        self.auto_reached_pending: int | None = None
        """A waypoint with a hold time: MISSION_ITEM_REACHED goes out when the hold ends."""
        self.auto_waiting = False
        """AUTO was entered before there was an EKF origin: the mission starts with it."""
        self.smart_rtl_active = False
        """AP_SmartRTL starts its path when the vehicle arms with a position estimate; SMART_RTL
        cannot start before that."""
        self.prearm_ok = False
        """The pre-arm checks' result at the last 1 Hz update (AP_Notify::flags.pre_arm_check,
        which SYS_STATUS reports)."""
        self._prearm_last_result = False
        self._prearm_report_soon = False
        self._prearm_last_display_s = 0.0
        self._arming_update_s = BOOT_INIT_S
        self.mode = Mode.INITIALISING
        self._position_was_ok = False
        self._tick_cache: dict[int, Any] = {}
        self._guided_last: ControlTarget | None = None
        self._enter_mode_state(self.mode)

    def _boot_mode(self) -> Mode:
        """INITIAL_MODE if it can start at boot (disarmed, so only the mode's own conditions
        apply: GUIDED can, LOITER, AUTO, RTL and SMART_RTL cannot yet), else MANUAL. The real
        vehicle stays in INITIALISING when its INITIAL_MODE fails; MANUAL keeps this one
        usable."""
        initial = int(self.params.get("INITIAL_MODE"))
        if initial not in ENTERABLE:
            return Mode.MANUAL
        if not self._mode_can_start(Mode(initial)):
            self.statustext(SEV_WARNING, "Flight mode change failed")
            return Mode.MANUAL
        return Mode(initial)

    def _finish_boot(self) -> None:
        self.mode = self._boot_mode()
        self._enter_mode_state(self.mode)
        self.statustext(SEV_INFO, "ArduPilot Ready")

    # ---------------------------------------------------------------------------------------
    # links and output
    # ---------------------------------------------------------------------------------------
    def add_link(self, link: int) -> None:
        """Register a link; it gets the first free channel's SRn_ rates (capped at SR3_)."""
        used = {state.channel for state in self.links.values()}
        channel = next((c for c in range(STREAM_CHANNELS) if c not in used),
                       STREAM_CHANNELS - 1)
        rates = {suffix: self.params.get(f"SR{channel}_{suffix}")
                 for suffix, _ in STREAM_PARAM_DEFAULTS}
        self.links[link] = LinkState(channel, LinkStreams(channel, rates))

    def remove_link(self, link: int) -> None:
        self.links.pop(link, None)

    def _send(self, link: int | None, msg: Any) -> None:
        self.outbox.append(Outgoing(link, msg))

    def take_outgoing(self) -> list[Outgoing]:
        out, self.outbox = self.outbox, []
        return out

    def statustext(self, severity: int, text: str) -> None:
        """Queue a STATUSTEXT to every link (ArduPilot's GCS_SEND_TEXT).

        Texts longer than one message's 50 characters go out as MAVLink 2 chunks sharing a
        non-zero ``id`` with increasing ``chunk_seq``, as ArduPilot sends them.
        """
        raw = text.encode("ascii", "replace")
        if len(raw) <= 50:
            self._send(BROADCAST, mavlink.MAVLink_statustext_message(severity, raw))
            return
        self._statustext_id = self._statustext_id % 65535 + 1
        for seq, start in enumerate(range(0, len(raw), 50)):
            self._send(BROADCAST, mavlink.MAVLink_statustext_message(
                severity, raw[start:start + 50], self._statustext_id, seq))

    # ---------------------------------------------------------------------------------------
    # parameters
    # ---------------------------------------------------------------------------------------
    @property
    def wp_speed_mps(self) -> float:
        return self.params.get("WP_SPEED")

    def _on_param_changed(self, name: str, value: float) -> None:
        if name == "SIM_EKF_SETTLE_S":
            self.est.settle_s = value  # only matters until the estimate is good
            return
        if name.startswith("SR") and "_" in name and name[2:name.index("_")].isdigit():
            channel = int(name[2:name.index("_")])
            suffix = name[name.index("_") + 1:]
            for state in self.links.values():
                if state.channel == channel and suffix in GROUPS:
                    state.streams.set_group_rate(suffix, value)

    # ---------------------------------------------------------------------------------------
    # sensors
    # ---------------------------------------------------------------------------------------
    def update_sensors(self, now_s: float, heading_rad: float, yaw_rate_radps: float,
                       gps: GpsSample | None = None, throttle: float | None = None) -> None:
        """Feed the compass every step and a GPS reading whenever the receiver has a new one."""
        self.now_s = now_s
        self.est.update_attitude(heading_rad, yaw_rate_radps)
        if gps is not None:
            self.est.update_gps(gps, now_s)
        else:
            self.est.predict(now_s)
        if throttle is not None and math.isfinite(throttle):
            # VFR_HUD.throttle is uint16: GCS_MAVLINK::send_vfr_hud sends
            # abs(vfr_hud_throttle()), Rover's motors throttle in -100..100 percent
            pct = round(abs(throttle) * 100)
            self.throttle_pct = pct if pct < 100 else 100
        if self.est.position_ok and not self._position_was_ok:
            self._position_was_ok = True
            self.statustext(SEV_INFO, "EKF3 IMU0 is using GPS")
            self._update_home(force=True)
        elif gps is not None and self.est.have_fix and not self.armed:
            # ArduRover sets home from the first GPS fix, long before the EKF uses the GPS,
            # and then moves it with the boat while disarmed
            self._update_home(force=self.home is None)

    def ingest_ais(self, reports: list[Any], now_s: float) -> None:
        """New AIS reports from the receiver (the world's traffic); also expires old ones."""
        self.ais.ingest(reports, now_s)

    def _update_home(self, force: bool = False) -> None:
        here = self.est.location()
        if self.home is not None and not force:
            moved = math.hypot(here.x_east_m - self.home.x_east_m,
                               here.y_north_m - self.home.y_north_m)
            # ArduRover's threshold is 0.5 m of (smooth) EKF position; scale it by the GPS
            # accuracy so receiver noise alone does not keep moving home
            eph_m = float(getattr(self.est.gps, "eph_m", 0.0) or 0.0)
            if moved <= max(HOME_MIN_CHANGE_M, 2.0 * eph_m):
                return
        self.set_home(here)

    def set_home(self, loc: Location) -> None:
        """Move home and announce it: GPS_GLOBAL_ORIGIN (once the EKF has an origin) then
        HOME_POSITION, the order ArduRover sends them in."""
        self.home = loc
        origin = telemetry.gps_global_origin(self)
        if origin is not None:
            self._send(BROADCAST, origin)
        self._send(BROADCAST, telemetry.home_position(self))

    def _home_item(self) -> MissionItem:
        home = self.home or self.est.location()
        return MissionItem(0, 0, NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0, 0.0,
                           round(home.lat_deg * 1e7), round(home.lon_deg * 1e7), home.alt_m)

    # ---------------------------------------------------------------------------------------
    # input dispatch
    # ---------------------------------------------------------------------------------------
    def count_malformed(self, n: int) -> None:
        self.counters.malformed += n

    def count_not_for_us(self) -> None:
        """A message the router only forwarded (it was for another system or component)."""
        self.counters.not_for_us += 1

    def receive(self, link: int, msg: Any, now_s: float, *, for_us: bool = False) -> None:
        """Handle one decoded message that arrived on ``link``; never raises on bad content.

        ``for_us``: the router has already decided the vehicle handles it (see
        sitl_boat/routing.py); otherwise its target ids are checked here.
        """
        self.now_s = now_s
        self.counters.received += 1
        if link not in self.links:
            self.add_link(link)
        name = msg.get_type()
        if name.startswith("UNKNOWN") or name == "BAD_DATA":
            self.counters.unknown += 1
            return
        target_system = getattr(msg, "target_system", 0)
        target_component = getattr(msg, "target_component", 0)
        if not for_us and (target_system not in (0, SYSID) or (
                target_system == SYSID and target_component not in (0, COMPID))):
            self.counters.not_for_us += 1
            return
        handler = _HANDLERS.get(name)
        if handler is None:
            self.counters.ignored += 1
            return
        try:
            handler(self, msg, link)
        except (ValueError, TypeError, OverflowError, KeyError, IndexError, AttributeError):
            # a message whose fields decode but make no sense (e.g. NaN where an int is used)
            self.counters.malformed += 1

    # ---------------------------------------------------------------------------------------
    # modes
    # ---------------------------------------------------------------------------------------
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

    # -- auto -------------------------------------------------------------------------------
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

    # ---------------------------------------------------------------------------------------
    # arming
    # ---------------------------------------------------------------------------------------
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

    # ---------------------------------------------------------------------------------------
    # the per-step update
    # ---------------------------------------------------------------------------------------
    def step(self, now_s: float) -> ControlTarget:
        """Run the mode logic and telemetry for time ``now_s``; return the hull demand."""
        self.now_s = now_s
        if self.mode == Mode.INITIALISING and now_s >= BOOT_INIT_S - 1e-9:
            self._finish_boot()
        if self.auto_waiting and self.est.origin is not None and self.mode == Mode.AUTO:
            self.auto_waiting = False
            self._auto_start()
        if self.mode != Mode.INITIALISING:
            self._update_arming(now_s)
        target = self._run_mode(now_s)
        self.mission.update(now_s)
        self._send_streams(now_s)
        return target if self.armed else STOP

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

    def _is_last_nav(self) -> bool:
        for seq in range(self.mission.current_seq + 1, self.mission.count):
            item = self.mission.item(seq)
            if item is not None and item.command in (NAV_WAYPOINT, NAV_LOITER_UNLIM,
                                                     NAV_RETURN_TO_LAUNCH):
                return False
        return True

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

    # ---------------------------------------------------------------------------------------
    # telemetry streams
    # ---------------------------------------------------------------------------------------
    def _send_streams(self, now_s: float) -> None:
        cache = self._tick_cache
        cache.clear()
        booting = self.mode == Mode.INITIALISING
        for link, state in self.links.items():
            for msg_id in state.streams.due(now_s):
                if booting and msg_id != HEARTBEAT:
                    continue  # while INITIALISING ArduRover streams only its heartbeat
                if msg_id == AIS_VESSEL:
                    msg = self.ais_sender.next_message(self.ais, now_s)
                elif msg_id in cache:
                    msg = cache[msg_id]
                else:
                    msg = cache[msg_id] = self.build(msg_id)
                if msg is not None:
                    self.outbox.append(Outgoing(link, msg))

    def build(self, msg_id: int) -> Any | None:
        """telemetry.build, but a state that cannot be expressed skips the message."""
        try:
            return telemetry.build(self, msg_id)
        except BUILD_ERRORS:
            self.counters.build_failed += 1
            return None

    def request_data_stream(self, link: int, stream_id: int, rate_hz: int, start: int) -> None:
        state = self.links.get(link)
        groups = DATA_STREAM_GROUPS.get(stream_id)
        if state is None or groups is None or start not in (0, 1):
            return
        rate = float(rate_hz) if start == 1 else 0.0
        for group in groups:
            state.streams.set_group_rate(group, rate)
            name = f"SR{state.channel}_{group}"
            if name in self.params:
                self.params.set(name, rate)


_MANUAL_IDLE = ControlTarget("manual", throttle=0.0, steering=0.0)
# one hashed lookup per frame instead of building a tuple of enum members and comparing each
_STOPPED_MODES = frozenset({Mode.HOLD, Mode.INITIALISING})
_MANUAL_MODES = frozenset({Mode.MANUAL, Mode.ACRO, Mode.STEERING, Mode.SIMPLE})

_HANDLERS = commands.HANDLERS
