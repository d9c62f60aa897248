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


def enu_to_compass_rad(heading_enu_rad: float) -> float:
    """ENU yaw (CCW from east) -> compass heading (clockwise from north) in [0, 2pi)."""
    return (math.pi / 2.0 - heading_enu_rad) % TWO_PI


def compass_to_enu_rad(heading_compass_rad: float) -> float:
    """Compass heading (clockwise from north) -> ENU yaw in (-pi, pi]."""
    return wrap_pi(math.pi / 2.0 - heading_compass_rad)
