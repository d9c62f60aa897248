"""Downloading the autopilot's mission, sans-IO, with retries over a lossy link.

The MAVLink mission protocol as ArduPilot serves it: MISSION_REQUEST_LIST -> MISSION_COUNT,
then one MISSION_REQUEST_INT per item -> MISSION_ITEM_INT, then our MISSION_ACK. The
downloader asks for one item at a time and repeats its last request when the answer is late,
so a lost frame in either direction costs one timeout, not the download.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink import messages
from papf_companion.mavlink.codec import COMPANION_COMPONENT_ID, COMPANION_SYSTEM_ID

GLOBAL_FRAMES = frozenset({
    mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
})
"""Frames whose x/y are latitude/longitude (degE7 in MISSION_ITEM_INT, degrees in the
legacy MISSION_ITEM)."""


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One mission item in SI units. ``lat_deg``/``lon_deg`` are NaN for items without a
    global position (DO_ commands, local frames)."""

    seq: int
    frame: int
    command: int
    lat_deg: float
    lon_deg: float
    alt_m: float
    param1: float
    param2: float
    param3: float
    param4: float
    autocontinue: bool

    @classmethod
    def from_message(cls, msg: Any) -> MissionItem:
        """From MISSION_ITEM_INT (degE7) or the legacy MISSION_ITEM (float degrees)."""
        lat, lon = math.nan, math.nan
        if msg.frame in GLOBAL_FRAMES:
            scale = 1e-7 if msg.get_type() == "MISSION_ITEM_INT" else 1.0
            lat, lon = msg.x * scale, msg.y * scale
        return cls(int(msg.seq), int(msg.frame), int(msg.command), float(lat), float(lon),
                   float(msg.z), float(msg.param1), float(msg.param2), float(msg.param3),
                   float(msg.param4), bool(msg.autocontinue))

    @property
    def has_position(self) -> bool:
        return math.isfinite(self.lat_deg) and math.isfinite(self.lon_deg)


def waypoints(items: list[MissionItem]) -> list[MissionItem]:
    """The NAV_WAYPOINT items a boat should visit, in order.

    ArduPilot always returns its current home as item 0 of a download (it is not part of
    the uploaded plan), so seq 0 is skipped. A waypoint at lat = lon = 0 means "wherever the
    vehicle is when it gets there" to ArduPilot, not a place, and is skipped too.
    """
    return [item for item in items
            if item.command == mavlink.MAV_CMD_NAV_WAYPOINT and item.seq != 0
            and item.has_position and not (item.lat_deg == 0.0 and item.lon_deg == 0.0)]


def _result_name(result: int) -> str:
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(result)
    return entry.name if entry is not None else f"MAV_MISSION_RESULT {result}"


class MissionDownload:
    """One download of the mission (mission_type 0) from one autopilot component."""

    def __init__(self, target_system: int, target_component: int, *,
                 system_id: int = COMPANION_SYSTEM_ID,
                 component_id: int = COMPANION_COMPONENT_ID, timeout_s: float = 1.5,
                 retries: int = 5) -> None:
        if not math.isfinite(timeout_s) or timeout_s <= 0.0:
            raise ValueError(f"timeout_s must be a finite number > 0, got {timeout_s!r}")
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise ValueError(f"retries must be a whole number >= 0, got {retries!r}")
        self.target = (target_system, target_component)
        self.own = (system_id, component_id)
        self.timeout_s = float(timeout_s)
        self.retries = retries
        self.items: list[MissionItem] = []
        self.count: int | None = None
        self.done = False
        self.failed = False
        self.error = ""
        self._request: Any = None
        self._sent_s = 0.0
        self._sends = 0

    @property
    def active(self) -> bool:
        return self._request is not None

    def start(self, now_s: float) -> list[Any]:
        """Begin (or restart) the download."""
        self.items, self.count = [], None
        self.done, self.failed, self.error = False, False, ""
        return self._ask(messages.mission_request_list(*self.target), now_s)

    def _ask(self, request: Any, now_s: float) -> list[Any]:
        self._request, self._sent_s, self._sends = request, now_s, 1
        return [request]

    def _finish(self) -> list[Any]:
        self._request = None
        self.done = True
        return [messages.mission_ack(*self.target)]

    def _fail(self, error: str) -> list[Any]:
        self._request = None
        self.failed, self.error = True, error
        return []

    def _for_us(self, msg: Any) -> bool:
        if (msg.get_srcSystem(), msg.get_srcComponent()) != self.target:
            return False
        if getattr(msg, "mission_type", 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            return False
        return msg.target_system in (0, self.own[0]) and \
            msg.target_component in (0, self.own[1])

    def on_message(self, msg: Any, now_s: float) -> list[Any]:
        """Advance on MISSION_COUNT / MISSION_ITEM(_INT) / MISSION_ACK; what to send next."""
        kind = msg.get_type()
        if not self.active or kind not in ("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM",
                                           "MISSION_ACK") or not self._for_us(msg):
            return []
        if kind == "MISSION_ACK":
            # the vehicle ends a download it cannot serve with an error ack
            return self._fail(f"the vehicle refused the download: {_result_name(msg.type)}")
        if kind == "MISSION_COUNT":
            if self.count is not None:
                return []  # the answer to a repeated MISSION_REQUEST_LIST
            self.count = int(msg.count)
            if self.count == 0:
                return self._finish()
            return self._ask(messages.mission_request_int(*self.target, 0), now_s)
        if self.count is None or msg.seq != len(self.items):
            return []  # a duplicate answer to a repeated request
        try:
            item = MissionItem.from_message(msg)
        except (TypeError, ValueError) as exc:
            return self._fail(f"item {msg.seq} is malformed: {exc}")
        self.items.append(item)
        if len(self.items) >= self.count:
            return self._finish()
        return self._ask(messages.mission_request_int(*self.target, len(self.items)), now_s)

    def tick(self, now_s: float) -> list[Any]:
        """Repeat the last request once it is ``timeout_s`` late; give up after ``retries``."""
        if not self.active or now_s - self._sent_s < self.timeout_s:
            return []
        if self._sends > self.retries:
            what = "MISSION_COUNT" if self.count is None else \
                f"item {len(self.items)} of {self.count}"
            return self._fail(f"no {what} after {self._sends} requests "
                              f"{self.timeout_s:g} s apart")
        self._sends += 1
        self._sent_s = now_s
        return [self._request]
