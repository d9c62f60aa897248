"""Packaging for a companion computer: the systemd unit (checked by systemd-analyze), the
install script staged into a temporary root, the lean runtime dependencies, --version."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from papf_companion.cli import main
from papf_companion.service.config import load_service_config

ROOT = Path(__file__).resolve().parents[3]
UNIT = ROOT / "deploy" / "systemd" / "papf-companion.service"
INSTALL = ROOT / "deploy" / "install.sh"
VENV = Path(sys.executable).parent.parent


def _analyze(unit: Path) -> subprocess.CompletedProcess[str]:
    tool = shutil.which("systemd-analyze")
    assert tool is not None, ("systemd-analyze is missing: install the Debian package "
                              "`systemd` (.ci/run does)")
    return subprocess.run([tool, "verify", str(unit)], capture_output=True, text=True,
                          timeout=60)


def _stage(tmp_path: Path) -> Path:
    stage = tmp_path / "stage"
    proc = subprocess.run(["bash", str(INSTALL), "--root", str(stage), "--no-venv", "--venv",
                           str(VENV)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return stage


def test_the_unit_restarts_on_failure_but_not_on_a_bad_config():
    text = UNIT.read_text()
    assert re.search(r"^After=.*mavlink-router\.service", text, re.M)
    assert "RestartPreventExitStatus=2" in text and "Restart=on-failure" in text
    assert "KillSignal=SIGINT" in text  # the service's orderly stop
    assert "--config /etc/papf-companion/boat.yaml" in text


def test_the_installed_unit_passes_systemd_analyze_verify(tmp_path: Path):
    stage = _stage(tmp_path)
    unit = stage / "etc/systemd/system/papf-companion.service"
    assert f"ExecStart={VENV}/bin/papf-companion run" in unit.read_text()
    proc = _analyze(unit)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "papf-companion.service" not in proc.stdout + proc.stderr  # no complaint at all


def test_systemd_analyze_catches_a_broken_unit(tmp_path: Path):
    """The check above can fail: a typo in a directive and a missing binary are reported."""
    broken = tmp_path / "papf-companion.service"
    broken.write_text(UNIT.read_text().replace("ExecStart=", "ExecStrat=", 1)
                      .replace("Restart=on-failure", "Restart=on-failure\nExecStart="
                               "/nonexistent/papf-companion run"))
    proc = _analyze(broken)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "/nonexistent/papf-companion" in out


def test_install_script_stages_config_logs_and_a_config_that_loads(tmp_path: Path):
    stage = _stage(tmp_path)
    for d in ("etc/papf-companion", "var/log/papf-companion", "var/lib/papf-companion",
              "opt/papf-companion/docs"):
        assert (stage / d).is_dir(), d
    cfg = load_service_config(stage / "etc/papf-companion/boat.yaml")
    assert cfg.chart.polygons  # its chart file came along
    again = subprocess.run(["bash", str(INSTALL), "--root", str(stage), "--no-venv"],
                           capture_output=True, text=True, timeout=60)
    assert again.returncode == 0 and "kept the existing file" in again.stdout
    bad = subprocess.run(["bash", str(INSTALL), "--root", str(stage), "--frobnicate"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "--frobnicate" in bad.stderr


def test_the_runtime_install_has_no_ground_station_stack():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    runtime = " ".join(project["dependencies"]).lower()
    for heavy in ("mavproxy", "wxpython", "opencv", "pytest"):
        assert heavy not in runtime, heavy
    assert any(d.lower().startswith("mavproxy") for d in project["optional-dependencies"]["dev"])


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert re.fullmatch(r"papf-companion \d+\.\d+\.\d+\S*\n", out), out
