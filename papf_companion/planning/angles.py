"""Angle helpers. All planner angles are ENU: radians counter-clockwise from east (+x)."""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to (-pi, pi], the convention for every angle difference."""
    wrapped = math.fmod(angle_rad + math.pi, TWO_PI)
    if wrapped <= 0.0:
        wrapped += TWO_PI
    return wrapped - math.pi


def wrap_pi_array(angle_rad: np.ndarray) -> np.ndarray:
    """Vectorised `wrap_pi`: result in (-pi, pi]."""
    return math.pi - np.mod(math.pi - angle_rad, TWO_PI)
