"""sitl_boat: a boat simulator that speaks MAVLink the way ArduRover does.

It shares nothing with papf_companion but MAVLink (a test enforces that it imports nothing
from it), so the companion service cannot tell it from a real autopilot.
"""

__version__ = "0.1.0"
