"""The drawing process: what it writes, how its errors come back, and that it never hangs.

Only a process that is the `analyze` command's own is forked (see `painter.can_fork`), so the
forked path runs here in a fresh interpreter; the test runner's own process, which has a
thread `threading` does not list, draws in place.
"""

from __future__ import annotations

import os
import pickle
import signal
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from papf_companion.analysis.figures import timeseries_plan
from papf_companion.analysis.painter import Painter, can_fork, reap
from papf_companion.analysis.track_figure import track_plan

GUIDED_LOG = "sitl_boat_guided_ais.tlog"

_DRAW = """
import pickle, sys
from pathlib import Path
from papf_companion.analysis.painter import Painter
track, series = pickle.load(open(sys.argv[1], "rb"))
out = Path(sys.argv[2])
painter = Painter(own_process=True)
print("forked" if painter._pid is not None else "in place", flush=True)
painter.draw([("track", track, out / "track.png"), ("timeseries", series, out / "ts.png")])
for jobs in ([("track", track, out / "missing" / "track.png")],
             [("track", track, out / "missing" / "track.png"),
              ("timeseries", series, out / "ts2.png")]):  # the forked copy's figure fails
    try:
        Painter(own_process=True).draw(jobs)
    except OSError as exc:
        print("OSError", exc.filename, flush=True)
"""


def _png_size(path: Path) -> tuple[int, int]:
    return struct.unpack(">II", path.read_bytes()[16:24])


def test_the_command_s_own_process_forks_and_the_drawing_process_writes_both_figures(
        log_analysis, tmp_path) -> None:
    a = log_analysis(GUIDED_LOG)
    plans = tmp_path / "plans.pkl"
    plans.write_bytes(pickle.dumps((track_plan(a), timeseries_plan(a))))
    done = subprocess.run([sys.executable, "-c", _DRAW, str(plans), str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == "forked"
    assert _png_size(tmp_path / "track.png") == (850, 590)
    assert _png_size(tmp_path / "ts.png") == (1050, 620)
    assert lines[1:] == [f"OSError {tmp_path / 'missing' / 'track.png'}"] * 2


def test_a_process_someone_else_started_is_not_forked(log_analysis, tmp_path) -> None:
    """A caller's process (this test runner's) draws in place, and the figures are the same."""
    assert not can_fork(own_process=False)
    a = log_analysis(GUIDED_LOG)
    painter = Painter()
    assert painter._pid is None
    painter.draw([("track", track_plan(a), tmp_path / "track.png")])
    assert _png_size(tmp_path / "track.png") == (850, 590)
    with pytest.raises(OSError):
        Painter().draw([("track", track_plan(a), tmp_path / "missing" / "track.png")])


def test_a_thread_threading_does_not_list_is_seen_by_nobody_but_the_caller() -> None:
    """Why the decision is the caller's: a raw thread (as pytest-xdist's channel uses) leaves
    `threading.active_count()` at one while the process has two threads."""
    import _thread

    stop = threading.Event()
    listed = threading.active_count()
    _thread.start_new_thread(stop.wait, ())
    try:
        time.sleep(0.05)
        assert threading.active_count() == listed
        assert len(os.listdir("/proc/self/task")) > listed
    finally:
        stop.set()


def test_a_stuck_child_is_killed_after_the_wait_not_waited_for_forever() -> None:
    """A copy that ignores SIGTERM and never exits (as one stuck on an inherited lock) is
    collected within the wait: the command ends."""
    ready_r, ready_w = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        os.write(ready_w, b"x")
        while True:
            time.sleep(1)
    os.close(ready_w)
    assert os.read(ready_r, 1) == b"x"  # it ignores SIGTERM from here on
    os.close(ready_r)
    os.kill(pid, signal.SIGTERM)
    start = time.monotonic()
    reap(pid, 0.3)
    assert time.monotonic() - start >= 0.3  # it was given the wait
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)  # and is gone, collected
