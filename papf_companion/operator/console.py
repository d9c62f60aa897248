"""The console progress line of `papf-companion run`, kept truthful.

Two ways it used to lie: while the service waited for a link it printed nothing (so a stale
line stood for the state), and after an autopilot reboot the vehicle clock started again near
zero, so "five vehicle seconds since the last line" stayed false and the line froze.
:class:`ConsoleLine` prints on vehicle time while the link is up (every ``every_vehicle_s``,
starting over when the vehicle clock goes back), "no link" on wall time while it is down, and
at once on every link change. Pure: both clocks are arguments.
"""

from __future__ import annotations

from typing import Any

EVERY_VEHICLE_S = 5.0
NO_LINK_EVERY_WALL_S = 5.0
CLOCK_BACK_S = 1.0
"""The vehicle clock going back by more than this is a reboot (or a new vehicle)."""


def status_line(st: Any) -> str:
    """One line from a ServiceStatus."""
    if not st.link_up:
        return (f"t={st.t_s:7.1f}s no link (waiting for the autopilot) goal "
                f"{st.goals_reached}/{st.goals_total}")
    return (f"t={st.t_s:7.1f}s mode={st.mode or '?':<8} "
            f"{_doing(st)} goal {st.goals_reached}/"
            f"{st.goals_total} pos=({st.x_m:7.1f},{st.y_m:7.1f}) v={st.speed_mps:4.2f} "
            f"contacts={st.contacts} {st.failsafe}").rstrip()


def _doing(st: Any) -> str:
    if not st.engaged:
        return "idle   "
    return "SHADOW " if getattr(st, "shadow", False) else "GUIDING"


class ConsoleLine:
    """``update(status, wall_s)`` returns the line to print now, or None."""

    def __init__(self, every_vehicle_s: float = EVERY_VEHICLE_S,
                 no_link_every_wall_s: float = NO_LINK_EVERY_WALL_S) -> None:
        self.every_vehicle_s = every_vehicle_s
        self.no_link_every_wall_s = no_link_every_wall_s
        self._link_up: bool | None = None
        self._last_vehicle_s: float | None = None
        self._last_wall_s: float | None = None

    def update(self, st: Any, wall_s: float) -> str | None:
        changed = st.link_up != self._link_up
        self._link_up = bool(st.link_up)
        if not st.link_up:
            self._last_vehicle_s = None
            if changed or self._last_wall_s is None or \
                    wall_s - self._last_wall_s >= self.no_link_every_wall_s:
                self._last_wall_s = wall_s
                return status_line(st)
            return None
        last = self._last_vehicle_s
        due = changed or last is None or st.t_s < last - CLOCK_BACK_S or \
            st.t_s - last >= self.every_vehicle_s
        if not due:
            return None
        self._last_vehicle_s = st.t_s
        self._last_wall_s = wall_s
        return status_line(st)
