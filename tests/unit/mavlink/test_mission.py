"""Mission download against sitl_boat's mission protocol, over bytes, with loss."""

from __future__ import annotations

import math
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink.codec import MavCodec
from papf_companion.mavlink.mission import MissionDownload, MissionItem, waypoints

POINTS_M = [(0.0, 40.0), (40.0, 40.0), (40.0, 0.0)]


def _upload(peer: Any, gcs: Any, points_m: list[tuple[float, float]]) -> list[Any]:
    """A ground station uploads home + waypoints + a DO_CHANGE_SPEED, answering each
    MISSION_REQUEST the vehicle sends; returns the uploaded items."""
    frame = peer.scenario.frame
    items = [gcs.mission_item_int_encode(1, 1, 0, 0, 16, 0, 1, 0, 0, 0, 0,
                                         round(frame.lat0_deg * 1e7),
                                         round(frame.lon0_deg * 1e7), 0)]
    for x, y in points_m:
        lat, lon = frame.lat_lon(x, y)
        items.append(gcs.mission_item_int_encode(1, 1, len(items), 6, 16, 0, 1, 2.0, 0, 0, 0,
                                                 round(lat * 1e7), round(lon * 1e7), 0))
    items.insert(2, gcs.mission_item_int_encode(1, 1, 2, 2, 178, 0, 1, 0, 1.5, -1, 0, 0, 0, 0))
    for seq, item in enumerate(items):
        item.seq = seq
    peer.ap.receive(1, gcs.mission_count_encode(1, 1, len(items), 0), peer.now_s)
    for _ in items:
        (request,) = [o.msg for o in peer.ap.take_outgoing()
                      if o.msg.get_type() == "MISSION_REQUEST"]
        peer.ap.receive(1, items[request.seq], peer.now_s)
    acks = [o.msg for o in peer.ap.take_outgoing() if o.msg.get_type() == "MISSION_ACK"]
    assert [a.type for a in acks] == [0]
    return items


def _download(driver: Any, run_s: float = 20.0, **options: Any) -> MissionDownload:
    download = MissionDownload(1, 1, **options)
    driver.hooks.append(download.on_message)
    driver.peer.send(download.start(driver.peer.now_s))

    def tick_and_check() -> bool:
        driver.peer.send(download.tick(driver.peer.now_s))
        return download.done or download.failed

    driver.run_until(tick_and_check, run_s)
    return download


def test_download_returns_the_uploaded_mission_in_degrees(driver: Any, gcs: Any) -> None:
    s = driver.boot()
    uploaded = _upload(s.peer, gcs, POINTS_M)
    download = _download(s)
    assert download.done and not download.failed
    assert [i.seq for i in download.items] == list(range(len(uploaded)))
    for got, sent in zip(download.items[1:], uploaded[1:], strict=True):
        assert (got.command, got.frame) == (sent.command, sent.frame)
        if sent.frame == 6:
            assert got.lat_deg == pytest.approx(sent.x * 1e-7, abs=1e-9)
            assert got.lon_deg == pytest.approx(sent.y * 1e-7, abs=1e-9)
            assert got.param1 == 2.0 and got.autocontinue
    speed = download.items[2]
    assert (speed.command, speed.param2) == (178, 1.5)
    assert math.isnan(speed.lat_deg)  # a DO_ command has no position
    home = s.peer.ap.home
    assert download.items[0].lat_deg == pytest.approx(home.lat_deg, abs=1e-7)
    ack = [m for m in s.peer.sent if m.get_type() == "MISSION_ACK"]
    assert [(a.type, a.target_system) for a in ack] == [(0, 1)]
    requests = [m for m in s.peer.sent if m.get_type() == "MISSION_REQUEST_INT"]
    assert [r.seq for r in requests] == list(range(len(uploaded)))


def test_waypoints_skip_home_and_non_waypoints(driver: Any, gcs: Any) -> None:
    s = driver.boot()
    _upload(s.peer, gcs, POINTS_M)
    wps = waypoints(_download(s).items)
    frame = s.peer.scenario.frame
    assert [w.seq for w in wps] == [1, 3, 4]
    for wp, (x, y) in zip(wps, POINTS_M, strict=True):
        lat, lon = frame.lat_lon(x, y)
        assert (wp.lat_deg, wp.lon_deg) == (pytest.approx(lat, abs=1e-7),
                                            pytest.approx(lon, abs=1e-7))


