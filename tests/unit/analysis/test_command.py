"""`papf-companion analyze` end to end: outputs, CSV, chart and events, and every bad input."""

from __future__ import annotations

import csv
import inspect
import io
import json
import os
import random
from pathlib import Path

import pytest
from data.record_tlogs import GUIDED_LOG
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from unit.analysis.logbuild import TLOG_DIR, simple_log

from papf_companion.analysis.progress import ProgressBar
from papf_companion.cli import main

PNG = b"\x89PNG\r\n\x1a\n"


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["analyze", *argv, "--no-progress"])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_boat_log_outputs_and_csv(tmp_path: Path, capsys, reference) -> None:
    out = tmp_path / "boat"
    kinds = ("GLOBAL_POSITION_INT", "SET_ATTITUDE_TARGET", "VFR_HUD")
    code, text, err = _run(capsys, str(TLOG_DIR / GUIDED_LOG), "--out",
                           str(out), "--csv", "global_position_int,SET_ATTITUDE_TARGET, vfr_hud")
    assert code == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["schema_version"] == 1
    assert summary["vehicle"]["type"] == "SURFACE_BOAT"
    for name in ("track.png", "timeseries.png"):
        data = (out / name).read_bytes()
        assert data.startswith(PNG) and len(data) < 200_000
    assert "vehicle: SURFACE_BOAT" in text and "wrote" in text
    with (out / "messages.csv").open(newline="") as fh:
        rows = list(csv.reader(fh))
    # mavlogdump's columns: timestamp, then TYPE.field for the __init__ arguments of each type
    expected, blocks = ["timestamp"], {}
    for kind in kinds:
        cls = getattr(mavlink, f"MAVLink_{kind.lower()}_message")
        fields = inspect.getfullargspec(cls.__init__).args[1:]
        blocks[kind] = (len(expected), len(expected) + len(fields))
        expected += [f"{kind}.{f}" for f in fields]
    assert rows[0] == expected
    ref = reference(GUIDED_LOG)
    assert len(rows) - 1 == sum(ref.counts[k] for k in kinds)
    seen = {k: [] for k in kinds}
    for row in rows[1:]:
        filled = [k for k, (a, b) in blocks.items() if any(row[a:b])]
        assert len(filled) == 1
        a, b = blocks[filled[0]]
        seen[filled[0]].append((row[0], row[a:b]))
    for kind in ("GLOBAL_POSITION_INT", "SET_ATTITUDE_TARGET"):
        want = [(f"{m._timestamp:.8f}", [str(v) for v in m.to_dict().values()][1:])
                for m in ref.of(kind)]
        assert seen[kind] == want
    assert len(seen["VFR_HUD"]) == ref.counts["VFR_HUD"]


def _scenario(tmp_path: Path) -> Path:
    path = tmp_path / "chart.yaml"
    path.write_text(
        "home: {lat_deg: 50.0, lon_deg: -1.0}\n"
        "obstacles:\n"
        "  - name: pier\n"
        "    polygon: [[5.0, 2.0], [8.0, 2.0], [8.0, 4.0], [5.0, 4.0]]\n"
        "traffic: []\n")
    return path


