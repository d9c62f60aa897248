"""Noticing that the autopilot's mission changed while the service runs.

What ArduRover (4.5 to 4.7) lets a companion on another link see of a mission edited in the
ground station, from ArduPilot's source:

- MISSION_CURRENT, streamed on every link (SRn_EXT_STAT), carries ``total``: the number of
  items without home. An upload that changes the count shows there within one period.
- Nothing else reaches the companion: MISSION_COUNT/MISSION_ITEM_INT from the ground station
  are addressed to the autopilot (the routing does not forward them), and the autopilot's
  MISSION_ACK and its "Flight plan received" text go only to the link that uploaded
  (MissionItemProtocol_Waypoints::complete sends the text on that link). ArduPilot's MAVLink
  has no ``mission_id`` in MISSION_CURRENT (pymavlink's ardupilotmega and common dialects
  have seq, total, mission_state, mission_mode only), so an edit that keeps the count
  (a waypoint dragged) cannot be seen on the stream at all.

So :class:`MissionWatch` (pure; time is an argument) says "changed" when ``total`` differs from
the loaded mission, and asks for a re-download every ``recheck_s`` to catch same-count edits:
the caller downloads the mission again and passes the items to :meth:`MissionWatch.compare`,
which compares :func:`mission_checksum` with the loaded one.
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

RECHECK_S = 30.0
"""Default period of the same-count check (one mission download, a few messages)."""


@dataclass(frozen=True, slots=True)
class MissionChange:
    """The mission on the autopilot is no longer the one the service follows."""

    reason: str


def _quantised(value: float, scale: float) -> int:
    return 0 if not math.isfinite(value) else round(value * scale)


def mission_checksum(items: Sequence[Any]) -> int:
    """CRC-32 of the items after home, at the resolution they travel in (degE7, mm, 1e-4 of
    a parameter), so a mission downloaded twice gives the same number. Home (seq 0) is left
    out: ArduPilot rewrites it as the vehicle moves while disarmed."""
    crc = 0
    for item in items:
        if int(item.seq) == 0:
            continue
        packed = struct.pack(
            "<HHHqqqqqqq", int(item.seq), int(item.frame), int(item.command),
            _quantised(item.lat_deg, 1e7), _quantised(item.lon_deg, 1e7),
            _quantised(item.alt_m, 1e3), _quantised(item.param1, 1e4),
            _quantised(item.param2, 1e4), _quantised(item.param3, 1e4),
            _quantised(item.param4, 1e4))
        crc = zlib.crc32(packed, crc)
    return crc


class MissionWatch:
    """Feed it MISSION_CURRENT's ``total``; it says when the loaded mission is stale."""

    def __init__(self, recheck_s: float | None = RECHECK_S) -> None:
        if recheck_s is not None and not recheck_s > 0.0:
            raise ValueError("recheck_s must be > 0 s (or None for no same-count check)")
        self.recheck_s = recheck_s
        self.total: int | None = None
        """Items after home of the mission loaded (None: none loaded yet)."""
        self.checksum: int | None = None
        self._loaded_s: float | None = None
        self._pending = False

    def loaded(self, items: Sequence[Any], now_s: float) -> None:
        """A download finished: these items (home included, as downloaded) are followed."""
        self.total = sum(1 for it in items if int(it.seq) != 0)
        self.checksum = mission_checksum(items)
        self._loaded_s = now_s
        self._pending = False

    def on_mission_current(self, total: int, now_s: float) -> MissionChange | None:
        """MISSION_CURRENT.total (ArduPilot: items without home): a change once per edit."""
        if self.total is None or self._pending or int(total) == self.total:
            return None
        self._pending = True  # one report until the new mission is loaded
        return MissionChange(f"mission now has {int(total)} items (was {self.total})")

    def recheck_due(self, now_s: float) -> bool:
        """Whether to download the mission again to compare its contents."""
        if self.recheck_s is None or self._loaded_s is None or self._pending:
            return False
        return now_s - self._loaded_s >= self.recheck_s

    def compare(self, items: Sequence[Any], now_s: float) -> MissionChange | None:
        """The re-downloaded mission: a change if its contents differ (then it is loaded)."""
        old = self.checksum
        self.loaded(items, now_s)
        if old is None or self.checksum == old:
            return None
        return MissionChange("mission items changed")
