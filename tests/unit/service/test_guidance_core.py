"""The guidance core alone: decoded messages and vehicle times in, outputs back, no shell.

What the extension points promise: shadow mode decides and logs as usual but sends nothing
that moves the vehicle; an extra failsafe cause stops steering and asks for HOLD like the
built-in ones; a second contact source feeds the same tracker; state changes come out as
operator intent; a cycle's plan record is logged after the cycle's other records.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.estimation.samples import AisSample
from papf_companion.guidance.outputs import Outputs
from papf_companion.service.config import load_service_config
from papf_companion.service.core import GuidanceCore
from papf_companion.service.failsafe import CauseContext
from papf_companion.service.vehicle_time import VehicleTime

LAT0, LON0 = 50.78, -1.2
MAV = mavlink.MAVLink(None, 1, 1)
GUIDED = 15


def _msg(m: Any) -> Any:
    m.pack(MAV)
    return m


def heartbeat(mode: int = GUIDED, armed: bool = True) -> Any:
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
        mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
    return _msg(mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base, mode,
        mavlink.MAV_STATE_ACTIVE, 3))


def param(name: str, value: float) -> Any:
    return _msg(mavlink.MAVLink_param_value_message(
        name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32, 100, 65535))


def position(t_s: float, north_m: float) -> Any:
    return _msg(mavlink.MAVLink_global_position_int_message(
        int(t_s * 1000), int((LAT0 + north_m / 111_200.0) * 1e7), int(LON0 * 1e7), 0, 0,
        200, 0, 0, 0))


def attitude(t_s: float) -> Any:
    return _msg(mavlink.MAVLink_attitude_message(int(t_s * 1000), 0.0, 0.0, 0.0, 0.0, 0.0,
                                                 0.0))


class Driver:
    """Plays the shell: vehicle time from the messages, one cycle when one is due."""

    def __init__(self, tmp_path: Path, **core_args: Any) -> None:
        cfg_path = tmp_path / "service.yaml"
        cfg_path.write_text(f"""
origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}
goals: {{waypoints: [{{x_m: 0.0, y_m: 500.0}}]}}
guidance: {{engagement: wait}}
logs: {{tlog: false, events: false}}
""")
        self.core = GuidanceCore(load_service_config(cfg_path), **core_args)
        self.core.transport_open = True
        self.outputs: list[Outputs] = [self.core.out.take()]
        self.t_s = 0.0

    def time(self) -> VehicleTime:
        return VehicleTime(self.t_s, self.t_s)

    def give(self, msg: Any) -> None:
        self.outputs.append(self.core.on_message(msg, self.time()))
        if self.core.cycle_due:
            self.outputs.append(self.core.cycle(self.time()))

    def start(self) -> None:
        self.give(heartbeat())
        self.give(param("WP_SPEED", 2.0))
        self.give(param("GUID_TIMEOUT", 3.0))

    def sail(self, n: int = 10) -> None:
        for i in range(n):
            self.t_s = 1.0 + 0.2 * i
            self.give(heartbeat())
            self.give(attitude(self.t_s))
            self.give(position(self.t_s, 0.4 * i))

    def sent(self, kind: str) -> list[Any]:
        return [m for o in self.outputs for m in o.messages if m.get_type() == kind]

    def logs(self, kind: str) -> list[dict[str, Any]]:
        return [r.fields for o in self.outputs for r in o.logs if r.kind == kind]

    def mode_requests(self, mode_number: int) -> list[Any]:
        return [m for m in self.sent("COMMAND_LONG")
                if m.command == mavlink.MAV_CMD_DO_SET_MODE and int(m.param2) == mode_number]


def test_the_core_steers_and_logs_the_plan_after_the_cycle_s_other_records(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    assert len(d.sent("SET_ATTITUDE_TARGET")) >= 8
    assert d.core.status.engaged
    assert len(d.logs("plan")) == len(d.sent("SET_ATTITUDE_TARGET"))
    for o in d.outputs:
        kinds = [r.kind for r in o.logs]
        if "plan" in kinds:  # the per-cycle record comes after the cycle's immediate ones
            assert all(k in ("plan", "behind", "estimate")
                       for k in kinds[kinds.index("plan"):]), kinds


def test_shadow_mode_decides_and_logs_but_sends_nothing_that_moves_the_vehicle(
        tmp_path) -> None:
    live, shadow = Driver(tmp_path), Driver(tmp_path, shadow=True)
    for d in (live, shadow):
        d.start()
        d.sail()
        d.t_s += 5.0  # the position goes stale: a failsafe that would ask for HOLD
        d.give(heartbeat())
        d.outputs.append(d.core.tick(d.time()))
    assert live.sent("SET_ATTITUDE_TARGET") and live.mode_requests(4)
    assert shadow.core.shadow
    assert shadow.sent("SET_ATTITUDE_TARGET") == [] and shadow.mode_requests(4) == []
    pending = shadow.core.link.pending_commands  # telemetry requests go on, as they should
    assert mavlink.MAV_CMD_DO_SET_MODE not in pending
    assert mavlink.MAV_CMD_COMPONENT_ARM_DISARM not in pending
    # everything else ran the same: the plans, the failsafe, the keep-up counts
    assert len(shadow.logs("plan")) == len(live.logs("plan")) > 0
    assert [f["reason"] for f in shadow.logs("failsafe")] == \
        [f["reason"] for f in live.logs("failsafe")]
    assert shadow.core.keepup.targets_sent == live.core.keepup.targets_sent > 0
    assert shadow.sent("HEARTBEAT")  # the companion still says it is there
    # the HOLD the failsafe would ask for is logged as decided, not sent
    live_holds = [r for r in live.logs("request") if r.get("mode") == "HOLD"]
    shadow_holds = [r for r in shadow.logs("request") if r.get("mode") == "HOLD"]
    assert len(live_holds) == 1 and "sent" not in live_holds[0]
    assert [(r["reason"], r["sent"], r["shadow"]) for r in shadow_holds] == \
        [(live_holds[0]["reason"], False, True)]


def test_an_extra_failsafe_cause_stops_steering_and_asks_for_hold(tmp_path) -> None:
    d = Driver(tmp_path)
    seen: list[CauseContext] = []

    def vessel_closing(ctx: CauseContext) -> str:
        seen.append(ctx)
        return "vessel closing" if ctx.now_s >= 2.0 else ""

    d.core.cause_checks.append(vessel_closing)
    d.start()
    d.sail()
    before = [m for m in d.sent("SET_ATTITUDE_TARGET") if m.time_boot_ms < 2000]
    after = [m for m in d.sent("SET_ATTITUDE_TARGET") if m.time_boot_ms >= 2000]
    assert before and not after
    assert seen and all(math.isfinite(c.estimate.x_m) for c in seen)
    starts = [f for f in d.logs("failsafe") if f["state"] == "start"]
    assert [f["reason"] for f in starts] == ["vessel closing"]
    assert starts[0]["action"] == "hold" and len(d.mode_requests(4)) == 1
    assert not d.core.status.engaged


def test_a_second_contact_source_feeds_the_same_tracker(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail(3)
    lat, lon = d.core.frame.to_geodetic(50.0, 200.0)  # type: ignore[union-attr]
    sample = AisSample(mmsi=235000123, lat_deg=lat, lon_deg=lon, cog_enu_rad=math.pi,
                       speed_mps=2.0, heading_enu_rad=math.pi, turn_rate_radps=None,
                       length_m=20.0, beam_m=6.0, name="NMEA VESSEL", callsign="",
                       nav_status=0, tslc_s=0.0)
    d.outputs.append(d.core.on_contact(sample, d.t_s, d.time(), "NMEA"))
    assert [c.contact_id for c in d.core.sensing.contacts(d.t_s)] == ["235000123"]
    assert [f["mmsi"] for f in d.logs("contact")] == [235000123]
    d.sail(5)
    assert d.core.status.contacts == 1  # the planner saw it


def test_state_changes_come_out_as_operator_intent(tmp_path) -> None:
    d = Driver(tmp_path)
    d.start()
    d.sail()
    d.t_s += 5.0
    d.give(heartbeat())
    d.outputs.append(d.core.tick(d.time()))
    kinds = [i.kind for o in d.outputs for i in o.intents]
    assert kinds[:3] == ["engaged", "failsafe", "disengaged"]
    failsafe = next(i for o in d.outputs for i in o.intents if i.kind == "failsafe")
    assert "stale" in failsafe.text and failsafe.severity == 4


def test_the_mission_can_be_downloaded_again_on_request(tmp_path) -> None:
    d = Driver(tmp_path)
    d.outputs.append(d.core.request_mission(0.0))
    assert d.sent("MISSION_REQUEST_LIST") == []  # no vehicle yet: nothing to ask
    d.start()
    d.outputs.append(d.core.request_mission(1.0))
    d.outputs.append(d.core.request_mission(2.0))
    assert len(d.sent("MISSION_REQUEST_LIST")) == 2
    assert [f["state"] for f in d.logs("mission")] == ["downloading", "downloading"]
    assert d.core.mission is not None and not d.core.mission.done


def test_the_shell_dates_a_second_source_s_contact_on_the_vehicle_clock(tmp_path) -> None:
    from papf_companion.service.app import CompanionService

    cfg_path = tmp_path / "service.yaml"
    cfg_path.write_text(f"origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}\n"
                        "goals: {source: mission}\n"
                        "logs: {tlog: false, events: false}\n")
    svc = CompanionService(load_service_config(cfg_path), wall=lambda: 1000.0)
    svc.on_message(heartbeat())
    svc.on_message(position(12.5, 0.0))
    lat, lon = svc.core.frame.to_geodetic(0.0, 100.0)  # type: ignore[union-attr]
    svc.on_contact(AisSample(mmsi=235000124, lat_deg=lat, lon_deg=lon, cog_enu_rad=0.0,
                             speed_mps=1.0, heading_enu_rad=None, turn_rate_radps=None,
                             length_m=10.0, beam_m=3.0, name="", callsign="", nav_status=0,
                             tslc_s=0.0), "NMEA")
    track = svc.core.sensing.tracker.track(235000124, 12.5)  # type: ignore[union-attr]
    assert track is not None and track.age_s == 0.0
