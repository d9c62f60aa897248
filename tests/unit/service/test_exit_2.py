"""Config and set-up errors a user can fix end with exit 2 and one clear line, no traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from papf_companion.cli import main

GOOD = """origin: {lat_deg: 50.78, lon_deg: -1.2}
goals:
  waypoints:
    - {x_m: 0.0, y_m: 300.0}
"""


def _config(tmp_path: Path, text: str | bytes) -> str:
    path = tmp_path / "service.yaml"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return str(path)


@pytest.mark.parametrize("command", ["check-config", "run"])
def test_a_nul_byte_in_the_config(tmp_path: Path, command: str,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    path = _config(tmp_path, GOOD.encode() + b"logs:\n  dir: x\x00\x00\x00\n")
    argv = [command, path] if command == "check-config" else [command, "--config", path]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "NUL byte" in err and "service.yaml:6:" in err and "Traceback" not in err


def test_other_control_characters_in_the_config(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-config", _config(tmp_path, GOOD + "name: a\x01b\n")]) == 2
    assert "control characters" in capsys.readouterr().err


def test_a_config_with_no_goal_source(tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    """A half-truncated file used to pass with "0 waypoint(s)"."""
    assert main(["check-config", _config(tmp_path, "origin: {lat_deg: 50.78, lon_deg: -1.2}\n")]
                ) == 2
    err = capsys.readouterr().err
    assert "no goal source" in err and "source: mission" in err


def test_an_unwritable_log_dir(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["run", "--config", _config(tmp_path, GOOD), "--log-dir", "/proc/papf-x", "--quiet"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--log-dir /proc/papf-x" in err and "cannot write there" in err
