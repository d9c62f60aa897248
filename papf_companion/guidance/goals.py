"""The goal sequence: the waypoints in order, each reached within its acceptance radius."""

from __future__ import annotations

from collections.abc import Sequence

from papf_companion.planning import Goal
from papf_companion.planning.obstacles import ObstacleSet


class GoalQueue:
    """Waypoints in local ENU metres; the planner steers to `current` until it is reached."""

    def __init__(self, goals: Sequence[Goal]) -> None:
        self.goals: tuple[Goal, ...] = tuple(goals)
        self.index = 0
        self.reached_at_s: list[float] = []

    @property
    def current(self) -> Goal | None:
        return self.goals[self.index] if self.index < len(self.goals) else None

    @property
    def finished(self) -> bool:
        return bool(self.goals) and self.index >= len(self.goals)

    @property
    def is_last(self) -> bool:
        return self.index == len(self.goals) - 1

    def mark_reached(self, now_s: float) -> Goal | None:
        """Record the current goal as reached and move on; returns the next goal, if any."""
        if self.current is None:
            return None
        self.reached_at_s.append(now_s)
        self.index += 1
        return self.current


class GoalKeeper:
    """Which goals the boat has, where it is along them, and what is wrong with them.

    A new list replaces the queue, except the same list again (a mission re-downloaded after
    a reconnect), which keeps our place. A goal inside a charted obstacle (within the
    planner's goal clearance) is reported with the list, not refused: the planner then stops
    short of it and the failsafe says why.
    """

    def __init__(self, static: ObstacleSet, goal_clearance_m: float) -> None:
        self.static = static
        self.goal_clearance_m = goal_clearance_m
        self.queue: GoalQueue | None = None

    @property
    def current(self) -> Goal | None:
        return self.queue.current if self.queue is not None else None

    def set(self, goals: Sequence[Goal]) -> list[str] | None:
        """Take `goals`; returns the problems found (None: the same list, nothing changed)."""
        if self.queue is not None and tuple(goals) == self.queue.goals:
            return None
        self.queue = GoalQueue(goals)
        problems = []
        for i, g in enumerate(goals):
            hit = self.static.first_within(g.x_m, g.y_m, self.goal_clearance_m)
            if hit is not None:
                problems.append(f"goal {i} ({g.x_m:.1f}, {g.y_m:.1f}) is inside obstacle "
                                f"{self.static.names[hit]!r}")
        return problems
