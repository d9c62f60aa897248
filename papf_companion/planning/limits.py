"""Angle limit (eqs 5-7) and velocity adjustment (Algorithm 1): the vehicle's dynamics."""

from __future__ import annotations

from enum import StrEnum

from papf_companion.planning.angles import wrap_pi


class SpeedBand(StrEnum):
    """Algorithm 1's three bands of the ideal turn."""

    ACCELERATE = "accelerate"  # |turn| <= theta1: straightway, accelerate to V_max
    REGRESS = "regress"  # theta1 < |turn| <= theta2: cornering, return to V_c
    DECELERATE = "decelerate"  # theta2 < |turn|: turning round, slow to V_min
    CONSTANT = "constant"  # velocity adjustment off: V_c throughout


def ideal_turn(heading_ideal_rad: float, heading_rad: float) -> float:
    """Eq 6: the ideal turn, wrapped to (-pi, pi]."""
    return wrap_pi(heading_ideal_rad - heading_rad)


def angle_limit(turn_ideal_rad: float, max_turn_rad: float) -> float:
    """Eq 7a: saturate the ideal turn to +/- the per-step limit (eq 5b: r_max * dt)."""
    return max(-max_turn_rad, min(max_turn_rad, turn_ideal_rad))


def speed_band(turn_ideal_rad: float, theta1_rad: float, theta2_rad: float) -> SpeedBand:
    """Algorithm 1's band for the magnitude of the ideal turn (0..pi)."""
    turn = abs(turn_ideal_rad)
    if turn <= theta1_rad:
        return SpeedBand.ACCELERATE
    if turn <= theta2_rad:
        return SpeedBand.REGRESS
    return SpeedBand.DECELERATE


def velocity_adjustment(
    speed_mps: float,
    band: SpeedBand,
    v_min_mps: float,
    v_c_mps: float,
    v_max_mps: float,
    accel_mps2: float,
    decel_mps2: float,
    dt_s: float,
) -> float:
    """Algorithm 1: move the speed toward the band's target within the accel/decel limits."""
    if band == SpeedBand.ACCELERATE:
        target = v_max_mps
    elif band == SpeedBand.DECELERATE:
        target = v_min_mps
    elif band == SpeedBand.REGRESS or band == SpeedBand.CONSTANT:
        target = v_c_mps
    else:
        raise KeyError(band)
    if target > speed_mps:
        return min(target, speed_mps + accel_mps2 * dt_s)
    return max(target, speed_mps - decel_mps2 * dt_s)
