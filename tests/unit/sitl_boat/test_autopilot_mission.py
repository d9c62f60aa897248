"""Mission upload/download/clear/set-current and AUTO driving the waypoints."""

from __future__ import annotations

import pytest

from sitl_boat.autopilot import Mode


def _upload(h, points_m: list[tuple[float, float]], extra: list | None = None) -> list:
    """Drive the upload the way a ground station does: answer each MISSION_REQUEST."""
    frame = h.scenario.frame
    items = [h.gcs.mission_item_int_encode(1, 1, 0, 0, 16, 0, 1, 0, 0, 0, 0,
                                           round(frame.lat0_deg * 1e7),
                                           round(frame.lon0_deg * 1e7), 0)]
    for x, y in points_m:
        lat, lon = frame.lat_lon(x, y)
        items.append(h.gcs.mission_item_int_encode(1, 1, len(items), 6, 16, 0, 1, 0, 0, 0, 0,
                                                   round(lat * 1e7), round(lon * 1e7), 0))
    for item in extra or []:
        item.seq = len(items)
        items.append(item)
    h.clear()
    h.send(h.gcs.mission_count_encode(1, 1, len(items), 0))
    for _ in range(len(items)):
        req = h.msgs("MISSION_REQUEST")[-1]
        assert req.target_system == 255
        h.clear()
        h.send(items[req.seq])
    return h.msgs("MISSION_ACK")


def test_upload_then_download_with_request_int(harness) -> None:
    h = harness.boot()
    acks = _upload(h, [(0, 50), (50, 50)])
    assert [a.type for a in acks] == [0]
    h.clear()
    h.send(h.gcs.mission_request_list_encode(1, 1, 0))
    count = h.msgs("MISSION_COUNT")[0].count
    assert count == 3
    for seq in range(count):
        h.send(h.gcs.mission_request_int_encode(1, 1, seq, 0))
    items = h.msgs("MISSION_ITEM_INT")
    assert [i.seq for i in items] == [0, 1, 2]
    assert items[0].x == round(h.ap.home.lat_deg * 1e7)  # seq 0 is the current home
    lat, lon = h.scenario.frame.lat_lon(50, 50)
    assert (items[2].x, items[2].y) == (round(lat * 1e7), round(lon * 1e7))
    h.send(h.gcs.mission_request_encode(1, 1, 2, 0))  # legacy request -> float MISSION_ITEM
    legacy = h.msgs("MISSION_ITEM")[-1]
    assert legacy.x == pytest.approx(lat, abs=1e-6)
    h.send(h.gcs.mission_request_int_encode(1, 1, 9, 0))
    assert h.msgs("MISSION_ACK")[-1].type == 13  # INVALID_SEQUENCE


def test_out_of_sequence_item_and_clear_all(harness) -> None:
    h = harness.boot()
    h.send(h.gcs.mission_count_encode(1, 1, 2, 0))
    h.send(h.gcs.mission_item_int_encode(1, 1, 1, 0, 16, 0, 1, 0, 0, 0, 0, 0, 0, 0))
    assert h.msgs("MISSION_ACK")[-1].type == 13
    h.run(9.0)  # stalled upload is cancelled after 8 s
    assert h.msgs("MISSION_ACK")[-1].type == 15
    _upload(h, [(0, 30)])
    assert h.ap.mission.count == 2
    h.send(h.gcs.mission_clear_all_encode(1, 1, 0))
    assert h.msgs("MISSION_ACK")[-1].type == 0
    assert h.ap.mission.count == 1


def test_fence_and_rally_lists_are_empty(harness) -> None:
    h = harness.boot()
    h.send(h.gcs.mission_request_list_encode(1, 1, 1))
    assert h.msgs("MISSION_COUNT")[-1].count == 0
    h.send(h.gcs.mission_count_encode(1, 1, 3, 2))
    assert h.msgs("MISSION_ACK")[-1].type == 3


def test_auto_drives_the_mission_and_stays_in_auto_at_the_end(make_harness) -> None:
    h = make_harness(params={"MIS_DONE_BEHAVE": 0}).boot()
    _upload(h, [(0, 30), (30, 30)])
    assert h.arm() == 0
    assert h.set_mode(Mode.AUTO) == 0
    h.run_until(lambda: "Mission Complete" in h.texts(), 200.0)
    reached = [m.seq for m in h.msgs("MISSION_ITEM_REACHED")]
    assert reached == [1, 2]
    assert "Reached waypoint #1" in h.texts() and "Reached waypoint #2" in h.texts()
    assert 2 in [m.seq for m in h.msgs("MISSION_CURRENT")]
    # ModeAuto::exit_mission with MIS_DONE_BEHAVE 0 stops *within* AUTO
    assert h.ap.mode == Mode.AUTO and h.ap.nav.submode == "stop"
    h.clear()
    h.run(1.1)
    assert h.msgs("HEARTBEAT")[-1].custom_mode == 10
    assert h.msgs("MISSION_CURRENT")[-1].mission_state == 5  # COMPLETE
    s = h.world.state
    assert abs(s.x_east_m - 30) < 5 and abs(s.y_north_m - 30) < 5


