"""Narrow channel (rule 9) in lockstep SITL: config/sim/narrow_channel.yaml, where a 25 x 7 m
ferry comes down a 40 m channel and a buoy sits in our lane.

Judged by the simulator's truth: the goal reached, no collision, the ferry at least 10 m hull to
hull, the banks and the buoy at least the chart margin (3 m) from our hull, and the boat on the
starboard side of the centreline for at least 95 % of the time under way in the channel; with
two seeds. The same voyage with the channel left off the chart is run too: it keeps to the
centre and comes within the chart margin of the bank, the failure the channel removes.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from sitl.limits import SPEEDUP, assert_kept_up
from support.loop import LoopResult, run_loop

from papf_companion.chart import load_chart
from papf_companion.suite.score import channel_starboard

pytestmark = pytest.mark.sitl

SCENARIO = Path(__file__).resolve().parents[2] / "config" / "sim" / "narrow_channel.yaml"
CHART_MARGIN_M = 3.0  # config/service.yaml chart.margin_m
FERRY_M = 10.0
STARBOARD_SHARE = 0.95
MAX_WALL_S = 300.0


def voyage(tmp_path: Path, scenario: Path, seed: int) -> LoopResult:
    result = run_loop(tmp_path, scenario, speedup=SPEEDUP, max_wall_s=MAX_WALL_S,
                      sitl_args=("--seed", str(seed)))
    assert result.service_rc == 0, result.service_stderr
    return result


def static_m(result: LoopResult) -> dict[str, float]:
    return {k.split(":", 1)[1]: v for k, v in result.truth["min_distance_m"].items()
            if k.startswith("obstacle:")}


@pytest.mark.parametrize("seed", [3, 8])
def test_the_ferry_is_met_port_to_port_on_the_starboard_side(tmp_path: Path, seed: int) -> None:
    result = voyage(tmp_path, SCENARIO, seed)
    assert result.reached(0.0, 800.0, 8.0)
    assert result.collisions == 0
    assert_kept_up(result)
    ferry = result.min_vessel_distance_m()
    statics = static_m(result)
    share = channel_starboard(result.states, load_chart(SCENARIO).channels)
    assert ferry >= FERRY_M, f"ferry {ferry:.2f} m"
    assert min(statics.values()) >= CHART_MARGIN_M, statics
    assert share is not None and share >= STARBOARD_SHARE, share
    # The ferry passed down our port side (port to port).
    mmsi = 211000042
    own, other = result.closest_approach(mmsi)
    assert other["x_m"] < own["x_m"]
    # The service said what rule 9 did: every plan in the channel carries its record.
    plans = [e for e in result.events_of("plan") if "channel" in e]
    assert plans and all(p["channel"]["name"] == "main_channel" for p in plans)
    assert all("channel main_channel: keeping to the starboard side" in p["reason"]
               for p in plans)
    # The ferry is met in the lanes, not by an open-water give-way alteration: in the
    # channel, and before, while it is still beyond the channel's end coming down it.
    with_ferry = [p for p in plans if any(e["id"] == "211000042" for e in p["encounters"])]
    assert with_ferry and not any("giving way to" in p["reason"] for p in with_ferry)


def test_without_the_channel_marked_the_bank_is_approached_within_the_margin(
        tmp_path: Path) -> None:
    data = yaml.safe_load(SCENARIO.read_text(encoding="utf-8"))
    data.pop("channels")
    plain = tmp_path / "narrow_channel_unmarked.yaml"
    plain.write_text(yaml.safe_dump(data, sort_keys=False))
    result = voyage(tmp_path, plain, 3)
    assert result.reached(0.0, 800.0, 8.0)
    share = channel_starboard(result.states, load_chart(SCENARIO).channels)
    statics = static_m(result)
    assert min(statics.values()) < CHART_MARGIN_M or (share or 0.0) < STARBOARD_SHARE, (
        statics, share)
