"""Draws `analyze`'s two figures in a process of its own, started before the log is read.

Importing matplotlib's figure machinery costs about as much CPU as pymavlink's whole run on
a small log. Started first, the drawing process imports it on another core while the main
process reads and analyses the log; it is then handed the plans (plain data and numpy
arrays, see `figures.timeseries_plan` and `track_figure.track_plan`) and writes the PNGs.
Where no process can be started, the figures are drawn in this one.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

JOB_TIMEOUT_S = 120.0
"""How long the figures may take once handed over before the drawing process is given up."""


def _imports() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.backends.backend_agg
    import matplotlib.collections
    import matplotlib.figure
    import matplotlib.lines
    import matplotlib.patches

    import papf_companion.analysis.figures
    import papf_companion.analysis.track_figure  # noqa: F401


def _warm_up() -> None:
    """Draw a small figure with the fonts the figures use: the font files are found, loaded
    and their glyphs cached while the log is still being read."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(2, 1), dpi=100)
    ax = fig.add_axes((0.3, 0.3, 0.6, 0.6))
    ax.plot([0, 1], [0, 1])
    ax.set_xlabel("time since the start 0123456789 (s, m/s)")
    fig.text(0, 1, "log: heading and speed, from UTC", fontweight="bold")
    ax.legend(handles=ax.get_lines(), labels=["achieved"])
    FigureCanvasAgg(fig).draw()


def draw(jobs: list[tuple[str, Any, Path]]) -> None:
    """Write each ("timeseries" | "track", plan, path) figure."""
    from papf_companion.analysis.figures import draw_timeseries, save_png
    from papf_companion.analysis.track_figure import draw_track

    for kind, plan, path in jobs:
        save_png(draw_timeseries(plan) if kind == "timeseries" else draw_track(plan), path)


def _draw_apart(jobs: list[tuple[str, Any, Path]]) -> None:
    """Draw the first figure in a forked copy of this process and the rest here: on two cores
    both figures take the time of the slower one. Errors are raised here either way."""
    if len(jobs) < 2 or not hasattr(os, "fork"):
        draw(jobs)
        return
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # the copy: one figure, then a report of how it went
        os.close(read_fd)
        status = 0
        try:
            draw(jobs[:1])
        except BaseException as exc:
            os.write(write_fd, pickle.dumps(exc))
            status = 1
        os._exit(status)
    os.close(write_fd)
    try:
        draw(jobs[1:])
    finally:
        with os.fdopen(read_fd, "rb") as report:
            text = report.read()
        os.waitpid(pid, 0)
    if text:
        raise pickle.loads(text)


def _serve(conn: Connection) -> None:
    _imports()
    if not conn.poll(0):  # still reading the log: time to load the fonts too
        _warm_up()
    try:
        jobs = conn.recv()
    except EOFError:
        return
    if jobs is None:
        return
    try:
        _draw_apart(jobs)
    except OSError as exc:
        conn.send(("OSError", exc.errno, exc.strerror or str(exc), exc.filename))
    except Exception as exc:  # reported to, and raised in, the main process
        conn.send(("Exception", f"{type(exc).__name__}: {exc}"))
    else:
        conn.send(None)


class Painter:
    """A drawing process, ready once matplotlib is imported; `draw` hands it the figures."""

    def __init__(self) -> None:
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
        self._conn, child = ctx.Pipe()
        self._proc: Any = ctx.Process(target=_serve, args=(child,), daemon=True,
                                      name="analyze-figures")
        try:
            self._proc.start()
        except OSError:
            self._proc = None
        child.close()

    def draw(self, jobs: list[tuple[str, Any, Path]]) -> None:
        """Draw the figures there (here when that process is gone); OSError for a PNG that
        cannot be written."""
        if self._proc is None:
            draw(jobs)
            return
        try:
            self._conn.send(jobs)
            if not self._conn.poll(JOB_TIMEOUT_S):
                raise RuntimeError(f"figures not drawn in {JOB_TIMEOUT_S:g} s")
            reply = self._conn.recv()
        except (EOFError, OSError):
            self.close()
            draw(jobs)  # the drawing process died: draw them here
            return
        self.close()
        if reply is None:
            return
        if reply[0] == "OSError":
            raise OSError(reply[1], reply[2], reply[3])
        raise RuntimeError(f"drawing the figures failed: {reply[1]}")

    def close(self) -> None:
        """End the drawing process (not needed any more, or the run stopped early)."""
        if self._proc is None:
            return
        self._conn.close()
        if self._proc.is_alive():
            self._proc.join(0.05)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join()
        self._proc = None
