"""What the service is doing, for progress displays and the final summary."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any


@dataclass
class ServiceStatus:
    t_s: float = 0.0
    link_up: bool = False
    mode: str | None = None
    armed: bool | None = None
    engaged: bool = False
    goal_index: int = 0
    goals_total: int = 0
    goals_reached: int = 0
    finished: bool = False
    x_m: float = math.nan
    y_m: float = math.nan
    speed_mps: float = math.nan
    planner_status: str = ""
    failsafe: str = ""
    contacts: int = 0
    failsafe_events: list[dict[str, Any]] = field(default_factory=list)
    cycles: int = 0
    shadow: bool = False
    """Shadow mode: `engaged` means planning, nothing is commanded."""