def test_lost_request_and_lost_item_are_retried(driver: Any, gcs: Any) -> None:
    s = driver.boot()
    uploaded = _upload(s.peer, gcs, POINTS_M)
    lost: list[str] = []

    def lose_once(kind: str, seq: int) -> Any:
        def drop(msg: Any) -> bool:
            if msg.get_type() == kind and msg.seq == seq and kind not in lost:
                lost.append(kind)
                return True
            return False
        return drop

    s.peer.drop_up = lose_once("MISSION_REQUEST_INT", 1)
    s.peer.drop_down = lose_once("MISSION_ITEM_INT", 3)
    download = _download(s, timeout_s=1.0)
    assert download.done and len(download.items) == len(uploaded)
    assert lost == ["MISSION_REQUEST_INT", "MISSION_ITEM_INT"]
    seqs = [m.seq for m in s.peer.sent if m.get_type() == "MISSION_REQUEST_INT"]
    assert seqs.count(1) == 2 and seqs.count(3) == 2


def test_home_only_mission_has_no_waypoints(driver: Any) -> None:
    s = driver.boot()
    download = _download(s)
    assert download.done and [i.seq for i in download.items] == [0]
    assert waypoints(download.items) == []


def test_no_answer_fails_with_a_reason() -> None:
    download = MissionDownload(1, 1, timeout_s=1.0, retries=2)
    sent = len(download.start(0.0))
    for t in range(1, 5):
        sent += len(download.tick(float(t)))
    assert sent == 3
    assert download.failed and not download.done
    assert download.error == "no MISSION_COUNT after 3 requests 1 s apart"
    assert download.tick(10.0) == []


def _arrive(msg: Any, system: int = 1, component: int = 1) -> Any:
    (decoded,) = MavCodec().feed(msg.pack(mavlink.MAVLink(None, system, component)))
    return decoded


def test_vehicle_error_ack_fails_the_download() -> None:
    download = MissionDownload(1, 1)
    download.start(0.0)
    download.on_message(_arrive(mavlink.MAVLink_mission_count_message(1, 191, 3, 0)), 0.1)
    ack = _arrive(mavlink.MAVLink_mission_ack_message(1, 191, 13, 0))
    assert download.on_message(ack, 0.2) == []
    assert download.failed and "MAV_MISSION_INVALID_SEQUENCE" in download.error


def test_others_messages_and_duplicates_are_ignored_legacy_items_converted() -> None:
    download = MissionDownload(1, 1)
    download.start(0.0)
    count = mavlink.MAVLink_mission_count_message(1, 191, 2, 0)
    assert download.on_message(_arrive(count, component=2), 0.1) == []  # not the autopilot
    assert download.on_message(_arrive(mavlink.MAVLink_mission_count_message(255, 190, 2, 0)),
                               0.1) == []  # a ground station's download
    (req0,) = download.on_message(_arrive(count), 0.1)
    assert download.on_message(_arrive(count), 0.15) == []  # answer to a repeated list
    legacy = mavlink.MAVLink_mission_item_message(1, 191, 0, 0, 16, 0, 1, 0, 0, 0, 0,
                                                  50.5, -1.25, 3.0, 0)
    (req1,) = download.on_message(_arrive(legacy), 0.2)
    assert (req0.seq, req1.seq) == (0, 1)
    assert download.on_message(_arrive(legacy), 0.25) == []  # duplicate of item 0
    item = mavlink.MAVLink_mission_item_int_message(1, 191, 1, 6, 16, 0, 1, 0, 0, 0, 0,
                                                    505_000_001, -12_500_000, 0.0, 0)
    (ack,) = download.on_message(_arrive(item), 0.3)
    assert ack.get_type() == "MISSION_ACK" and download.done
    assert download.items[0] == MissionItem(0, 0, 16, pytest.approx(50.5), pytest.approx(-1.25),
                                            3.0, 0.0, 0.0, 0.0, 0.0, True)
    assert download.items[1].lat_deg == pytest.approx(50.5000001, abs=1e-9)


def test_waypoints_drop_zero_positions_and_local_frames() -> None:
    def item(seq: int, command: int, lat: float, lon: float) -> MissionItem:
        return MissionItem(seq, 6, command, lat, lon, 0.0, 0, 0, 0, 0, True)

    items = [item(0, 16, 50.0, -1.0), item(1, 16, 50.1, -1.1), item(2, 16, 0.0, 0.0),
             item(3, 16, math.nan, math.nan), item(4, 20, 0.0, 0.0), item(5, 16, 50.2, -1.2)]
    assert [w.seq for w in waypoints(items)] == [1, 5]


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="timeout_s must be"):
        MissionDownload(1, 1, timeout_s=0.0)
