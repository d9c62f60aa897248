"""The service in lockstep and its keep-up monitor, in process on a fake wall clock.

TIMESYNC requests from the vehicle are answered (last, after whatever the service had to say);
in lockstep their ts1 is the vehicle's time; leaving, the service stops answering at a vehicle
time fixed when it decided to leave, and not while a HOLD it asked for is unconfirmed (in
every clock mode). A target gap near GUID_TIMEOUT is a failsafe cause, and the keep-up figures
are logged at shutdown.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from support.events import Events

from papf_companion.service import connection as connection_module
from papf_companion.service.app import EXIT_LINGER_S, CompanionService
from papf_companion.service.config import load_service_config

LAT0, LON0 = 50.78, -1.2
MAV = mavlink.MAVLink(None, 1, 1)
GUIDED, HOLD = 15, 4


def _msg(m: Any) -> Any:
    m.pack(MAV)  # sets the header (source 1/1) as a received message has it
    return m


def heartbeat(mode: int = GUIDED, armed: bool = True) -> Any:
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
        mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
    return _msg(mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base, mode,
        mavlink.MAV_STATE_ACTIVE, 3))


def position(t_s: float, north_m: float) -> Any:
    lat = int((LAT0 + north_m / 111_200.0) * 1e7)
    return _msg(mavlink.MAVLink_global_position_int_message(
        round(t_s * 1000), lat, int(LON0 * 1e7), 0, 0, 200, 0, 0, 0))


def attitude(t_s: float) -> Any:
    return _msg(mavlink.MAVLink_attitude_message(round(t_s * 1000), 0.0, 0.0, 0.0,
                                                 0.0, 0.0, 0.0))


def param(name: str, value: float) -> Any:
    return _msg(mavlink.MAVLink_param_value_message(
        name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32, 100, 65535))


def timesync(tc1: int, ts1: int) -> Any:
    return _msg(mavlink.MAVLink_timesync_message(tc1, ts1))


class Wall:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


Harness = tuple[CompanionService, list[Any], Wall, Events]


def make_service(tmp_path: Path, extra: str = "",
                 guidance: str = "{engagement: wait}", goal_y_m: float = 500.0) -> Harness:
    cfg_path = tmp_path / "service.yaml"
    cfg_path.write_text(f"""
