"""`papf-companion preflight` against sitl-boat (lockstep, and once paced by the wall clock)
with good and with bad autopilot parameters."""

from __future__ import annotations

import socket
import subprocess
from pathlib import Path

import pytest
from support.processes import BIN

pytestmark = pytest.mark.sitl

SCENARIOS = Path(__file__).with_name("scenarios")
GUARD_S = 120.0


def _preflight(port: int, *args: str) -> tuple[int, list[str]]:
    proc = subprocess.run([str(BIN / "papf-companion"), "preflight", "--connect",
                           f"tcp:127.0.0.1:{port}", *args], capture_output=True, text=True,
                          timeout=GUARD_S)
    return proc.returncode, proc.stdout.splitlines() + proc.stderr.splitlines()


def _finding(lines: list[str], name: str) -> str:
    [line] = [ln for ln in lines if ln.split(" ", 1)[-1].strip().startswith(f"{name}:")]
    return line


def test_good_parameters_pass(sitl_factory):
    sitl = sitl_factory("--lockstep", "--scenario", str(SCENARIOS / "preflight_good.yaml"))
    code, lines = _preflight(sitl.port, "--lockstep")
    assert code == 0, "\n".join(lines)
    assert lines[-1].startswith("preflight: PASS (0 required")
    for name in ("FRAME_CLASS", "WP_SPEED", "GUID_TIMEOUT", "FS_ACTION", "FS_TIMEOUT",
                 "FS_GCS_ENABLE", "FS_EKF_ACTION", "SERIAL2_PROTOCOL", "SERIAL2_BAUD",
                 "rate GLOBAL_POSITION_INT", "rate ATTITUDE", "GPS", "EKF", "AIS"):
        assert _finding(lines, name).startswith("OK "), name
    assert "1 vessels heard via AIS_VESSEL" in _finding(lines, "AIS")
    assert "fixed 3 s" in _finding(lines, "GUID_TIMEOUT")


def test_bad_parameters_fail_naming_each_parameter_and_the_fix(sitl_factory):
    sitl = sitl_factory("--lockstep", "--scenario", str(SCENARIOS / "preflight_bad.yaml"))
    code, lines = _preflight(sitl.port, "--lockstep")
    assert code == 1, "\n".join(lines)
    expected = {
        "FRAME_CLASS": "set FRAME_CLASS = 2",
        "WP_SPEED": "set WP_SPEED",
        "FS_ACTION": "set FS_ACTION = 2",
        "FS_TIMEOUT": "set FS_TIMEOUT <= 5",
        "FS_GCS_ENABLE": "set FS_GCS_ENABLE = 1",
        "FS_EKF_ACTION": "set FS_EKF_ACTION = 1",
        "SERIAL2_PROTOCOL": "set SERIAL2_PROTOCOL = 2",
        "GPS": "needs a 3D fix",
        "EKF": "no absolute position",
    }
    for name, fix in expected.items():
        line = _finding(lines, name)
        assert line.startswith("FAIL ") and fix in line, line
    # a network URL: a slow serial port is advice, not a failure
    assert _finding(lines, "SERIAL2_BAUD").startswith("WARN ")
    assert _finding(lines, "rate GLOBAL_POSITION_INT").startswith("OK ")


def test_config_settings_are_checked_and_a_paced_simulator_works_too(sitl_factory, tmp_path):
    sitl = sitl_factory("--speedup", "2", "--scenario", str(SCENARIOS / "preflight_good.yaml"))
    config = tmp_path / "boat.yaml"
    config.write_text("connection: {source_system: 7}\n"
                      "planner: {max_speed_mps: 5.0, cruise_speed_mps: 2.0}\n"
                      "contacts: {nmea: 'udp:127.0.0.1:10110'}\n"
                      "goals: {source: mission}\n")
    code, lines = _preflight(sitl.port, "--config", str(config), "--window-s", "3")
    assert code == 1, "\n".join(lines)
    assert "set SYSID_THISMAV = 7" in _finding(lines, "SYSID_THISMAV")
    assert _finding(lines, "WP_SPEED").startswith("WARN ")  # 4 < the planner's 5 m/s
    assert _finding(lines, "rate ATTITUDE").startswith("OK ")


def test_no_autopilot_is_a_failure_not_a_hang():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nothing listens once closed
    code, lines = _preflight(port, "--timeout-s", "5")
    assert code == 1
    assert any(ln.startswith("FAIL connection: cannot open") for ln in lines), lines


def test_bad_options_exit_2():
    code, lines = _preflight(5760, "--serial-port", "12")
    assert code == 2 and any("--serial-port" in ln for ln in lines)