def test_chart_and_events_give_clearances_and_contacts(tmp_path: Path, capsys) -> None:
    log = tmp_path / "run.tlog"
    log.write_bytes(simple_log(seconds=10, rate_hz=5))  # east at 1 m/s along y = 0
    events = tmp_path / "events.jsonl"
    lines = [{"t_s": 0.5, "event": "start", "origin": {"lat_deg": 50.0, "lon_deg": -1.0}}]
    for t in (4.0, 5.0, 6.0, 7.0):  # a contact 3 m north of the track, keeping pace
        lines.append({"t_s": t, "event": "contact", "mmsi": 7, "name": "TUG",
                      "lat_deg": 50.0 + 3.0 / 111_250.0, "lon_deg": -1.0 + t / 71_700.0,
                      "cpa_m": 3.0, "tcpa_s": 0.0})
    events.write_text("\n".join(json.dumps(x) for x in lines) + "\nnot json\n")
    code, _, err = _run(capsys, str(log), "--scenario", str(_scenario(tmp_path)), "--events",
                        str(events), "--out", str(tmp_path / "o"), "--no-figures")
    assert code == 0, err
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    [pier] = s["safety"]["obstacles"]
    assert pier["name"] == "pier" and pier["min_clearance_m"] == pytest.approx(2.0, abs=0.05)
    assert (pier["collisions"], pier["near_misses"]) == (0, 1)
    [tug] = s["safety"]["contacts"]
    assert tug["source"] == "events" and tug["name"] == "TUG"
    assert tug["cpa"]["distance_m"] == pytest.approx(3.0, abs=0.2)
    assert tug["predicted_cpa_min_m"] == 3.0
    assert s["safety"]["near_misses"] == 2
    assert s["events"]["problems"] == 1
    assert "event_log_lines" in {p["kind"] for p in s["problems"]}
    assert not (tmp_path / "o" / "track.png").exists()
    code, _, _ = _run(capsys, str(log), "--scenario", str(_scenario(tmp_path)), "--out",
                      str(tmp_path / "p"), "--no-figures", "--near-miss-m", "1.5")
    s = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert code == 0 and s["safety"]["near_misses"] == 0


def test_a_log_without_position_still_writes_everything(tmp_path: Path, capsys) -> None:
    log = tmp_path / "nopos.tlog"
    log.write_bytes(simple_log(seconds=5, with_position=False))
    code, text, err = _run(capsys, str(log), "--out", str(tmp_path / "o"))
    assert code == 0, err
    assert "travel: no position in the log" in text
    assert (tmp_path / "o" / "track.png").read_bytes().startswith(PNG)


@pytest.mark.parametrize(("content", "message"), [
    (b"", "empty"),
    (random.Random(3).randbytes(5000), "not a MAVLink telemetry log"),
])
def test_unusable_logs_exit_2_with_one_line(tmp_path: Path, capsys, content: bytes,
                                            message: str) -> None:
    log = tmp_path / "bad.tlog"
    log.write_bytes(content)
    code, text, err = _run(capsys, str(log), "--out", str(tmp_path / "o"))
    assert code == 2 and text == ""
    assert message in err and "Traceback" not in err and err.count("\n") == 1


def test_other_bad_inputs_exit_2(tmp_path: Path, capsys) -> None:
    log = tmp_path / "ok.tlog"
    log.write_bytes(simple_log(seconds=2))
    code, _, err = _run(capsys, str(tmp_path / "missing.tlog"))
    assert code == 2 and "no such file" in err
    code, _, err = _run(capsys, str(log), "--csv", "NOT_A_TYPE", "--out", str(tmp_path / "o"))
    assert code == 2 and "NOT_A_TYPE" in err
    bad_chart = tmp_path / "chart.yaml"
    bad_chart.write_text("obstacles: []\n")
    code, _, err = _run(capsys, str(log), "--scenario", str(bad_chart), "--out", str(tmp_path))
    assert code == 2 and "origin" in err and "Traceback" not in err
    code, _, err = _run(capsys, str(log), "--events", str(tmp_path / "none.jsonl"))
    assert code == 2 and "event log" in err
    with pytest.raises(SystemExit) as exc:
        main(["analyze", str(log), "--near-miss-m", "-1"])
    assert exc.value.code == 2
    assert "must be a finite distance" in capsys.readouterr().err


def test_progress_bar_only_for_slow_reads() -> None:
    now = [0.0]
    stream = io.StringIO()
    bar = ProgressBar(stream, "reading x", clock=lambda: now[0])
    bar(10, 100)
    now[0] = 1.0
    bar(50, 100)
    assert stream.getvalue() == ""
    now[0] = 2.5
    bar(60, 100)
    now[0] = 3.0
    bar(100, 100)
    bar.close()
    lines = stream.getvalue().split("\r")
    assert "60%" in lines[1] and "100%" in lines[2] and stream.getvalue().endswith("\n")
    quick = io.StringIO()
    fast = ProgressBar(quick, "reading y", clock=lambda: 0.0)
    fast(100, 100)
    fast.close()
    assert quick.getvalue() == ""


