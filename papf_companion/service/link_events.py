"""What the vehicle link's events change: link up / lost, mode and arming changes (and who made
them), command results, params, texts, a restarted or rebooted autopilot. Pure.

`mavlink.vehicle.VehicleLink` turns heartbeats, acks, params and texts into `mavlink.events`
events; this module logs each and hands it to the piece it concerns. A mode or arming change
made by a person gives the vehicle back to them (`has_steered` is cleared; on a mode change
the safety latch is reset too); an autopilot restart voids what we asked of the old boot.
"""

from __future__ import annotations

from papf_companion.guidance.engagement import BOOTING
from papf_companion.guidance.outputs import Outbox
from papf_companion.mavlink import events as ev
from papf_companion.operator import intent as said
from papf_companion.service.cycle import GuidanceCycle, Pieces
from papf_companion.service.failsafe import Failsafe
from papf_companion.service.goal_setup import GoalSetup
from papf_companion.service.reporting import Reporter
from papf_companion.service.status import ServiceStatus
from papf_companion.service.telemetry import TelemetryRequests

CMD_DO_SET_MODE = 176
CMD_COMPONENT_ARM_DISARM = 400
CMD_SET_MESSAGE_INTERVAL = 511


class LinkEvents:
    """The vehicle link's events, each to the piece it concerns."""

    def __init__(self, p: Pieces, cycler: GuidanceCycle, failsafe: Failsafe,
                 telemetry: TelemetryRequests, setup: GoalSetup, out: Outbox,
                 status: ServiceStatus, report: Reporter, *, mission_goals: bool) -> None:
        self.p = p
        self.cycler = cycler
        self.failsafe = failsafe
        self.telemetry = telemetry
        self.setup = setup
        self.out = out
        self.status = status
        self.report = report
        self.mission_goals = mission_goals
        """goals.source is mission: every link-up downloads it."""

    def on_event(self, event: ev.Event, now: float) -> None:
        p, log = self.p, self.out.log
        if isinstance(event, ev.LinkUp):
            log(now, "link", state="up", target_system=event.target_system,
                target_component=event.target_component)
            self.link_up(now)
        elif isinstance(event, ev.LinkLost):
            self.link_down(f"no heartbeat for {event.silence_s:.1f} s", now)
        elif isinstance(event, ev.ModeChanged) and (event.reboot or event.new == BOOTING):
            self.status.mode = event.new
            log(now, "mode", old=event.old, new=event.new, by="vehicle",
                reason="autopilot restarted")
            self._vehicle_restarted(now)
        elif isinstance(event, ev.ArmedChanged) and event.reboot:
            self.status.armed = event.armed
            log(now, "armed", armed=event.armed, by="vehicle", reason="autopilot restarted")
            self._vehicle_restarted(now)
        elif isinstance(event, ev.ModeChanged):
            operator = p.engagement.on_mode_changed(event.old, event.new, now)
            self.status.mode = event.new
            log(now, "mode", old=event.old, new=event.new,
                by="operator" if operator else (
                    "vehicle" if event.old in (None, BOOTING) else "service"))
            if operator:
                self._tell_yielded(said.Yielded(event.new, "operator"), now)
            if operator:
                p.safety.reset_latch()
                p.steering.reset_reference()
                self.cycler.has_steered = False
        elif isinstance(event, ev.ArmedChanged):
            self.status.armed = event.armed
            operator = p.engagement.on_armed_changed(event.armed, now)
            log(now, "armed", armed=event.armed, by="operator" if operator else "vehicle")
            if operator:
                self._tell_yielded(said.Yielded(self.status.mode or "", "operator",
                                                disarmed=True), now)
            if operator:
                self.cycler.has_steered = False
        elif isinstance(event, ev.CommandResult):
            log(now, "command_result", command=event.command, result=event.result,
                accepted=event.accepted, timed_out=event.timed_out)
            if event.command == CMD_SET_MESSAGE_INTERVAL:
                self.telemetry.on_result(event.accepted, now)
            elif event.command == CMD_COMPONENT_ARM_DISARM:
                p.arming.on_result(event.accepted, now)
            elif event.command == CMD_DO_SET_MODE:
                p.commander.mode_result(event.accepted, event.timed_out)
        elif isinstance(event, ev.ParamReceived):
            log(now, "param", name=event.name, value=event.value)
            p.params.on_param(event.name, now)
        elif isinstance(event, ev.ParamRequestFailed):
            p.params.on_param_failed(event.name, event.attempts, now)
        elif isinstance(event, ev.StatusText):
            log(now, "statustext", severity=event.severity, text=event.text)
            p.arming.on_statustext(event.text, now)
        elif isinstance(event, ev.VehicleRebooted):
            log(now, "vehicle_rebooted", reason="its time_boot_ms went back (a new boot)")
            self._vehicle_restarted(now)
            # Everything timed on the old boot clock is void: filters and tracks start over.
            if p.sensing.frame is not None:
                p.sensing.start(p.sensing.frame)
            p.steering.reset()
            self.cycler.has_steered = False
            self.link_up(now)

    def _tell_yielded(self, told: said.Yielded, now: float) -> None:
        """An operator's mode change or disarm is told only when we had the boat (engaged, or
        steered it) and really steer (not in shadow mode)."""
        if (self.status.engaged or self.cycler.has_steered) and not self.p.commander.shadow:
            self.report.tell(told, now)

    def _vehicle_restarted(self, now: float) -> None:
        """The autopilot restarted (its heartbeat, or its clock, says so): nobody's decision.
        Our requests to the old boot are void and we have not steered the new one; under
        takeover the start-up procedure runs again (EngagementPolicy.on_vehicle_restart)."""
        p = self.p
        p.engagement.on_vehicle_restart(now)
        for command in (CMD_DO_SET_MODE, CMD_COMPONENT_ARM_DISARM):
            p.link.cancel_command(command)
        p.commander.hold = None
        self.cycler.has_steered = False
        p.steering.reset_reference()

    def link_up(self, now: float) -> None:
        """A new link (or a new boot): what it is asked for, and the mission if it is ours."""
        self.p.arming.link_up_s = now
        self.telemetry.start(now)
        self.out.send_all(self.p.params.request(now))
        if self.mission_goals:
            self.setup.request_mission(now)

    def link_down(self, why: str, now: float) -> None:
        if self.status.link_up or why.startswith("transport"):
            self.out.log(now, "link", state="lost", reason=why)
        self.status.link_up = False
        self.p.steering.reset_reference()
        self.failsafe.suspend_hold(now)
