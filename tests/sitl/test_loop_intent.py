"""The intent texts and figures a head-on voyage sends to the vehicle link (lockstep).

Read from the companion's own tlog (what went on the wire, in order), judged against the
simulator's truth log: the avoid line comes while the vessel is still far off, the clear line
after, the figures come once a vehicle second with the goal distance coming down.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pytest
from sitl.limits import SPEEDUP
from support.loop import run_loop, tlog_messages

pytestmark = pytest.mark.sitl

HEAD_ON = 235100001


def test_head_on_voyage_sends_avoid_then_clear_and_live_figures(tmp_path: Path) -> None:
    result = run_loop(tmp_path, "head_on.yaml", speedup=SPEEDUP, max_wall_s=90.0)
    assert result.service_rc == 0, result.service_stderr
    sent = [m for m in tlog_messages(result.out / "companion.tlog")
            if m.get_srcComponent() != 1]  # the companion's own, not the autopilot's
    texts = [(m.severity, m.text) for m in sent if m.get_type() == "STATUSTEXT"]
    lines = [text for _, text in texts]
    avoid = [i for i, s in enumerate(lines) if s.startswith(f"Avoid {HEAD_ON} head-on: stbd")]
    clear = [i for i, s in enumerate(lines) if s.startswith(f"Clear of {HEAD_ON}")]
    engaged = [i for i, s in enumerate(lines) if s.startswith("Engaged: GUIDED, goal 1/1")]
    reached = [i for i, s in enumerate(lines) if s == "Goal 1/1 reached, all done"]
    assert engaged and avoid and clear and reached, lines
    assert engaged[0] < avoid[0] < clear[0] < reached[0], lines
    assert not any(" now " in s for s in lines), lines  # no side change in a clean head-on
    assert all(len(s) <= 50 for s in lines)
    assert texts[avoid[0]][0] == 5  # MAV_SEVERITY_NOTICE: the service's own decision
    # the service logs each text it sent; the avoid line began while the vessel was far off
    logged = result.events_of("intent")
    assert [e["text"] for e in logged] == lines
    t_avoid = next(float(e["t_s"]) for e in logged if e["text"] == lines[avoid[0]])
    own, vessel = next((s["own"], v) for s in result.states if s["t_s"] >= t_avoid
                       for v in s["vessels"] if v["mmsi"] == HEAD_ON)
    assert math.hypot(vessel["x_m"] - own["x_m"], vessel["y_m"] - own["y_m"]) > 100.0
    # five figures about once a vehicle second, the goal distance coming down to arrival
    values = [m for m in sent if m.get_type() == "NAMED_VALUE_FLOAT"]
    by_name: dict[str, list[tuple[float, float]]] = {}
    for m in values:
        by_name.setdefault(m.name, []).append((m.time_boot_ms / 1000.0, m.value))
    assert set(by_name) == {"PAPF_CPA", "PAPF_TCPA", "PAPF_CLR", "PAPF_GOAL", "PAPF_STAT"}
    goal_t = [t for t, _ in by_name["PAPF_GOAL"]]
    gaps = [b - a for a, b in itertools.pairwise(goal_t)]
    assert min(gaps) >= 0.9 and sorted(gaps)[len(gaps) // 2] <= 1.1, gaps
    goal = [v for _, v in by_name["PAPF_GOAL"] if v >= 0]
    assert goal[0] > 300.0 and goal[-1] < 15.0
    cpas = [v for _, v in by_name["PAPF_CPA"] if v >= 0]
    assert cpas and min(cpas) > 0.0
    assert any(v == 0.0 for _, v in by_name["PAPF_STAT"])  # planner ok while steering