origin: {{lat_deg: {LAT0}, lon_deg: {LON0}}}
goals: {{waypoints: [{{x_m: 0.0, y_m: {goal_y_m}}}]}}
guidance: {guidance}
logs: {{tlog: false, events: false}}
{extra}""")
    wall = Wall()
    svc = CompanionService(load_service_config(cfg_path), wall=wall)
    sent: list[Any] = []
    svc.send = sent.append  # type: ignore[method-assign]
    svc.transport = SimpleNamespace(send=lambda data: None, peer="test")  # type: ignore[assignment]
    events = Events()
    svc.events = events  # type: ignore[assignment]
    return svc, sent, wall, events


@pytest.fixture
def lockstep(tmp_path: Path) -> Harness:
    return make_service(tmp_path, "clock: {lockstep: true, silence_grace_s: 2.0}\n")


@pytest.fixture
def realtime(tmp_path: Path) -> Harness:
    return make_service(tmp_path)


def answers(sent: list[Any]) -> list[Any]:
    return [m for m in sent if m.get_type() == "TIMESYNC"]


def targets(sent: list[Any]) -> list[Any]:
    return [m for m in sent if m.get_type() == "SET_ATTITUDE_TARGET"]


def hold_requests(sent: list[Any]) -> list[Any]:
    return [m for m in sent if m.get_type() == "COMMAND_LONG" and m.confirmation == 0
            and m.command == mavlink.MAV_CMD_DO_SET_MODE and int(m.param2) == HOLD]


# -- TIMESYNC --------------------------------------------------------------------------------


def test_lockstep_request_is_answered_last_with_ts1_echoed_and_sets_the_clock(
        lockstep: Harness) -> None:
    svc, sent, wall, _ = lockstep
    t_ns = 12_345_000_000
    svc.on_message(timesync(0, t_ns))
    assert sent, "the request was not answered"
    last = sent[-1]
    assert last.get_type() == "TIMESYNC"
    assert last.ts1 == t_ns and last.tc1 != 0
    assert abs(last.tc1 - t_ns) < 1_000_000  # our clock, now the vehicle's time
    assert [m.get_type() for m in sent[:-1]].count("HEARTBEAT") == 1  # the tick's, first
    assert len(answers(sent)) == 1
    assert svc.now_s() == pytest.approx(t_ns / 1e9)
    wall.t += 1.5  # inside the grace the wall clock does not move vehicle time
    assert svc.now_s() == pytest.approx(t_ns / 1e9)


def test_lockstep_answer_follows_the_cycle_the_request_runs(lockstep: Harness) -> None:
    svc, sent, wall, _ = lockstep
    svc.on_message(heartbeat())
    svc.on_message(param("WP_SPEED", 2.0))
    svc.on_message(param("GUID_TIMEOUT", 3.0))
    for i in range(8):
        t = 1.0 + 0.2 * i
        wall.t += 0.001
        svc.on_message(attitude(t))
        svc.on_message(position(t, 0.4 * i))
        svc.on_message(timesync(0, round(t * 1e9)))
    assert targets(sent), "the setup did not steer"
    sent.clear()
    # positions stop: the next request runs the timer's cycle, whose output precedes it
    svc.on_message(timesync(0, round(3.0 * 1e9)))
    assert sent[-1].get_type() == "TIMESYNC" and sent[-1].ts1 == round(3.0 * 1e9)
    assert targets(sent[:-1]), "the cycle the request ran sent no target before the answer"
    assert answers(sent[:-1]) == []
    assert svc.status.cycles >= 9


def test_a_timesync_response_is_not_answered_and_does_not_move_the_clock(
        lockstep: Harness) -> None:
    svc, sent, _, _ = lockstep
    svc.on_message(timesync(5, 77_000_000_000))
    assert sent == []
    assert svc.clock.last_observed_s is None
    assert svc.now_s() == 0.0


def test_leaving_the_service_answers_until_the_linger_is_over(lockstep: Harness) -> None:
    svc, sent, _, events = lockstep
    svc.on_message(timesync(0, 10_000_000_000))
    now = svc.now_s()
    svc.finish(now, "goals done")
    assert svc.done.is_set()
    assert events.of("stopping") and events.of("stopping")[0]["reason"] == "goals done"
    release = now + EXIT_LINGER_S
    for t in (now + 0.5, release - 0.02):
        sent.clear()
        svc.on_message(timesync(0, round(t * 1e9)))
        assert answers(sent) and answers(sent)[-1].ts1 == round(t * 1e9), t
    for t in (release + 0.02, release + 1.0):
        sent.clear()
        svc.on_message(timesync(0, round(t * 1e9)))
        assert answers(sent) == [], t
    # a second finish does not move the release time on
    svc.finish(release + 1.0, "again")
    sent.clear()
    svc.on_message(timesync(0, round((release + 1.5) * 1e9)))
    assert answers(sent) == []


def test_outside_lockstep_requests_are_answered_but_ts1_is_not_time(
        realtime: Harness) -> None:
    svc, sent, wall, _ = realtime
    before = svc.now_s()
    svc.on_message(timesync(0, 500_000_000_000))
    (answer,) = answers(sent)
    assert answer.ts1 == 500_000_000_000
    assert answer.tc1 != 0  # vehicle time 0 still does not read as a request
    assert svc.clock.last_observed_s is None
    assert svc.now_s() == pytest.approx(before)
    svc.on_message(heartbeat())
    svc.on_message(position(30.0, 0.0))  # the vehicle's own stamps are its time
    wall.t += 0.5
    sent.clear()
    svc.on_message(timesync(0, 1))
    (answer,) = answers(sent)
    assert answer.ts1 == 1
    assert abs(answer.tc1 - 30.5e9) < 1e6
    sent.clear()
    svc.on_message(timesync(9, 1))
    assert answers(sent) == []


class FakeTransport:
    """Opens at once; the first read ends the run (sets `stop`) by closing the link."""

    peer = "fake"

    def __init__(self, stop: asyncio.Event) -> None:
        self.stop = stop

    def send(self, data: bytes) -> None:
        pass

    async def recv(self) -> bytes:
        self.stop.set()
        raise connection_module.LinkClosed("peer closed")

    async def close(self) -> None:
        pass


@pytest.mark.parametrize(("extra", "joins"), [("clock: {lockstep: true}\n", True),
                                              ("", False)])
def test_joining_on_connect_only_in_lockstep(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                             extra: str, joins: bool) -> None:
    svc, sent, _, _ = make_service(tmp_path, extra)
    svc.transport = None
    stop = asyncio.Event()

    async def connect(endpoint: Any, stop_event: asyncio.Event, **_: Any) -> Any:
        return FakeTransport(stop)

    monkeypatch.setattr(connection_module, "connect_with_retry", connect)
    asyncio.run(asyncio.wait_for(svc.io_loop(stop), 5.0))
    requests = [m for m in answers(sent) if m.tc1 == 0]
    if joins:
        assert sent and sent[0].get_type() == "TIMESYNC" and sent[0].tc1 == 0
        assert len(requests) == 1
    else:
        assert requests == []


@pytest.mark.parametrize("lockstep_mode", [True, False])
def test_the_timer_ticks_in_lockstep_only_when_the_link_is_silent(
        tmp_path: Path, lockstep_mode: bool) -> None:
    extra = "keepup: {max_target_interval_s: 0.5}\n"
    if lockstep_mode:
        extra += "clock: {lockstep: true, silence_grace_s: 1.0}\n"
    svc, _, wall, _ = make_service(tmp_path, extra, "{engagement: wait, rate_hz: 20}")
    ticks: list[float] = []
    svc.tick = lambda: ticks.append(wall.t)  # type: ignore[method-assign]
    svc.clock.observe(5_000, wall.t)

    async def run_for(seconds: float) -> None:
        stop = asyncio.Event()
        task = asyncio.create_task(svc.timer_loop(stop))
        await asyncio.sleep(seconds)
        stop.set()
        await asyncio.wait_for(task, 1.0)

    asyncio.run(run_for(0.15))  # 0.025 s sleeps: about 6 turns
    if lockstep_mode:
        assert ticks == []
    else:
        assert len(ticks) >= 2
    ticks.clear()
    wall.t += 1.5  # past the grace: the link is silent
    asyncio.run(run_for(0.15))
    assert len(ticks) >= 2


def test_lockstep_shutdown_waits_for_the_release_in_vehicle_time(lockstep: Harness) -> None:
    svc, sent, _, events = lockstep
    svc.on_message(timesync(0, 20_000_000_000))

    async def scenario() -> list[float]:
        task = asyncio.create_task(svc.shutdown())
        answered_at: list[float] = []
        t = 20.0
        for _ in range(60):
            await asyncio.sleep(0.01)
            if task.done():
                break
            t += 0.1
            sent.clear()
            svc.on_message(timesync(0, round(t * 1e9)))
            if answers(sent):
                answered_at.append(t)
        await asyncio.wait_for(task, 1.0)
        return answered_at

    answered_at = asyncio.run(scenario())
    release = 20.0 + EXIT_LINGER_S
    assert answered_at and max(answered_at) < release
    assert max(answered_at) >= release - 0.15
    assert svc.now_s() >= release - 1e-9
    kinds = events.kinds()
    assert kinds[-2:] == ["keepup", "stop"]


# -- keep-up ---------------------------------------------------------------------------------


def start(svc: CompanionService, guid_timeout_s: float = 4.0) -> None:
    svc.on_message(heartbeat())
    svc.on_message(param("WP_SPEED", 2.0))
    svc.on_message(param("GUID_TIMEOUT", guid_timeout_s))


def feed(svc: CompanionService, wall: Wall, t_s: float, north_m: float,
         mode: int = GUIDED) -> None:
    wall.t = 1000.0 + t_s
    svc.on_message(heartbeat(mode))
    svc.on_message(attitude(t_s))
    svc.on_message(position(t_s, north_m))


def steer(svc: CompanionService, wall: Wall, sent: list[Any], n: int = 10) -> float:
    """Steer for n periods; return the vehicle time of the last position."""
    t = 1.0
    for i in range(n):
        t = 1.0 + 0.2 * i
        feed(svc, wall, t, 0.4 * i)
    assert len(targets(sent)) >= n - 2, "the setup did not steer"
    assert svc.status.failsafe_events == []
    return t


def test_a_target_gap_near_guid_timeout_is_a_failsafe(realtime: Harness) -> None:
    svc, sent, wall, events = realtime
    start(svc, guid_timeout_s=4.0)
    t = steer(svc, wall, sent)
    limit = svc.cfg.keepup.failsafe_gap_fraction * 4.0
    n = len(targets(sent))
    feed(svc, wall, t + limit + 0.1, 4.0)
    assert len(targets(sent)) == n  # no target after the gap: hold instead
    (fs,) = svc.status.failsafe_events
    assert "GUID_TIMEOUT" in fs["reason"]
    assert len(hold_requests(sent)) == 1
    assert svc.keepup.failsafe_gaps == 1
    starts = [e for e in events.of("failsafe") if e.get("state") == "start"]
    assert starts and "GUID_TIMEOUT" in starts[0]["reason"]


def test_a_target_gap_below_the_failsafe_limit_is_only_behind(realtime: Harness) -> None:
    svc, sent, wall, events = realtime
    start(svc, guid_timeout_s=4.0)
    t = steer(svc, wall, sent)
    limit = svc.cfg.keepup.failsafe_gap_fraction * 4.0
    gap = limit - 0.1
    assert gap > svc.cfg.keepup.max_target_interval_s
    n = len(targets(sent))
    feed(svc, wall, t + gap, 4.0)
    assert len(targets(sent)) == n + 1
    assert svc.status.failsafe_events == []
    behind = [e for e in events.of("behind") if e["what"] == "target_interval"]
    assert len(behind) == 1
    assert behind[0]["value_s"] == pytest.approx(gap, abs=0.01)
    assert behind[0]["limit_s"] == svc.cfg.keepup.max_target_interval_s


def test_a_break_in_steering_is_no_gap(realtime: Harness) -> None:
    svc, sent, wall, events = realtime
    start(svc, guid_timeout_s=4.0)
    t = steer(svc, wall, sent)
    for i in range(1, 16):  # 3 s in MANUAL: the operator drives, we send nothing
        feed(svc, wall, t + 0.2 * i, 4.0, mode=0)
    t += 3.0
    n = len(targets(sent))
    for i in range(1, 6):  # back in GUIDED: steering again, no gap across the break
        feed(svc, wall, t + 0.2 * i, 4.0)
    assert len(targets(sent)) > n
    assert [e for e in svc.status.failsafe_events if "GUID_TIMEOUT" in e["reason"]] == []
    assert [e for e in events.of("behind") if e["what"] == "target_interval"] == []


def test_a_backlogged_position_is_behind_on_telemetry_age(realtime: Harness) -> None:
    svc, sent, wall, events = realtime
    start(svc)
    t = steer(svc, wall, sent)
    # the machine stalled: 0.8 s of wall (and so of vehicle clock) pass before the next
    # position, stamped only one period after the last, is read
    wall.t = 1000.0 + t + 0.8
    svc.on_message(position(t + 0.2, 0.4 * 10))
    behind = [e for e in events.of("behind") if e["what"] == "telemetry_age"]
    assert len(behind) == 1
    assert behind[0]["value_s"] == pytest.approx(0.6, abs=0.01)
    assert behind[0]["limit_s"] == svc.cfg.keepup.max_telemetry_age_s
    assert svc.keepup.late_cycles == 1


def test_shutdown_logs_the_keepup_summary_before_stop(realtime: Harness) -> None:
    svc, sent, wall, events = realtime
    start(svc)
    t = steer(svc, wall, sent)
    feed(svc, wall, t + 0.2, 4.0, mode=HOLD)  # the operator took over: nothing to wait for
    asyncio.run(asyncio.wait_for(svc.shutdown(), 5.0))
    kinds = events.kinds()
    assert kinds[-2:] == ["keepup", "stop"]
    summary = events.of("keepup")[0]
    assert summary["cycles"] == svc.status.cycles
    assert summary["targets_sent"] == len(targets(sent))
    for key, value in svc.keepup.summary().items():
        assert summary[key] == value
    assert summary["target_interval_s"]["n"] == len(targets(sent)) - 1


# -- the HOLD at the last goal outlives the service's exit -----------------------------------
GOAL_Y_M = 10.0  # reached (5 m acceptance) at about 5 m north


def ack(command: int, result: int = mavlink.MAV_RESULT_ACCEPTED) -> Any:
    return _msg(mavlink.MAVLink_command_ack_message(command, result, 0, 0, 1, 191))


def hold_sends(sent: list[Any]) -> list[Any]:
    """Every send of DO_SET_MODE HOLD, resends (confirmation > 0) included."""
    return [m for m in sent if m.get_type() == "COMMAND_LONG"
            and m.command == mavlink.MAV_CMD_DO_SET_MODE and int(m.param2) == HOLD]


def virtual_sleep(monkeypatch: pytest.MonkeyPatch, wall: Wall,
                  at: Callable[[float], None]) -> None:
    """asyncio.sleep that moves the fake wall clock by its delay (then calls `at` with the
    new wall time) instead of waiting: the wait is judged on time the test controls."""
    real_sleep = asyncio.sleep

    async def sleep(delay: float, result: Any = None) -> Any:
        wall.t += delay
        at(wall.t)
        await real_sleep(0)
        return result

    monkeypatch.setattr(asyncio, "sleep", sleep)


def reach_the_goal(svc: CompanionService, wall: Wall, sent: list[Any]) -> None:
    """Steer north in wall-clock mode until the (only) goal is reached and the service,
    run with --exit-when-done, decides to leave."""
    svc.exit_when_done = True
    start(svc)
    for i in range(40):
        feed(svc, wall, 1.0 + 0.2 * i, 0.4 * i)
        if svc.done.is_set():
            break
    assert svc.done.is_set() and svc.status.finished, "the setup did not reach the goal"
    assert len(hold_requests(sent)) == 1


def test_exit_when_done_waits_for_the_hold_ack_and_heartbeat_in_wall_clock_mode(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    svc, sent, wall, events = make_service(tmp_path, goal_y_m=GOAL_Y_M)
    reach_the_goal(svc, wall, sent)
    assert events.of("stopping")[0]["reason"] == "goals done"
    wall0 = wall.t  # time_scale 1: wall seconds are vehicle seconds
    seen: dict[str, Any] = {}

    def vehicle(wall_s: float) -> None:
        """Nothing comes back for 1.3 s; then the ack; the HOLD heartbeat 0.3 s later."""
        elapsed = wall_s - wall0
        if elapsed >= 1.3 and "acked" not in seen:
            seen["acked"] = elapsed
            seen["sends_before_ack"] = len(hold_sends(sent))
            svc.on_message(ack(mavlink.MAV_CMD_DO_SET_MODE))
        if elapsed >= 1.6 and "hold" not in seen:
            seen["hold"] = elapsed
            svc.on_message(heartbeat(HOLD))

    virtual_sleep(monkeypatch, wall, vehicle)
    asyncio.run(asyncio.wait_for(svc.shutdown(), 5.0))
    left_s = wall.t - wall0
    assert seen.get("sends_before_ack") == 2, seen  # re-sent once while unacknowledged
    assert seen["hold"] <= left_s <= seen["hold"] + 0.1, (left_s, seen)
    assert events.kinds()[-2:] == ["keepup", "stop"]


def test_exit_wait_for_an_unanswered_hold_is_bounded_in_vehicle_time(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The vehicle goes on reporting (in GUIDED) but never answers the HOLD: the wait ends
    when the command's resend policy is spent, on the vehicle's time."""
    svc, sent, wall, _ = make_service(tmp_path, goal_y_m=GOAL_Y_M)
    reach_the_goal(svc, wall, sent)
    hold_s = svc.now_s()
    wall0 = wall.t

    def vehicle(wall_s: float) -> None:
        svc.on_message(heartbeat())
        svc.on_message(attitude(hold_s + (wall_s - wall0)))

    virtual_sleep(monkeypatch, wall, vehicle)
    asyncio.run(asyncio.wait_for(svc.shutdown(), 5.0))
    c = svc.cfg.connection
    assert svc.now_s() == pytest.approx(hold_s + c.command_timeout_s * (c.command_retries + 1),
                                        abs=0.05)
    assert len(hold_sends(sent)) == c.command_retries + 1  # the first send and each retry


