"""The track figure's look: colours, event markers, sizes, and what is drawn at all.

One place, so the map and the legend beside it cannot disagree about a colour or a marker.
"""

APPROACH_DRAWN_WITHIN_M = 100.0
"""Closest approaches farther than this are listed beside the map but not drawn on it."""
MAP_HEIGHT_IN = 8.6
PANEL_WIDTH_IN = 3.6
DPI = 110

OWN = "#1f5fa8"
VESSEL_COLOURS = ("#d62728", "#8e44ad", "#e67e22", "#16a085", "#8c564b")
LAND, LAND_EDGE = "#d8c48f", "#6b5a2e"
GOAL = "#2ca02c"
MARKS = {
    "collision": ("X", "#c0392b", 13, "collision"),
    "near_miss": ("^", "#e67e22", 10, "near miss"),
    "failsafe": ("D", "#c2185b", 9, "failsafe"),
    "hold": ("s", "#222222", 8, "HOLD requested"),
    "guided_timeout": ("v", "#7f4f24", 8, "vehicle stop: no guided target"),
}