def test_csv_lines_and_wildcards_as_mavlogdump(tmp_path: Path, capsys) -> None:
    log = tmp_path / "run.tlog"
    log.write_bytes(simple_log(seconds=3, rate_hz=5))
    code, _, err = _run(capsys, str(log), "--out", str(tmp_path / "o"), "--no-figures",
                        "--csv", "global_*,att*,HEARTBEAT,VFR_HUD")
    assert code == 0, err
    raw = (tmp_path / "o" / "messages.csv").read_bytes()
    assert b"\r" not in raw and raw.endswith(b"\n")  # "\n" ends each line, as mavlogdump's
    header = raw.split(b"\n")[0].decode().split(",")
    blocks = list(dict.fromkeys(h.split(".")[0] for h in header[1:]))
    # A wildcard's matches that the log has (in alphabetical order), then the named types,
    # which keep their columns even without a message (VFR_HUD).
    assert blocks == ["GLOBAL_POSITION_INT", "ATTITUDE", "HEARTBEAT", "VFR_HUD"]
    assert len(raw.split(b"\n")) - 2 == 3 + 15 + 15
    code, _, err = _run(capsys, str(log), "--out", str(tmp_path / "p"), "--csv", "NOPE_*")
    assert code == 2 and "'NOPE_*' matches no message type" in err


def test_a_pipe_is_not_a_regular_file(tmp_path: Path, capsys) -> None:
    fifo = tmp_path / "live.tlog"
    os.mkfifo(fifo)
    code, _, err = _run(capsys, str(fifo), "--out", str(tmp_path / "o"))
    assert code == 2 and "not a regular file" in err and "empty" not in err


def test_a_scenario_far_from_the_track_is_a_problem(tmp_path: Path, capsys) -> None:
    log = tmp_path / "run.tlog"
    log.write_bytes(simple_log(seconds=5, rate_hz=5))  # near 50 N, 1 W
    chart = tmp_path / "elsewhere.yaml"
    chart.write_text(
        "home: {lat_deg: 50.2, lon_deg: -1.0}\n"  # 22 km north
        "obstacles:\n"
        "  - name: rock\n"
        "    polygon: [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]\n"
        "traffic: []\n")
    code, text, err = _run(capsys, str(log), "--scenario", str(chart), "--out",
                           str(tmp_path / "o"), "--no-figures")
    assert code == 0, err
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    [problem] = [p for p in s["problems"] if p["kind"] == "obstacles_far_from_track"]
    assert "wrong file?" in problem["detail"] and problem["count"] == 1
    assert "obstacles_far_from_track" in text
    code, _, _ = _run(capsys, str(log), "--scenario", str(_scenario(tmp_path)), "--out",
                      str(tmp_path / "p"), "--no-figures")
    s = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert "obstacles_far_from_track" not in {p["kind"] for p in s["problems"]}


def test_only_the_command_s_own_process_turns_the_garbage_collector_off(tmp_path: Path,
                                                                           capsys) -> None:
    """Off while it runs, and what is alive at the end frozen out of the exit's collection."""
    import gc
    import subprocess
    import sys

    log = str(TLOG_DIR / GUIDED_LOG)
    code, _text, err = _run(capsys, log, "--out", str(tmp_path / "called"), "--no-figures")
    assert code == 0, err
    assert gc.isenabled()  # a program calling main keeps its collector
    assert gc.get_freeze_count() == 0
    own = ("import gc, sys\nfrom papf_companion.cli import main\n"
           "sys.argv = ['papf-companion', *sys.argv[1:]]\nmain()\n"
           "print(gc.isenabled(), gc.get_freeze_count() > 0)")
    done = subprocess.run([sys.executable, "-c", own, "analyze", log, "--out",
                           str(tmp_path / "own"), "--no-progress", "--no-figures"],
                          capture_output=True, text=True, check=True, timeout=300)
    assert done.stdout.splitlines()[-1] == "False True"
    assert (tmp_path / "own" / "summary.json").read_bytes() == (
        tmp_path / "called" / "summary.json").read_bytes()
