"""World and autopilot advanced together one physics frame at a time, without any I/O.

The heart of a frame (sensors -> autopilot -> world), kept apart from the main loop
(sitl_boat.sim) so tests can step a boat with no sockets and no clock.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from sitl_boat.autopilot import Autopilot, Outgoing
from sitl_boat.world import World

AIS_POLL_PERIOD_S = 0.1


class Stepper:
    """World + autopilot advanced together, one physics frame at a time, without any I/O.

    ``frame()`` returns the messages the autopilot queued during the frame; the Simulation
    sends them, tests read them.
    """

    def __init__(self, world: World, autopilot: Autopilot, dt_s: float) -> None:
        self.world = world
        self.autopilot = autopilot
        self.dt_s = dt_s
        self._last_gps_time: float | None = None
        self._next_ais_s = 0.0
        self.on_ais: Callable[[list[Any], float], None] | None = None
        """Also given every batch of AIS reports (the NMEA output)."""
        autopilot.params.subscribe(self._on_param)

    def _on_param(self, name: str, value: float) -> None:
        """SIM_GPS_LOCK_S moves the world's GPS lock (only while it has not locked yet)."""
        if name == "SIM_GPS_LOCK_S":
            self.world.set_gps_lock_time(value)

    @property
    def time_s(self) -> float:
        return self.world.time_s

    def frame(self) -> list[Outgoing]:
        """Sensors -> autopilot -> world for one frame; the autopilot's output."""
        world, ap = self.world, self.autopilot
        now = world.time_s
        gps = world.gps()
        new_gps = gps if gps.time_s != self._last_gps_time else None
        self._last_gps_time = gps.time_s
        ap.update_sensors(now, world.compass_heading_rad(), world.state.yaw_rate_radps,
                          new_gps, throttle=world.actuators.throttle)
        if now >= self._next_ais_s:
            self._next_ais_s = now + AIS_POLL_PERIOD_S
            reports = world.ais_reports()
            ap.ingest_ais(reports, now)
            if reports and self.on_ais is not None:
                self.on_ais(reports, now)
        target = ap.step(now)
        out = ap.take_outgoing()
        world.step(target, self.dt_s)
        return out