def test_auto_disarmed_before_the_origin_waits_for_it_then_runs(make_harness) -> None:
    """Disarmed, AUTO needs only a mission (ModeAuto::_enter); ModeAuto::update starts the
    mission once the EKF has an origin, loitering (a boat) or stopped until then."""
    h = make_harness(ekf_settle_s=5.0).past_init()
    assert h.set_mode(Mode.AUTO) == 4
    assert h.texts()[-2:] == ["No Mission. Can't set AUTO.", "Flight mode change failed"]
    _upload(h, [(0, 30)])
    assert h.set_mode(Mode.AUTO) == 0
    assert h.ap.est.origin is None and h.ap.nav.submode == "stop"  # no location yet either
    h.run_until(lambda: h.ap.est.have_fix, 5.0)
    h.run(0.5)
    assert h.ap.auto_waiting and h.ap.nav.submode == "stop"  # a fix is not an origin
    h.run_until(lambda: h.ap.est.origin is not None, 10.0)
    h.run(0.1)
    assert h.ap.nav.submode == "wp" and h.ap.mission.current_seq == 1
    assert h.arm() == 0
    h.run_until(lambda: 1 in [m.seq for m in h.msgs("MISSION_ITEM_REACHED")], 120.0)


def test_initial_mode_guided_starts_at_boot_but_loiter_falls_back(make_harness) -> None:
    """Rover::init_ardupilot sets INITIAL_MODE disarmed: GUIDED starts (stopped, no location
    yet); LOITER cannot start without a location ("Flight mode change failed", MANUAL)."""
    h = make_harness(params={"INITIAL_MODE": 15}).past_init()
    assert h.ap.mode == Mode.GUIDED and h.ap.nav.submode == "stop"
    h2 = make_harness(params={"INITIAL_MODE": 5}).past_init()
    assert h2.ap.mode == Mode.MANUAL
    assert "Flight mode change failed" in h2.texts()


@pytest.mark.parametrize(("behave", "mode", "submode"), [
    (1, Mode.AUTO, "loiter"), (2, Mode.ACRO, "stop"), (3, Mode.MANUAL, "stop")])
def test_mis_done_behave(make_harness, behave: int, mode: Mode, submode: str) -> None:
    h = make_harness(params={"MIS_DONE_BEHAVE": behave}).boot()
    _upload(h, [(0, 20)])
    assert h.arm() == 0 and h.set_mode(Mode.AUTO) == 0
    h.run_until(lambda: "Mission Complete" in h.texts(), 100.0)
    assert (h.ap.mode, h.ap.nav.submode) == (mode, submode)


def test_boat_default_mis_done_behave_is_loiter(harness) -> None:
    assert harness.ap.params.get("MIS_DONE_BEHAVE") == 1


def test_rtl_item_reports_reached_without_waypoint_text(harness) -> None:
    h = harness.boot()
    rtl = h.gcs.mission_item_int_encode(1, 1, 0, 0, 20, 0, 1, 0, 0, 0, 0, 0, 0, 0)
    _upload(h, [(0, 20)], extra=[rtl])
    assert h.arm() == 0 and h.set_mode(Mode.AUTO) == 0
    h.run_until(lambda: "Mission Complete" in h.texts(), 150.0)
    assert [m.seq for m in h.msgs("MISSION_ITEM_REACHED")] == [1, 2]
    waypoint_texts = [t for t in h.texts() if t.startswith("Reached waypoint")]
    assert waypoint_texts == ["Reached waypoint #1"]  # none for the RTL item (seq 2)


def test_waypoint_hold_text_and_reached_after_the_hold(harness) -> None:
    h = harness.boot()
    frame = h.scenario.frame
    lat, lon = frame.lat_lon(0, 15)
    held = h.gcs.mission_item_int_encode(1, 1, 0, 6, 16, 0, 1, 4, 0, 0, 0, round(lat * 1e7),
                                         round(lon * 1e7), 0)
    _upload(h, [], extra=[held])
    assert h.arm() == 0 and h.set_mode(Mode.AUTO) == 0
    h.run_until(lambda: "Reached waypoint #1. Loiter for 4 seconds" in h.texts(), 100.0)
    assert not h.msgs("MISSION_ITEM_REACHED")
    h.run(3.0)
    assert not h.msgs("MISSION_ITEM_REACHED")
    h.run(1.5)
    assert [m.seq for m in h.msgs("MISSION_ITEM_REACHED")] == [1]
    assert "Mission Complete" in h.texts()


def test_mission_set_current_replies_mission_current(harness) -> None:
    h = harness.boot()
    _upload(h, [(0, 30), (30, 30)])
    h.clear()
    h.send(h.gcs.mission_set_current_encode(1, 1, 2))
    assert h.msgs("MISSION_CURRENT")[-1].seq == 2
    assert h.ap.mission.current_seq == 2