def test_exit_waits_out_a_vehicle_that_stalls_after_acking_the_hold(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The vehicle acknowledges the HOLD and then says nothing for longer than the HOLD is
    awaited (a busy simulator, a radio fade) before its HOLD heartbeat. The wait is judged on
    what the vehicle said, not on the clock run on from it, so the service stays for that
    heartbeat instead of leaving a boat whose mode it has not seen change."""
    svc, sent, wall, _ = make_service(tmp_path, goal_y_m=GOAL_Y_M)
    reach_the_goal(svc, wall, sent)
    c = svc.cfg.connection
    awaited_s = c.command_timeout_s * (c.command_retries + 1)
    wall0 = wall.t  # time_scale 1
    seen: dict[str, float] = {}

    def vehicle(wall_s: float) -> None:
        elapsed = wall_s - wall0
        if elapsed >= 0.1 and "acked" not in seen:
            seen["acked"] = elapsed
            svc.on_message(ack(mavlink.MAV_CMD_DO_SET_MODE))
        if elapsed >= awaited_s + 1.0 and "hold" not in seen:
            seen["hold"] = elapsed
            svc.on_message(heartbeat(HOLD))

    virtual_sleep(monkeypatch, wall, vehicle)
    asyncio.run(asyncio.wait_for(svc.shutdown(), 5.0))
    assert "hold" in seen, f"left after {wall.t - wall0:.2f} s, before the HOLD heartbeat"
    assert wall.t - wall0 <= seen["hold"] + 0.1


def test_exit_wait_on_a_silent_vehicle_ends_at_the_wall_cap(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Nothing at all comes back (a dead link): the wait ends at the wall cap, the HOLD's
    resend policy plus one link timeout."""
    svc, sent, wall, _ = make_service(tmp_path, goal_y_m=GOAL_Y_M)
    reach_the_goal(svc, wall, sent)
    wall0 = wall.t
    virtual_sleep(monkeypatch, wall, lambda _wall_s: None)
    asyncio.run(asyncio.wait_for(svc.shutdown(), 5.0))
    c = svc.cfg.connection
    assert wall.t - wall0 == pytest.approx(
        c.command_timeout_s * (c.command_retries + 1) + c.link_timeout_s, abs=0.05)


def steer_lockstep(svc: CompanionService, wall: Wall, sent: list[Any]) -> float:
    """Lockstep frames (position, then the TIMESYNC request) until the goal is reached."""
    svc.on_message(heartbeat())
    svc.on_message(param("WP_SPEED", 2.0))
    t = 1.0
    for i in range(40):
        t = round(1.0 + 0.2 * i, 3)
        wall.t += 0.001
        svc.on_message(heartbeat())
        svc.on_message(attitude(t))
        svc.on_message(position(t, 0.4 * i))
        svc.on_message(timesync(0, round(t * 1e9)))
        if svc.done.is_set():
            return t
    raise AssertionError("the setup did not reach the goal")


def test_lockstep_exit_answers_past_the_linger_until_the_hold_is_confirmed(
        tmp_path: Path) -> None:
    svc, sent, wall, _ = make_service(
        tmp_path, "clock: {lockstep: true, silence_grace_s: 2.0}\n", goal_y_m=GOAL_Y_M)
    svc.exit_when_done = True
    t_done = steer_lockstep(svc, wall, sent)
    assert len(hold_requests(sent)) == 1
    release = t_done + EXIT_LINGER_S
    answered: list[float] = []
    resends = 0
    t = t_done
    while t < release + 0.6:  # the simulator's frames: no ack yet, still GUIDED
        t = round(t + 0.1, 3)
        sent.clear()
        svc.on_message(heartbeat())
        svc.on_message(timesync(0, round(t * 1e9)))
        resends += len([m for m in hold_sends(sent) if m.confirmation > 0])
        if answers(sent):
            answered.append(t)
    assert answered and max(answered) > release, "left with the HOLD unacknowledged"
    assert resends == 2  # at 1 s and 2 s (connection.command_timeout_s) without an ack
    svc.on_message(ack(mavlink.MAV_CMD_DO_SET_MODE))
    svc.on_message(heartbeat(HOLD))
    sent.clear()
    svc.on_message(timesync(0, round((t + 0.1) * 1e9)))
    assert answers(sent) == [], "stayed after the HOLD was confirmed"
