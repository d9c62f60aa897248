"""papf-companion: PAPF guidance for ArduPilot Rover boats, run on the companion computer."""

__version__ = "0.1.0"
