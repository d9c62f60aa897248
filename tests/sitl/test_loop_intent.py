"""The intent texts and figures a head-on voyage gives, from the service's own plan records.

The service does not send them yet (its core is wired next); this runs the head-on voyage in
lockstep and feeds each cycle's `plan` event through the units the core will call
(EncounterWatch -> IntentComposer, figures at 1 Hz), judging the result against the truth log.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from sitl.limits import SPEEDUP
from support.loop import run_loop

from papf_companion.operator.encounters import EncounterView, EncounterWatch
from papf_companion.operator.figures import EncounterFigure, FigureClock, figures
from papf_companion.operator.intent import IntentComposer

pytestmark = pytest.mark.sitl

HEAD_ON = 235100001


def test_head_on_voyage_gives_avoid_then_clear_and_live_figures(tmp_path: Path) -> None:
    result = run_loop(tmp_path, "head_on.yaml", speedup=SPEEDUP, max_wall_s=90.0)
    assert result.service_rc == 0, result.service_stderr
    watch, composer, clock = EncounterWatch(), IntentComposer(), FigureClock()
    texts: list[tuple[float, int, str]] = []
    values: list[dict[str, float]] = []
    for plan in result.events_of("plan"):
        t = float(plan["t_s"])
        views = [EncounterView(e["id"], e["situation"], e["pass_side"], e["cpa_m"], e["active"])
                 for e in plan["encounters"]]
        for event in watch.update(views):
            texts += [(t, line.severity, line.text) for line in composer.compose(event, t)]
        if clock.due(t):
            values.append({v.name: v.value for v in figures(
                [EncounterFigure(e["cpa_m"], e["tcpa_s"], e["active"])
                 for e in plan["encounters"]], plan["min_clearance_m"], plan["goal_distance_m"],
                plan["status"])})
    lines = [text for _, _, text in texts]
    avoid = [i for i, s in enumerate(lines) if s.startswith(f"Avoid {HEAD_ON} head-on: stbd")]
    clear = [i for i, s in enumerate(lines) if s.startswith(f"Clear of {HEAD_ON}")]
    assert avoid and clear and avoid[0] < clear[0], lines
    assert not any("now" in s for s in lines), lines  # no side change in a clean head-on
    assert all(len(s) <= 50 for s in lines)
    # the encounter began while the vessel was still far off, by truth
    t_avoid = texts[avoid[0]][0]
    own, vessel = next((s["own"], v) for s in result.states if s["t_s"] >= t_avoid
                       for v in s["vessels"] if v["mmsi"] == HEAD_ON)
    assert math.hypot(vessel["x_m"] - own["x_m"], vessel["y_m"] - own["y_m"]) > 100.0
    # about one set of figures per vehicle second, the goal distance coming down to arrival
    span_s = float(result.events_of("plan")[-1]["t_s"]) - float(result.events_of("plan")[0]["t_s"])
    assert abs(len(values) - span_s) <= 2
    goal = [v["PAPF_GOAL"] for v in values if v["PAPF_GOAL"] >= 0]
    assert goal[0] > 300.0 and goal[-1] < 15.0
    cpas = [v["PAPF_CPA"] for v in values if v["PAPF_CPA"] >= 0]
    assert cpas and min(cpas) > 0.0
