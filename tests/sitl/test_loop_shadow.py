"""Shadow mode over a whole voyage (lockstep): the autopilot drives AUTO on a ground-station
mission straight at a head-on vessel; the service plans, logs and tells the operator, but
nothing it sends moves the vehicle, and `analyze --shadow` compares what it would have done.
"""

from __future__ import annotations

import json
import subprocess
from typing import Any

import pytest
import yaml
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from sitl.limits import SPEEDUP
from sitl.test_loop_operations import (
    command_ok,
    from_vehicle,
    ground_station,
    select_mode,
    upload_mission,
)
from support.loop import SCENARIOS, run_loop, tlog_messages
from support.mavclient import wait_for
from support.processes import BIN, SitlProcess

from papf_companion.analysis.shadow import COMMANDS, TARGETS, TELEMETRY_REQUESTS

pytestmark = pytest.mark.sitl

HEAD_ON = 235100001


def test_shadow_voyage_sends_no_command_tells_the_operator_and_is_compared(tmp_path) -> None:
    scenario = SCENARIOS / "head_on.yaml"
    data = yaml.safe_load(scenario.read_text())
    home, goals = data["home"], data["task"]["goals"]

    def before(sitl: SitlProcess) -> None:
        upload_mission(sitl.port, home, goals)

    def driver(sitl: SitlProcess, service: subprocess.Popen[str]) -> dict[str, Any]:
        """The person at the ground station: AUTO and arm; the autopilot drives."""
        m = ground_station(sitl.port)
        try:
            wait_for(m, lambda e: e.flags & mavlink.EKF_POS_HORIZ_ABS, "EKF_STATUS_REPORT", 30.0)
            select_mode(m, "AUTO", mavlink.ROVER_MODE_AUTO)
            m.arducopter_arm()
            command_ok(m, mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
            wait_for(m, lambda hb: from_vehicle(hb)
                     and hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, "HEARTBEAT", 30.0)
        finally:
            m.close()
        return {}

    result = run_loop(tmp_path, scenario, speedup=SPEEDUP, max_wall_s=120.0, before=before,
                      during=driver, overrides={
                          "goals": {"source": "mission", "waypoints": []},
                          "guidance": {"mode": "shadow", "engagement": "wait"}})
    assert result.service_rc == 0, result.service_stderr
    # the autopilot did the driving: it reached the goal in AUTO
    goal = goals[0]
    assert result.reached(goal["x_m"], goal["y_m"], goal["acceptance_radius_m"])
    # nothing from the companion that moves the vehicle, in its own tlog
    sent = [m for m in tlog_messages(result.out / "companion.tlog") if m.get_srcComponent() != 1]
    assert sent, "the companion's tlog holds what it sent"
    moving = [m.get_type() for m in sent if m.get_type() in TARGETS
              or (m.get_type() in COMMANDS and getattr(m, "command", None)
                  not in TELEMETRY_REQUESTS)]
    assert moving == []
    assert any(m.get_type() == "HEARTBEAT" for m in sent)
    # ... nor in the vehicle's tlog (what reached the autopilot)
    seen = [m for m in tlog_messages(result.out / "vehicle.tlog")
            if m.get_srcComponent() == 191 and (m.get_type() in TARGETS or m.get_type() in
                                                 ("SET_MODE",) or getattr(m, "command", None)
                                                 in (176, 400))]
    assert seen == []
    # but the pipeline ran: plans logged, intent texts sent, figures sent
    assert result.events_of("start")[0]["shadow"] is True
    plans = [p for p in result.events_of("plan") if p["status"] == "ok"]
    assert len(plans) > 100
    texts = [m.text for m in sent if m.get_type() == "STATUSTEXT"]
    assert texts and texts[0].startswith("Engaged: SHADOW, goal 1/1"), texts
    assert any(t.startswith(f"Avoid {HEAD_ON} head-on: stbd") for t in texts), texts
    assert {m.name for m in sent if m.get_type() == "NAMED_VALUE_FLOAT"} >= {"PAPF_CPA",
                                                                             "PAPF_GOAL"}
    # the comparison: analyze --shadow on the run's own logs
    out = tmp_path / "analysis"
    proc = subprocess.run([str(BIN / "papf-companion"), "analyze",
                           str(result.out / "companion.tlog"), "--events",
                           str(result.out / "events.jsonl"), "--shadow", "--out", str(out),
                           "--no-figures", "--no-progress"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    shadow = json.loads((out / "summary.json").read_text())["shadow"]
    assert shadow["sent"] == {}
    assert shadow["compared"] > 100
    # the boat held its course into the vessel while the service would have altered
    [turn] = [t for t in shadow["turn_aways"] if t["contact"] == str(HEAD_ON)]
    assert turn["service_turn_s"] is not None
    assert shadow["heading_diff_deg"]["max_abs"] >= 15.0
    assert "shadow:" in proc.stdout
