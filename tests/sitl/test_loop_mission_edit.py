"""A mission edited in the ground station mid-run is followed without a restart (lockstep).

The service takes its goals from the autopilot's mission (uploaded before it starts) and
steers; half-way to the first goal a ground-station client uploads a different mission. The
service sees MISSION_CURRENT.total change, downloads the mission again, says so in the ground
station and steers for the new goals, judged by the simulator's truth log.
"""

from __future__ import annotations

import subprocess
from typing import Any

import pymap3d
import pytest
import yaml
from sitl.limits import SPEEDUP
from sitl.test_loop_operations import ground_station, under_way, upload_mission
from sitl.test_sitl_boat_mission_edit import upload
from support.loop import SCENARIOS, run_loop, tlog_messages, wait_vehicle_time
from support.processes import SitlProcess

pytestmark = pytest.mark.sitl

NEW_GOALS = [(60.0, 110.0), (60.0, 220.0)]
"""Local ENU metres: not on the first mission (0, 150), (120, 250), (0, 350)."""


def test_mission_edited_mid_run_is_followed_without_a_restart(tmp_path) -> None:
    scenario = SCENARIOS / "ops_mission.yaml"
    data = yaml.safe_load(scenario.read_text())
    home, goals = data["home"], data["task"]["goals"]
    lat0, lon0 = home["lat_deg"], home["lon_deg"]
    offsets = []
    for x, y in NEW_GOALS:
        lat, lon, _ = pymap3d.enu2geodetic(x, y, 0.0, lat0, lon0, 0.0)
        offsets.append((float(lat) - lat0, float(lon) - lon0))

    def before(sitl: SitlProcess) -> None:
        upload_mission(sitl.port, home, goals)

    def editor(sitl: SitlProcess, service: subprocess.Popen[str]) -> dict[str, Any]:
        m = ground_station(sitl.port)
        try:
            t_s = wait_vehicle_time(m, under_way(m) + 10.0)
            texts = upload(m, (lat0, lon0), offsets)
        finally:
            m.close()
        return {"t_edit_s": t_s, "texts": texts}

    result = run_loop(tmp_path, scenario, speedup=SPEEDUP, max_wall_s=150.0, before=before,
                      during=editor, overrides={"goals": {"source": "mission",
                                                          "waypoints": []}})
    assert result.service_rc == 0, result.service_stderr
    assert "Flight plan received" in result.extra["texts"]
    t_edit = result.extra["t_edit_s"]
    # one run: started once, the link never lost
    assert len(result.events_of("start")) == 1
    assert not [e for e in result.events_of("link") if e.get("state") == "lost"]
    changed = [e for e in result.events_of("mission") if e.get("state") == "changed"]
    assert changed and "2 items (was 3)" in changed[0]["reason"], changed
    assert changed[0]["t_s"] >= t_edit
    done = [e for e in result.events_of("mission") if e.get("state") == "downloaded"]
    assert done[-1]["waypoints"] == 2 and len(done) >= 2
    planned = result.events_of("goals")[-1]["goals"]
    assert [(round(g["x_m"]), round(g["y_m"])) for g in planned] == \
        [(round(x), round(y)) for x, y in NEW_GOALS]
    # the boat went to the new goals, in order, after the edit (truth)
    after = [s for s in result.states if s["t_s"] >= t_edit]

    def first_at(x: float, y: float, radius: float) -> float | None:
        return next((s["t_s"] for s in after if (s["own"]["x_m"] - x) ** 2
                     + (s["own"]["y_m"] - y) ** 2 <= (radius + 1.0) ** 2), None)

    reached = [first_at(x, y, planned[i]["acceptance_radius_m"])
               for i, (x, y) in enumerate(NEW_GOALS)]
    assert None not in reached and reached[0] < reached[1], reached
    assert result.events_of("finished"), "the service finished the new mission"
    # the operator was told, in the ground station
    texts = [m.text for m in tlog_messages(result.out / "companion.tlog")
             if m.get_type() == "STATUSTEXT" and m.get_srcComponent() != 1]
    assert "Mission changed: reloading" in texts, texts
    assert texts.index("Mission changed: reloading") < texts.index("Mission reloaded: 2 goals")
