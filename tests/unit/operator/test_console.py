"""The console line: "no link" while waiting, and live again after an autopilot reboot."""

from __future__ import annotations

import math
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from papf_companion.operator.console import ConsoleLine


@dataclass
class St:
    t_s: float = 0.0
    link_up: bool = False
    mode: str | None = None
    engaged: bool = False
    goals_reached: int = 0
    goals_total: int = 2
    x_m: float = math.nan
    y_m: float = math.nan
    speed_mps: float = math.nan
    contacts: int = 0
    failsafe: str = ""


def test_no_link_is_shown_on_wall_time_while_waiting() -> None:
    c = ConsoleLine(no_link_every_wall_s=5.0)
    lines = [c.update(St(), w) for w in (0.0, 1.0, 4.9, 5.0, 9.0, 10.0)]
    shown = [line for line in lines if line]
    assert len(shown) == 3 and all("no link" in line for line in shown)


def test_link_changes_are_shown_at_once() -> None:
    c = ConsoleLine()
    assert "no link" in c.update(St(), 0.0)
    up = c.update(St(t_s=12.0, link_up=True, mode="GUIDED"), 0.5)
    assert up is not None and "mode=GUIDED" in up
    assert c.update(St(t_s=13.0, link_up=True), 1.5) is None
    assert "no link" in c.update(St(t_s=13.0), 2.0)


def test_the_line_stays_live_after_a_reboot() -> None:
    c = ConsoleLine(every_vehicle_s=5.0)
    printed = [t for t in (100.0, 103.0, 105.0, 110.0) if c.update(
        St(t_s=t, link_up=True, mode="GUIDED"), t)]
    assert printed == [100.0, 105.0, 110.0]
    # the autopilot reboots: its clock starts again near zero
    after = [t for t in (0.5, 3.0, 5.5, 10.5) if c.update(
        St(t_s=t, link_up=True, mode="MANUAL"), 200.0 + t)]
    assert after == [0.5, 5.5, 10.5]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_run_says_no_link_while_nothing_answers(tmp_path: Path) -> None:
    """A real `papf-companion run` against a port where nothing listens."""
    cfg = tmp_path / "service.yaml"
    cfg.write_text("origin: {lat_deg: 50.78, lon_deg: -1.2}\n"
                   "goals: {waypoints: [{x_m: 0.0, y_m: 300.0}]}\n")
    exe = Path(sys.executable).parent / "papf-companion"
    proc = subprocess.Popen([str(exe), "run", "--config", str(cfg), "--connect",
                             f"tcp:127.0.0.1:{free_port()}", "--log-dir", str(tmp_path)],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    seen: list[str] = []
    try:
        end = time.monotonic() + 60.0  # a hang guard, never the verdict
        while time.monotonic() < end:
            line = proc.stderr.readline() if proc.stderr else ""
            if not line:
                break
            seen.append(line)
            if "no link" in line:
                break
    finally:
        proc.terminate()
        proc.wait(20)
    assert any("no link (waiting for the autopilot)" in line for line in seen), seen


def test_shadow_mode_never_reads_as_guiding() -> None:
    from papf_companion.operator.console import status_line
    from papf_companion.service.status import ServiceStatus

    st = ServiceStatus(link_up=True, mode="AUTO", engaged=True, shadow=True)
    assert "SHADOW" in status_line(st) and "GUIDING" not in status_line(st)
    st.shadow = False
    assert "GUIDING" in status_line(st)
