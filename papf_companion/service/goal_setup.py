"""Where the boat is to go, and in which frame: the local origin (configured, or from the
first fix, HOME_POSITION or the mission), the goals (from the config or the autopilot's
mission, downloaded on link-up and again when asked), and the chart logged in that frame.
Pure; what it learns is logged into the outbox.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import shapely

from papf_companion.geodesy import LocalFrame
from papf_companion.guidance.commanding import Commander
from papf_companion.guidance.goals import GoalKeeper
from papf_companion.guidance.outputs import Outbox
from papf_companion.guidance.steering import Steering
from papf_companion.mavlink.mission import MissionDownload, waypoints
from papf_companion.planning import Goal
from papf_companion.service.config import ServiceConfig, waypoint_local
from papf_companion.service.sensing import Sensing
from papf_companion.service.status import ServiceStatus

CHART_EVENT_MAX_VERTICES = 20_000
"""Above this many outline vertices the `chart` event gives counts and bounds only."""


class GoalSetup:
    def __init__(self, cfg: ServiceConfig, out: Outbox, sensing: Sensing, goals: GoalKeeper,
                 steering: Steering, commander: Commander, status: ServiceStatus) -> None:
        self.cfg = cfg
        self.out = out
        self.sensing = sensing
        self.goals = goals
        self.steering = steering
        self.commander = commander
        self.status = status
        self.mission: MissionDownload | None = None
        self._reason = ""
        self.on_downloaded: Callable[[list[Any], int, float], None] | None = None
        """Called with the items (home included), the waypoint count and the time when a
        download finishes (the core's mission watch)."""
        self.query_range_m: float | None = None
        """The planner's chart query range, for the `chart` event (set by the core)."""

    @property
    def downloading(self) -> bool:
        m = self.mission
        return m is not None and not m.done and not m.failed

    def config_goals(self, now_s: float) -> None:
        frame = self.sensing.frame
        if self.cfg.goals.source == "config" and frame is not None:
            self.set_goals([Goal(*waypoint_local(w, frame), w.acceptance_radius_m)
                            for w in self.cfg.goals.waypoints], now_s)

    def set_goals(self, goals: list[Goal], now_s: float) -> None:
        problems = self.goals.set(goals)
        if problems is None:
            return  # the same mission again (a re-download after a reconnect): keep our place
        st = self.status
        st.goals_total, st.goal_index, st.goals_reached, st.finished = len(goals), 0, 0, False
        self.steering.reset_memory()
        self.out.log(now_s, "goals", goals=[{"x_m": g.x_m, "y_m": g.y_m,
                                             "acceptance_radius_m": g.acceptance_radius_m}
                                            for g in goals], problems=problems)

    def origin_from(self, lat_deg: float, lon_deg: float, why: str, now_s: float) -> None:
        """The first usable position fixes the local frame (unless the config did)."""
        if self.sensing.frame is not None:
            return
        self.sensing.start(LocalFrame(lat_deg, lon_deg))
        self.out.log(now_s, "origin", lat_deg=lat_deg, lon_deg=lon_deg, source=why)
        self.config_goals(now_s)
        self.log_chart(now_s)

    def log_chart(self, now_s: float) -> None:
        """The `chart` event: every outline in lat/lon, unless the chart has more than
        CHART_EVENT_MAX_VERTICES vertices (a real chart's thousands of features would make
        one line of many megabytes): then its counts and lat/lon bounds only."""
        frame = self.sensing.frame
        if frame is None:
            return
        chart = self.cfg.chart
        vertices = sum(len(p.exterior.coords) for p in chart.polygons)
        obstacles = []
        summary: dict[str, Any] = {"obstacle_count": len(chart.polygons),
                                   "vertex_count": vertices}
        if vertices <= CHART_EVENT_MAX_VERTICES:
            for name, poly in zip(chart.names, chart.polygons, strict=True):
                ring = [frame.to_geodetic(x, y) for x, y in poly.exterior.coords]
                obstacles.append({"name": name, "polygon_ll": [[round(a, 8), round(b, 8)]
                                                                 for a, b in ring]})
        else:
            x0, y0, x1, y1 = shapely.total_bounds(list(chart.polygons))
            corners = [frame.to_geodetic(x, y) for x in (x0, x1) for y in (y0, y1)]
            lats, lons = [c[0] for c in corners], [c[1] for c in corners]
            summary.update(outlines_omitted=True,
                           bounds_ll=[[round(min(lats), 8), round(min(lons), 8)],
                                      [round(max(lats), 8), round(max(lons), 8)]])
        self.out.log(now_s, "chart", obstacles=obstacles, margin_m=chart.margin_m,
                     safety_margin_m=self.steering.moving.safety_margin_m, **summary,
                     warnings=list(chart.warnings), query_range_m=self.query_range_m)

    # --- the autopilot's mission ----------------------------------------------------------
    def request_mission(self, now_s: float, reason: str = "") -> None:
        """`reason` goes in the `mission` records ("recheck": the periodic comparison,
        "changed": the autopilot said so; "" the link came up)."""
        target = self.commander.target
        if target is None:
            return
        self._reason = reason
        conn = self.cfg.connection
        self.mission = MissionDownload(*target, system_id=conn.source_system,
                                       component_id=conn.source_component)
        self.out.send_all(self.mission.start(now_s))
        self.out.log(now_s, "mission", state="downloading", reason=reason)

    def on_message(self, msg: Any, now_s: float) -> None:
        if self.mission is not None and self.downloading:
            self.out.send_all(self.mission.on_message(msg, now_s))
            self._check_mission(now_s)

    def tick(self, now_s: float) -> None:
        if self.mission is not None and self.downloading:
            self.out.send_all(self.mission.tick(now_s))
            self._check_mission(now_s)

    def _check_mission(self, now_s: float) -> None:
        m = self.mission
        if m is None:
            return
        if m.failed:
            self.out.log(now_s, "mission", state="failed", error=m.error)
            return
        if not m.done:
            return
        items = waypoints(m.items)
        if self.sensing.frame is None and items:
            self.origin_from(items[0].lat_deg, items[0].lon_deg, "mission", now_s)
        frame = self.sensing.frame
        assert frame is not None
        goals = []
        for item in items:
            x, y = frame.to_local(item.lat_deg, item.lon_deg)
            radius = item.param2 if item.param2 > 0 else self.cfg.goals.acceptance_radius_m
            goals.append(Goal(x, y, radius))
        self.out.log(now_s, "mission", state="downloaded", items=len(m.items),
                     waypoints=len(goals), reason=self._reason)
        self.set_goals(goals, now_s)
        if self.on_downloaded is not None:
            self.on_downloaded(list(m.items), len(goals), now_s)
