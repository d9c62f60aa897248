"""The autopilot emulation: MAVLink messages in, MAVLink messages and a ControlTarget out.

Sans-IO: nothing here opens a socket or reads a clock. The caller feeds decoded messages with
the id of the link they came on, sensor samples from the world, and the simulated time; it
collects the queued outgoing messages (each addressed to one link, or to all) and the
ControlTarget for the next physics step. Behaviour follows ArduRover (see docs/sitl_boat.md).

The state lives in this class and in the mixins it is made of, one job each: `mode_entry`
(mode changes, guided targets), `mode_run` (the demand each step), `auto` (the mission),
`arming` (checks, arm / disarm). The message handlers (`handlers`, `commands`, `telemetry`)
see it as `state.AutopilotSurface`, so none of those modules imports this one.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot import handlers, telemetry
from sitl_boat.autopilot.ais import AisSender, AisTable
from sitl_boat.autopilot.arming import Arming
from sitl_boat.autopilot.auto import AutoMission
from sitl_boat.autopilot.estimate import (
    DEFAULT_EKF_SETTLE_S,
    Estimator,
    GpsSample,
    Location,
)
from sitl_boat.autopilot.ids import BROADCAST, COMPID, SEV_INFO, SEV_WARNING, SYSID
from sitl_boat.autopilot.mission import NAV_WAYPOINT, MissionItem, MissionProtocol
from sitl_boat.autopilot.mode_entry import ModeEntry
from sitl_boat.autopilot.mode_run import ModeRun
from sitl_boat.autopilot.modes import ENTERABLE, Mode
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

HOME_MIN_CHANGE_M = 0.5
"""Rover moves home to the vehicle while disarmed when it drifts further than this."""

BOOT_INIT_S = 1.0
"""Simulated seconds spent in INITIALISING (custom_mode 16, MAV_STATE_CALIBRATING) before the
boot mode. The real vehicle spends 1-2.5 s there calibrating its gyros; it sends only
HEARTBEAT (and STATUSTEXT) meanwhile, and takes no mode change or arming."""

BUILD_ERRORS = (ValueError, TypeError, OverflowError, ArithmeticError, AttributeError)
"""What a telemetry builder can raise on a nonsense state value (e.g. round(nan))."""


class Autopilot(ModeEntry, ModeRun, AutoMission, Arming):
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
        self._init_auto()
        self.guided_speed_mps: float | None = None
        self.smart_rtl_active = False
        """AP_SmartRTL starts its path when the vehicle arms with a position estimate; SMART_RTL
        cannot start before that."""
        self._init_arming(BOOT_INIT_S)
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


_HANDLERS = handlers.HANDLERS
