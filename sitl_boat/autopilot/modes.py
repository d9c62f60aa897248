"""ArduRover's mode numbers and the per-mode properties the MAVLink surface exposes.

The numbers are ArduRover's ``Mode::Number`` (Rover/mode.h); ground stations map them to names
through pymavlink's ``mode_mapping_rover``, so they must match exactly.
"""

from __future__ import annotations

from enum import IntEnum


class Mode(IntEnum):
    """Rover custom_mode numbers."""

    MANUAL = 0
    ACRO = 1
    STEERING = 3
    HOLD = 4
    LOITER = 5
    FOLLOW = 6
    SIMPLE = 7
    DOCK = 8
    CIRCLE = 9
    AUTO = 10
    RTL = 11
    SMART_RTL = 12
    GUIDED = 15
    INITIALISING = 16


# Modes this simulator can enter. FOLLOW, DOCK and CIRCLE need libraries it does not emulate,
# so asking for them fails the way ArduRover fails a mode whose enter() returns false.
ENTERABLE = frozenset({
    Mode.MANUAL, Mode.ACRO, Mode.STEERING, Mode.HOLD, Mode.LOITER, Mode.SIMPLE,
    Mode.AUTO, Mode.RTL, Mode.SMART_RTL, Mode.GUIDED,
})

# Mode::is_autopilot_mode(): sets MAV_MODE_FLAG_GUIDED_ENABLED, sends NAV_CONTROLLER_OUTPUT.
AUTOPILOT_MODES = frozenset({
    Mode.LOITER, Mode.FOLLOW, Mode.DOCK, Mode.CIRCLE, Mode.AUTO, Mode.RTL, Mode.SMART_RTL,
    Mode.GUIDED,
})

# Mode::has_manual_input(): sets MAV_MODE_FLAG_MANUAL_INPUT_ENABLED. INITIALISING is in it
# because the real vehicle's boot heartbeats carry base_mode 65 (custom mode + manual input).
MANUAL_INPUT_MODES = frozenset({Mode.MANUAL, Mode.ACRO, Mode.STEERING, Mode.SIMPLE,
                                Mode.INITIALISING})

# Mode::attitude_stabilized() is false for these: no rate / attitude bits in SYS_STATUS.
UNSTABILISED_MODES = frozenset({Mode.MANUAL, Mode.HOLD, Mode.INITIALISING})

# Mode::requires_position() / requires_velocity() (Rover/mode.h). The base class says true for
# both; MANUAL and HOLD need neither, ACRO (a boat has no skid steering) and STEERING only a
# velocity. Mode::enter checks them only while armed ("allow switching to any mode if
# disarmed"); disarmed, a mode's own _enter decides (see Autopilot.set_mode). SIMPLE keeps the
# base class's answers. The arming checks use the same sets: AP_Arming_Rover::gps_checks skips
# the GPS and AHRS checks in a mode that needs neither.
POSITION_MODES = frozenset({
    Mode.LOITER, Mode.FOLLOW, Mode.SIMPLE, Mode.DOCK, Mode.CIRCLE, Mode.AUTO, Mode.RTL,
    Mode.SMART_RTL, Mode.GUIDED, Mode.INITIALISING,
})
VELOCITY_MODES = frozenset({Mode.ACRO, Mode.STEERING}) | POSITION_MODES

# Mode::allows_arming() is false for these: arming in them fails with "Mode not armable".
NOT_ARMABLE_MODES = frozenset({Mode.RTL, Mode.SMART_RTL})

def mode_name(number: int) -> str:
    """Upper-case name as ground stations print it, or ``MODE(n)`` for unknown numbers."""
    try:
        return Mode(number).name
    except ValueError:
        return f"MODE({number})"
