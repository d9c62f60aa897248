"""The drawing process loads only what drawing needs, and its quicker import and the frames it
builds while the log is read draw the same pixels."""

from __future__ import annotations

import hashlib
import pickle
import subprocess
import sys
from pathlib import Path

from papf_companion.analysis.figures import timeseries_plan
from papf_companion.analysis.track_figure import track_plan

GUIDED_LOG = "sitl_boat_guided_ais.tlog"

_RENDER = """
import hashlib, pickle, sys
quick = sys.argv[2] == "quick"
frames = {}
if quick:
    from papf_companion.analysis import painter
    painter._imports()
    frames = painter._frames(lambda: False)  # the log read slowly: frames, ticks and fonts
else:
    import matplotlib
    matplotlib.use("Agg")
from matplotlib.backends.backend_agg import FigureCanvasAgg
from papf_companion.analysis.series_drawing import draw_timeseries
from papf_companion.analysis.track_drawing import draw_track
track, series = pickle.load(open(sys.argv[1], "rb"))
for fig in (draw_track(track, frames.get("track")),
            draw_timeseries(series, frames.get("timeseries"))):
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    print(hashlib.sha256(bytes(canvas.buffer_rgba())).hexdigest())
if quick:
    heavy = [m for m in ("papf_companion.analysis.summary", "papf_companion.analysis.tlog",
                         "pymavlink", "shapely", "pymap3d") if m in sys.modules]
    print("loaded:", heavy)
    print("deferred:", [type(sys.modules.get(m)).__name__ for m in (
        "PIL.ExifTags", "dateutil.parser", "fontTools.agl", "mpl_toolkits.mplot3d",
        "dateutil.tz", "matplotlib.tri", "plistlib")])
    import dateutil.parser
    print(dateutil.parser.parse("2026-01-02T03:04:05").year)
    import dateutil.tz
    from matplotlib.figure import Figure
    print(dateutil.tz.gettz("UTC") is not None,
          type(Figure().add_subplot().triplot([0, 1, 0], [0, 0, 1])).__name__)
"""


def _render(plans: Path, how: str) -> list[str]:
    done = subprocess.run([sys.executable, "-c", _RENDER, str(plans), how], capture_output=True,
                          text=True, check=True, timeout=300)
    return done.stdout.splitlines()


def test_the_drawing_process_imports_none_of_the_analysis_and_draws_the_same_pixels(
        log_analysis, tmp_path) -> None:
    a = log_analysis(GUIDED_LOG)
    plans = tmp_path / "plans.pkl"
    plans.write_bytes(pickle.dumps((track_plan(a), timeseries_plan(a))))
    quick = _render(plans, "quick")
    plain = _render(plans, "plain")
    assert quick[2] == "loaded: []"  # plans unpickle and draw without the analysis modules
    assert quick[3] == ("deferred: ['Deferred', 'Deferred', 'Deferred', 'NoneType', "
                        "'Deferred', 'Deferred', 'Deferred']")
    assert quick[4] == "2026"  # a deferred module still works when it is used
    assert quick[5] == "True list"  # and so do time zones and triangular-grid plots
    assert quick[:2] == plain[:2]  # no pixel changes
    assert len(set(quick[:2])) == 2 and all(len(h) == len(hashlib.sha256().hexdigest())
                                             for h in quick[:2])
