"""The parameter protocol: PARAM_REQUEST_LIST / READ / SET / VALUE, float32, types, indices."""

from __future__ import annotations

import struct

import pytest

from sitl_boat.autopilot import Autopilot, ParamError
from sitl_boat.scenario import default_scenario


def _values(h) -> dict[str, object]:
    return {m.param_id: m for m in h.msgs("PARAM_VALUE")}


def test_request_list_sends_every_parameter_with_index_count_and_type(harness) -> None:
    h = harness
    h.send(h.gcs.param_request_list_encode(1, 1))
    values = h.msgs("PARAM_VALUE")
    count = len(h.ap.params)
    assert len(values) == count
    assert sorted(m.param_index for m in values) == list(range(count))
    assert {m.param_count for m in values} == {count}
    by_name = _values(h)
    for name in ("WP_SPEED", "FRAME_CLASS", "LOIT_RADIUS", "SR0_ADSB", "SR3_POSITION",
                 "WP_RADIUS"):
        assert name in by_name, name
    assert by_name["FRAME_CLASS"].param_value == 2 and by_name["FRAME_CLASS"].param_type == 2
    assert by_name["WP_SPEED"].param_type == 9
    assert by_name["WP_SPEED"].param_value == pytest.approx(2.0)  # the firmware's default
    assert by_name["SR0_EXTRA1"].param_type == 4 and by_name["SR0_ADSB"].param_value == 0
    assert "GUID_TIMEOUT" not in by_name  # Copter's; Rover's guided timeout is fixed at 3 s


def test_a_rover_has_no_guid_timeout_so_a_read_of_it_gets_no_answer(harness) -> None:
    """GCS_MAVLINK::param_io_timer drops a read of a name AP_Param::find does not know: no
    PARAM_VALUE, as the real ArduRover left GUID_TIMEOUT unanswered."""
    h = harness
    h.send(h.gcs.param_request_read_encode(1, 1, b"GUID_TIMEOUT", -1))
    h.send(h.gcs.param_set_encode(1, 1, b"GUID_TIMEOUT", 5.0, 9))
    h.run(0.5)
    assert h.msgs("PARAM_VALUE") == []
    assert "GUID_TIMEOUT" not in h.ap.params


def test_read_by_name_and_index(harness) -> None:
    h = harness
    h.send(h.gcs.param_request_read_encode(1, 1, b"WP_SPEED", -1))
    h.send(h.gcs.param_request_read_encode(1, 1, b"", h.ap.params.index("LOIT_RADIUS")))
    h.send(h.gcs.param_request_read_encode(1, 1, b"NO_SUCH_PARAM", -1))
    assert [m.param_id for m in h.msgs("PARAM_VALUE")] == ["WP_SPEED", "LOIT_RADIUS"]


def test_set_stores_float32_and_echoes_to_all_links(harness) -> None:
    h = harness
    h.ap.add_link(2)
    h.send(h.gcs.param_set_encode(1, 1, b"WP_SPEED", 1.1, 9))
    reply = h.msgs("PARAM_VALUE")[-1]
    expected = struct.unpack("<f", struct.pack("<f", 1.1))[0]
    assert reply.param_value == pytest.approx(expected, abs=0)
    assert h.ap.params.get("WP_SPEED") == expected
    assert [link for link, m in h.out if m.get_type() == "PARAM_VALUE"] == [None]


def test_integer_params_convert_like_ap_param_set_float_and_clamp(harness) -> None:
    """AP_Param::set_float adds 0.01 (-0.01 below zero) and truncates toward zero."""
    h = harness
    h.send(h.gcs.param_set_encode(1, 1, b"SR0_POSITION", 4.6, 4))
    assert h.ap.params.get("SR0_POSITION") == 4.0
    h.send(h.gcs.param_set_encode(1, 1, b"SR0_POSITION", 4.995, 4))
    assert h.ap.params.get("SR0_POSITION") == 5.0
    h.send(h.gcs.param_set_encode(1, 1, b"INITIAL_MODE", -2.7, 2))
    assert h.ap.params.get("INITIAL_MODE") == -2.0
    h.send(h.gcs.param_set_encode(1, 1, b"SR0_POSITION", 900, 4))
    assert h.ap.params.get("SR0_POSITION") == 50.0


