"""The module's own pieces, without a SITL: where it finds the binary and its defaults, when it
refuses to run, and how a track is judged. These run in every test run."""

from __future__ import annotations

import math
import socket
from pathlib import Path

import pytest
from ardupilot import environment
from ardupilot.environment import (
    SetupError,
    default_param_files,
    loopback_only,
    sitl_binary,
    speedup,
)
from ardupilot.voyage import metrics, takeover_s, truth_summary
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from support.loop import SCENARIOS, LoopResult

from sitl_boat.scenario import load_scenario

GUIDED, HOLD = mavlink.ROVER_MODE_GUIDED, mavlink.ROVER_MODE_HOLD


def source_tree(tmp_path: Path) -> Path:
    """A built tree as waf leaves it: the binary and ArduPilot's default parameter files."""
    binary = tmp_path / "ardupilot" / "build" / "sitl" / "bin" / "ardurover"
    binary.parent.mkdir(parents=True)
    binary.write_text("#!/bin/sh\n")
    binary.chmod(0o755)
    params = tmp_path / "ardupilot" / "Tools" / "autotest" / "default_params"
    params.mkdir(parents=True)
    for name in ("rover.parm", "motorboat.parm"):
        (params / name).write_text("FRAME_CLASS 2\n")
    return binary


def test_unset_means_not_asked_for(tmp_path: Path) -> None:
    assert sitl_binary({}) is None
    assert sitl_binary({"ARDUPILOT_SITL": "  "}) is None


def test_a_binary_and_its_defaults_from_the_source_tree(tmp_path: Path) -> None:
    binary = source_tree(tmp_path)
    assert sitl_binary({"ARDUPILOT_SITL": str(binary)}) == binary.resolve()
    files = default_param_files(binary, {})
    assert [f.name for f in files] == ["rover.parm", "motorboat.parm"]
    assert all(f.parent.name == "default_params" for f in files)


def test_defaults_named_by_the_environment_come_first(tmp_path: Path) -> None:
    binary = source_tree(tmp_path)
    mine = tmp_path / "boat.parm"
    mine.write_text("WP_SPEED 2\n")
    assert default_param_files(binary, {"ARDUPILOT_DEFAULTS": f" {mine} "}) == (mine.resolve(),)


@pytest.mark.parametrize("case", ["other name", "missing", "not executable"])
def test_a_wrong_binary_is_an_error_naming_the_variable(tmp_path: Path, case: str) -> None:
    binary = source_tree(tmp_path)
    path = {"other name": binary.with_name("arducopter"),
            "missing": tmp_path / "nowhere" / "ardurover", "not executable": binary}[case]
    if case == "other name":
        path.write_text("")
    if case == "not executable":
        binary.chmod(0o644)
    with pytest.raises(SetupError, match="ARDUPILOT_SITL"):
        sitl_binary({"ARDUPILOT_SITL": str(path)})


def test_missing_defaults_are_an_error_naming_the_fix(tmp_path: Path) -> None:
    binary = source_tree(tmp_path)
    (binary.parents[3] / "Tools" / "autotest" / "default_params" / "motorboat.parm").unlink()
    with pytest.raises(SetupError, match=r"motorboat\.parm; set ARDUPILOT_DEFAULTS"):
        default_param_files(binary, {})
    with pytest.raises(SetupError, match=r"ARDUPILOT_DEFAULTS=x\.parm"):
        default_param_files(binary, {"ARDUPILOT_DEFAULTS": "x.parm"})


def test_speedup_is_checked() -> None:
    assert speedup({}) == 2.0
    assert speedup({"ARDUPILOT_SPEEDUP": "5"}) == 5.0
    for bad in ("0", "50", "fast"):
        with pytest.raises(SetupError, match="ARDUPILOT_SPEEDUP"):
            speedup({"ARDUPILOT_SPEEDUP": bad})


def test_other_interfaces_are_a_reason_to_stay_away(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(environment.socket, "if_nameindex", lambda: [(1, "lo"), (2, "eth0")])
    why = loopback_only()
    assert why is not None and "eth0" in why and "unshare -rn" in why
    monkeypatch.setattr(environment.socket, "if_nameindex", lambda: [(1, "lo")])
    assert loopback_only() is None  # and loopback works here

    def no_loopback(*_a: object, **_k: object) -> socket.socket:
        raise OSError(101, "Network is unreachable")

    monkeypatch.setattr(environment.socket, "create_connection", no_loopback)
    why = loopback_only()
    assert why is not None and "ip link set lo up" in why


# --- judging a track --------------------------------------------------------------------------
def state(t_s: float, x_m: float, y_m: float) -> dict:
    return {"t_s": t_s, "own": {"x_m": x_m, "y_m": y_m, "heading_deg": 0.0, "speed_mps": 2.0},
            "vessels": []}


def test_a_track_round_the_island_is_judged_hull_to_outline() -> None:
    scenario = load_scenario(SCENARIOS / "one_island.yaml")  # r 30 m at (0, 220); goal (0, 450)
    # north at x = 40 until past the island, then back to the goal: 10 m off the outline, less
    # half the 1 m beam
    track = [state(10.0 + i, 0.0 if y < 150 or y > 300 else 40.0, float(y))
             for i, y in enumerate(range(0, 451, 2))]
    truth = truth_summary(track, scenario)
    assert truth["collisions"] == 0
    assert truth["min_distance_m"]["obstacle:island"] == pytest.approx(9.5, abs=0.01)
    beats = [(0.0, 0, False), (5.0, GUIDED, False), (10.0, GUIDED, True), (240.0, HOLD, True)]
    result = LoopResult(truth, track, [], 0, "", Path("."))
    m = metrics(result, [{"x_m": 0.0, "y_m": 450.0, "acceptance_radius_m": 8.0}], beats)
    assert m["takeover_s"] == 10.0 and m["goals_reached"] == 1
    assert m["time_to_last_goal_s"] == pytest.approx(track[-1]["t_s"] - 4 - 10.0)
    # 442 m north (the goal circle entered at y = 442), 2 x 40 m out and back less the 2 x 2 m
    # of northing the two jumps share with it
    assert m["path_m"] == pytest.approx(442.0 - 4.0 + 2 * math.hypot(2.0, 40.0), abs=0.1)
    assert (m["final_mode"], m["final_armed"]) == ("HOLD", True)


def test_a_track_through_the_island_is_a_collision_and_a_goal_missed() -> None:
    scenario = load_scenario(SCENARIOS / "one_island.yaml")
    track = [state(float(i), 0.0, float(y)) for i, y in enumerate(range(0, 300, 2))]
    truth = truth_summary(track, scenario)
    assert truth["collisions"] == 1 and truth["min_distance_m"]["obstacle:island"] == 0.0
    result = LoopResult(truth, track, [], 0, "", Path("."))
    m = metrics(result, [{"x_m": 0.0, "y_m": 450.0, "acceptance_radius_m": 8.0}], [])
    assert m["goals_reached"] == 0 and m["time_to_last_goal_s"] is None and m["path_m"] is None
    assert m["final_mode"] is None and takeover_s([]) is None
    assert takeover_s([(3.0, GUIDED, False), (4.0, GUIDED, True)]) == 4.0
