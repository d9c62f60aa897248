"""The figures an operator reads at a glance: what each plan draws, on logs that show it.

The plans (`timeseries_plan`, `track_plan`) are what is drawn, in data units; the PNGs are
drawn from them, and written here too so that drawing is exercised on every kind of log.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from unit.analysis.damage import resend_block
from unit.analysis.logbuild import (
    T0_US,
    TLOG_DIR,
    attitude,
    boat_log,
    heartbeat,
    packer,
    position,
    record,
    simple_log,
)

from papf_companion.analysis.figures import (
    MIN_SPEED_SPAN_MPS,
    NO_MODE,
    SERIES_COLUMNS,
    decimate,
    draw_timeseries,
    plot_timeseries,
    timeseries_plan,
)
from papf_companion.analysis.summary import WANTED_TYPES, analyze
from papf_companion.analysis.tlog import scan_tlog_bytes
from papf_companion.analysis.track_figure import ARROWS, draw_track, plot_track, track_plan

GUIDED_LOG = "sitl_boat_guided_ais.tlog"
M_PER_DEG_LAT = 111_250.0


def _analysis(data: bytes, name: str = "x.tlog"):
    return analyze(scan_tlog_bytes(data, WANTED_TYPES), file_name=name)


def _spans_no_gap(t: np.ndarray, y: np.ndarray, lo: float, hi: float) -> bool:
    """No line is drawn across (lo, hi): no two consecutive finite points bracket it."""
    ok = np.isfinite(t) & np.isfinite(y)
    a, b = t[:-1], t[1:]
    across = ok[:-1] & ok[1:] & (a <= lo + 1e-6) & (b >= hi - 1e-6)
    return not across.any()


def _legend(ax) -> list[str]:
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend else []


def _line(ax, label: str):
    return next(line for line in ax.get_lines() if line.get_label() == label)


def _png_size(path) -> tuple[int, int]:
    import matplotlib.image

    height, width = matplotlib.image.imread(path).shape[:2]
    return width, height


# --- 6: timeseries.png ---------------------------------------------------------------------
def test_a_gap_breaks_the_lines_and_is_marked() -> None:
    """The vehicle unheard for 17.7 s (samples 150 to 326)."""
    a = _analysis(boat_log(400, vehicle=lambda i: not 150 <= i < 327))
    p = timeseries_plan(a)
    t, v = p.ground
    assert np.isnan(v).sum() == 1
    lo, hi = 14.9 - p.t0_s + 1.0, 32.7 - p.t0_s + 1.0  # boot time 1 s at the first sample
    assert _spans_no_gap(t, v, lo, hi)
    assert _spans_no_gap(*p.heading, lo, hi)
    assert any(g0 <= lo + 0.01 and g1 >= hi - 0.01 for g0, g1 in p.gaps)


def test_a_reboot_breaks_the_lines_and_is_marked() -> None:
    a = _analysis(boat_log(400, boot_ms=lambda i: 1000 + 100 * i if i < 200
                           else 500 + 100 * (i - 200)))
    p = timeseries_plan(a)
    assert len(p.reboots) == 1
    x = p.reboots[0]
    t, v = p.ground
    assert np.isnan(v).sum() == 1
    i = int(np.flatnonzero(np.isnan(v))[0])
    assert t[i - 1] < x <= t[i + 1]


def test_armed_and_modes_are_shaded_from_the_start_of_the_log(log_analysis) -> None:
    a = log_analysis(GUIDED_LOG)
    p = timeseries_plan(a)
    assert p.xlim[0] == 0.0
    assert min(lo for lo, _hi, _m in p.modes) == pytest.approx(0.0, abs=1e-9)
    armed = a.summary["armed"]["intervals"]
    assert np.array(p.armed) == pytest.approx(np.array(
        [(d["start_t_s"] - p.t0_s, d["end_t_s"] - p.t0_s) for d in armed]))
    assert [m for _lo, _hi, m in p.modes] == [m["mode"] for m in a.summary["modes"]
                                              if m["duration_s"] > 0]
    assert a.summary["log"]["wall_start_utc"][:19].replace("T", " ") in p.title


def test_heading_axis_reads_as_a_compass(log_analysis) -> None:
    p = timeseries_plan(log_analysis(GUIDED_LOG))
    lo, hi = p.heading_ylim
    assert (lo, hi) in ((0.0, 360.0), (-180.0, 180.0))  # north (0) at a gridline, upward
    y = p.heading[1]
    assert np.nanmin(y) >= lo and np.nanmax(y) < hi
    assert all(lo <= v < hi for _a, _b, v in p.heading_holds)


def test_samples_the_clock_dropped_are_not_drawn(log_analysis) -> None:
    clean = timeseries_plan(log_analysis(GUIDED_LOG))
    data, n = resend_block((TLOG_DIR / GUIDED_LOG).read_bytes(), 52.0, 3.0, 3.0)
    p = timeseries_plan(_analysis(data))
    assert n > 0
    assert np.isfinite(p.heading[1]).sum() == np.isfinite(clean.heading[1]).sum()
    assert np.isfinite(p.ground[1]).sum() == np.isfinite(clean.ground[1]).sum()


def test_a_panel_without_data_says_so(tmp_path) -> None:
    a = _analysis(simple_log(with_position=False))
    p = timeseries_plan(a)
    assert p.ground is None and "no speed" in p.notes["speed"]
    assert "heading" not in p.notes
    ax_h, ax_v = draw_timeseries(p).axes
    assert [t.get_text() for t in ax_v.texts] == [p.notes["speed"]]
    assert not ax_h.texts
    assert "ground speed" not in _legend(ax_v)
    plot_timeseries(a, None, tmp_path / "ts.png")
    plot_track(a, None, tmp_path / "track.png")
    assert _png_size(tmp_path / "ts.png") == (1050, 620)


def test_speed_axis_of_a_boat_at_rest_is_not_magnified() -> None:
    """Centimetre noise on a boat at rest must not fill the speed axis."""
    rng = np.random.default_rng(1)
    mav = packer()
    out = bytearray()
    for i in range(300):
        t_ms, t_us = 1000 + 100 * i, T0_US + 100_000 * i
        if i % 10 == 0:
            out += record(heartbeat(mav, custom_mode=4, armed=False), t_us)
        vn, ve = rng.normal(0.0, 0.02, 2)
        out += record(position(mav, t_ms, 50.0, -1.0, float(vn), float(ve)), t_us)
        out += record(attitude(mav, t_ms, 0.0), t_us)
    p = timeseries_plan(_analysis(bytes(out)))
    lo, hi = p.speed_ylim
    assert hi - lo >= MIN_SPEED_SPAN_MPS
    assert lo <= np.nanmin(p.forward[1]) and np.nanmax(p.ground[1]) <= hi


# --- 7: track.png --------------------------------------------------------------------------
def _loop_log() -> bytes:
    """Two minutes round a 40 m circle anticlockwise, back to the start."""
    mav = packer()
    out = bytearray()
    r, n = 40.0, 600
    for i in range(n + 1):
        t_ms, t_us = 1000 + 200 * i, T0_US + 200_000 * i
        if i % 5 == 0:
            out += record(heartbeat(mav, custom_mode=15, armed=True), t_us)
        ang = 2 * math.pi * i / n
        east, north = r * math.cos(ang) - r, r * math.sin(ang)
        lat = 50.0 + north / M_PER_DEG_LAT
        lon = -1.0 + east / (M_PER_DEG_LAT * math.cos(math.radians(50.0)))
        ve, vn = -r * math.sin(ang) * 2 * math.pi / (n * 0.2), r * math.cos(ang) * 2 * math.pi / (
            n * 0.2)
        out += record(position(mav, t_ms, lat, lon, vn, ve), t_us)
    return bytes(out)


def test_arrows_show_the_way_round_a_loop(tmp_path) -> None:
    a = _analysis(_loop_log())
    p = track_plan(a)
    assert len(p.arrows) == ARROWS
    angles = np.unwrap([ang for _x, _y, ang, _m in p.arrows])
    assert np.all(np.diff(angles) > 0)  # anticlockwise, as driven
    for x, y, ang, _m in p.arrows:  # each along the circle's tangent there
        radial = math.atan2(y, x + 40.0)
        assert math.cos(ang - (radial + math.pi / 2)) > 0.95
    assert math.dist(p.start, p.end) < 1.0  # a loop: start and end drawn apart by marker
    kinds = {e.label: e.kind for e in p.legend}
    assert kinds["start"] != kinds["end"]
    ax = draw_track(p).axes[0]
    assert len(ax.collections[-1].get_offsets()) == ARROWS  # one quiver of the arrows
    markers = {line.get_marker(): line.get_xydata()[0] for line in ax.get_lines()}
    assert markers["o"] == pytest.approx(p.start) and markers["s"] == pytest.approx(p.end)
    assert _legend(ax) == [e.label for e in p.legend]
    plot_track(a, None, tmp_path / "loop.png")
    assert _png_size(tmp_path / "loop.png") == (850, 590)


def test_track_legend_lists_only_what_is_drawn(log_analysis) -> None:
    a = log_analysis(GUIDED_LOG)
    labels = [e.label for e in track_plan(a).legend]
    assert NO_MODE not in labels
    assert not any(lab.startswith("INITIALISING") for lab in labels)  # no fix then
    assert "GUIDED" in labels and "MANUAL (short)" in labels
    assert "obstacle" not in labels  # no scenario given


def test_no_heartbeat_entry_only_with_such_a_segment() -> None:
    """Positions for 2 s before the first heartbeat: that stretch is drawn and listed."""
    data = boat_log(200, vehicle=lambda i: True)
    recs = bytearray()
    mav = packer()
    for i in range(20):
        t_ms, t_us = 1000 + 100 * i, T0_US + 100_000 * i
        recs += record(position(mav, t_ms, 50.0 - (20 - i) * 1e-5, -1.2, 1.1, 0.0), t_us)
        recs += record(attitude(mav, t_ms, 0.0), t_us)
    later = boat_log(200, boot_ms=lambda i: 3000 + 100 * i,
                     wall_s=lambda i: T0_US * 1e-6 + 2.0 + 0.1 * i)
    labels = [e.label for e in track_plan(_analysis(bytes(recs) + later)).legend]
    assert NO_MODE in labels
    assert NO_MODE not in [e.label for e in track_plan(_analysis(data)).legend]


# --- drawn with matplotlib -----------------------------------------------------------------
def test_the_drawn_figure_shows_the_plan(log_analysis) -> None:
    p = timeseries_plan(log_analysis(GUIDED_LOG))
    fig = draw_timeseries(p)
    ax_h, ax_v = fig.axes
    assert ax_h.get_xlim() == pytest.approx(p.xlim)
    assert ax_h.get_ylim() == pytest.approx(p.heading_ylim)
    assert ax_v.get_ylim() == pytest.approx(p.speed_ylim)
    labels = [t.get_text() for t in ax_h.get_yticklabels()]
    assert "0 N" in labels and "90 E" in labels  # compass ticks, north at a gridline
    assert _legend(ax_h)[:2] == ["achieved (ATTITUDE)", "commanded"]
    assert {m for _lo, _hi, m in p.modes} <= set(_legend(ax_h))
    assert "guided timeout" in _legend(ax_v)
    achieved = _line(ax_h, "achieved").get_ydata()
    assert np.nanmin(achieved) == pytest.approx(np.nanmin(p.heading[1]))
    assert p.title in [t.get_text() for t in fig.texts]


def test_a_drawn_line_is_broken_at_the_gap() -> None:
    a = _analysis(boat_log(400, vehicle=lambda i: not 150 <= i < 327))
    p = timeseries_plan(a)
    ground = _line(draw_timeseries(p).axes[1], "ground speed")
    t, v = ground.get_xdata(), ground.get_ydata()
    assert np.isnan(v).sum() == 1
    assert _spans_no_gap(t, v, 14.9 - p.t0_s + 1.0, 32.7 - p.t0_s + 1.0)


def test_decimation_keeps_the_breaks_and_the_envelope() -> None:
    t = np.linspace(0.0, 1000.0, 200_001)
    y = np.sin(t) + 0.001 * t
    t, y = t.copy(), y.copy()
    y[50_000] = np.nan  # a break
    dt, dy = decimate(t, y, (0.0, 1000.0), SERIES_COLUMNS)
    assert dt.size <= 4 * (SERIES_COLUMNS + 1) + 4 + 1  # the break splits a column, and its NaN
    assert np.isnan(dy).sum() == 1
    assert _spans_no_gap(dt, dy, t[49_999], t[50_001])
    assert np.nanmax(dy) == pytest.approx(np.nanmax(y)) and np.nanmin(dy) == np.nanmin(y)
    assert np.all(np.diff(dt[np.isfinite(dt)]) >= 0)
    few = np.arange(10.0)
    assert decimate(few, few, (0.0, 9.0), SERIES_COLUMNS)[0] is few  # short: as it is