def test_read_only_and_unknown_and_nan(harness) -> None:
    h = harness
    h.send(h.gcs.param_set_encode(1, 1, b"FRAME_CLASS", 1, 2))
    assert h.ap.params.get("FRAME_CLASS") == 2
    assert h.msgs("PARAM_VALUE")[-1].param_value == 2
    assert "Param write denied (FRAME_CLASS)" in h.texts()
    h.clear()
    h.send(h.gcs.param_set_encode(1, 1, b"BOGUS", 1, 9))
    h.send(h.gcs.param_set_encode(1, 1, b"WP_SPEED", float("nan"), 9))
    assert h.out == []


def test_stream_rate_param_changes_the_stream(harness) -> None:
    h = harness.past_init()
    h.send(h.gcs.param_set_encode(1, 1, b"SR0_POSITION", 5, 4))
    h.clear()
    h.run(2.0)
    assert 9 <= len(h.msgs("GLOBAL_POSITION_INT")) <= 11


def test_scenario_overrides_are_validated_by_name() -> None:
    frame = default_scenario().frame
    ap = Autopilot(frame, param_overrides={"WP_SPEED": 5.0, "WP_RADIUS": 3.0})
    assert ap.params.get("WP_SPEED") == 5.0 and ap.params.get("WP_RADIUS") == 3.0
    with pytest.raises(ParamError, match="unknown parameter 'WP_SPEEED'"):
        Autopilot(frame, param_overrides={"WP_SPEEED": 5.0}, params_source="x.yaml: params")
    with pytest.raises(ParamError, match="WP_RADIUS"):
        Autopilot(frame, param_overrides={"WP_RADIUS": -1.0})
    with pytest.raises(ParamError, match="unknown parameter 'GUID_TIMEOUT'"):
        Autopilot(frame, param_overrides={"GUID_TIMEOUT": 3.0})


def test_wp_speed_from_the_scenario_is_the_sitl_defaults_5_and_scales_thrust(
        make_harness) -> None:
    """ArduPilot's SITL parameter files give a boat WP_SPEED 5 (the firmware says 2): a
    scenario's `params: {WP_SPEED: 5.0}` reproduces them, and thrust 0.5 asks for 2.5 m/s."""
    h = make_harness(params={"WP_SPEED": 5.0}).ready_guided()
    h.send(h.gcs.param_request_read_encode(1, 1, b"WP_SPEED", -1))
    assert h.msgs("PARAM_VALUE")[-1].param_value == 5.0
    h.send(h.gcs.set_attitude_target_encode(0, 1, 1, 39, [1, 0, 0, 0], 0, 0, 0, 0.5))
    assert h.ap.nav.speed_mps == pytest.approx(2.5)


def test_param_value_index_is_65535_for_reads_by_name_and_sets(harness) -> None:
    """GCS_Param.cpp echoes the request's index: a read by name (-1) and every PARAM_SET
    reply carry 65535, as the real ArduRover log shows; a read by index carries the index."""
    h = harness
    index = h.ap.params.index("WP_SPEED")
    h.send(h.gcs.param_request_read_encode(1, 1, b"WP_SPEED", -1))
    assert h.msgs("PARAM_VALUE")[-1].param_index == 65535
    h.send(h.gcs.param_request_read_encode(1, 1, b"", index))
    by_index = h.msgs("PARAM_VALUE")[-1]
    assert (by_index.param_id, by_index.param_index) == ("WP_SPEED", index)
    h.send(h.gcs.param_set_encode(1, 1, b"WP_SPEED", 3.0, 9))
    assert h.msgs("PARAM_VALUE")[-1].param_index == 65535
    h.send(h.gcs.param_set_encode(1, 1, b"FRAME_CLASS", 1, 2))  # read-only: old value back
    assert h.msgs("PARAM_VALUE")[-1].param_index == 65535
