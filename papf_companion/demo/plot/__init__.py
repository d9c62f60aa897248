"""The demo's track figure: what the own ship did, framed on its voyage, judged by truth.

The frame is the own ship's voyage (its track, its goals, the obstacles near it, with a margin),
never a vessel's whole route: traffic that spans kilometres would otherwise squeeze the voyage
into a strip. On it: each closest approach as a line between the two nearest hull/outline points,
labelled with distance and time; collisions, near misses, failsafes, HOLD requests and the
vehicle's guided-timeout stops; the goals with their acceptance circles; and time labels placed
by distance travelled so they never pile up. The title says OK, or why the run failed.

The parts: `figure` (the figure and its title, in drawing order), `frame` (what the map
shows), `layers` (what is drawn and labelled on the map), `events` (the run's events worth a
marker), `panel` (the legend and numbers beside the map), `style` (colours, markers, sizes).
"""

import matplotlib

matplotlib.use("Agg")

from papf_companion.demo.plot.figure import plot_track, track_figure
from papf_companion.demo.plot.frame import frame_bounds
from papf_companion.demo.plot.panel import title_lines
from papf_companion.demo.plot.style import DPI

__all__ = ["DPI", "frame_bounds", "plot_track", "title_lines", "track_figure"]
