"""ArduRover emulation over MAVLink, sans-IO: messages and sensor samples in, messages out.

See :class:`sitl_boat.autopilot.core.Autopilot`; docs/sitl_boat.md lists the surface.
"""

from sitl_boat.autopilot.codec import MavCodec
from sitl_boat.autopilot.core import Autopilot, Outgoing
from sitl_boat.autopilot.modes import Mode
from sitl_boat.autopilot.params import ParamError, ParamSpec, ParamType

__all__ = ["Autopilot", "MavCodec", "Mode", "Outgoing", "ParamError", "ParamSpec", "ParamType"]
