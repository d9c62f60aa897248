"""Angle wrapping for the analysis, in the project's convention: results in (-pi, pi].

The planner has the same functions, but importing anything from `papf_companion.planning` loads
the whole planner and shapely, which a log without obstacles never needs; `atan2(sin, cos)`
is the wrap numpy and the math module already give.
"""

from __future__ import annotations

import math

import numpy as np


def wrap_pi(angle_rad: float) -> float:
    """An angle or angle difference wrapped to (-pi, pi]."""
    return math.atan2(math.sin(angle_rad), math.cos(angle_rad))


def wrap_pi_array(angle_rad: np.ndarray) -> np.ndarray:
    """Vectorised `wrap_pi`."""
    a = np.asarray(angle_rad, dtype=float)
    return np.arctan2(np.sin(a), np.cos(a))
