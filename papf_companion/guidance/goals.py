"""The goal sequence: the waypoints in order, each reached within its acceptance radius."""

from __future__ import annotations

from collections.abc import Sequence

from papf_companion.planning import Goal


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
