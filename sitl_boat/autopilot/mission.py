"""Mission storage and the MAVLink mission protocol (upload, download, clear, set current).

Follows ArduPilot's MissionItemProtocol: item 0 is home (a download always returns the current
home there); an upload is driven by the vehicle with MISSION_REQUEST (ArduPilot still asks with
the legacy message and accepts MISSION_ITEM_INT or MISSION_ITEM in reply) and ends with one
MISSION_ACK; MISSION_REQUEST_INT is answered with MISSION_ITEM_INT and the legacy
MISSION_REQUEST with MISSION_ITEM. Only the mission (type 0) is stored; fence and rally lists
report zero items and refuse uploads. Times are simulated seconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

MISSION_TYPE_MISSION = 0
MISSION_TYPE_ALL = 255

# MAV_MISSION_RESULT
ACCEPTED = 0
ERROR = 1
UNSUPPORTED = 3
NO_SPACE = 4
INVALID_PARAM5_X = 11
INVALID_PARAM6_Y = 12
INVALID_SEQUENCE = 13
DENIED = 14
OPERATION_CANCELLED = 15

MAX_ITEMS = 700
UPLOAD_TIMEOUT_S = 8.0
"""ArduPilot's upload_timeout_ms: an upload with no item for this long is cancelled."""

GLOBAL_FRAMES = frozenset({0, 3, 5, 6, 10, 11})
FLOAT_LATLON_FRAMES = frozenset({0, 3, 10})

# MAV_CMD values the autopilot acts on in AUTO
NAV_WAYPOINT = 16
NAV_LOITER_UNLIM = 17
NAV_RETURN_TO_LAUNCH = 20
DO_CHANGE_SPEED = 178
NAV_COMMANDS_WITH_LOCATION = frozenset({NAV_WAYPOINT, NAV_LOITER_UNLIM, 18, 19, 21, 31})


@dataclass(frozen=True, slots=True)
class MissionItem:
    """A stored mission item in MISSION_ITEM_INT form (x/y are degE7 for global frames)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float

    @classmethod
    def from_message(cls, msg: Any) -> MissionItem:
        """From MISSION_ITEM_INT, or MISSION_ITEM (float degrees converted to degE7)."""
        x, y = msg.x, msg.y
        if msg.get_type() == "MISSION_ITEM":
            if msg.frame in FLOAT_LATLON_FRAMES or msg.frame in GLOBAL_FRAMES:
                x, y = round(msg.x * 1e7), round(msg.y * 1e7)
            else:
                x, y = round(msg.x * 1e4), round(msg.y * 1e4)
        return cls(msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue,
                   msg.param1, msg.param2, msg.param3, msg.param4, int(x), int(y), msg.z)

    def to_item_int(self, target_system: int, target_component: int
                    ) -> mavlink.MAVLink_mission_item_int_message:
        return mavlink.MAVLink_mission_item_int_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4, self.x,
            self.y, self.z, MISSION_TYPE_MISSION)

    def to_item_float(self, target_system: int, target_component: int
                      ) -> mavlink.MAVLink_mission_item_message:
        scale = 1e-7 if self.frame in GLOBAL_FRAMES else 1e-4
        return mavlink.MAVLink_mission_item_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4,
            self.x * scale, self.y * scale, self.z, MISSION_TYPE_MISSION)

    @property
    def has_location(self) -> bool:
        return self.command in NAV_COMMANDS_WITH_LOCATION


def validate_item(item: MissionItem) -> int:
    """MAV_MISSION_RESULT for one uploaded item."""
    values = (item.param1, item.param2, item.param3, item.param4, item.z)
    if not all(math.isfinite(v) for v in values if v is not None):
        return ERROR
    if item.has_location and item.frame in GLOBAL_FRAMES:
        if abs(item.x) > 900_000_000:
            return INVALID_PARAM5_X
        if abs(item.y) > 1_800_000_000:
            return INVALID_PARAM6_Y
    return ACCEPTED


@dataclass(slots=True)
class _Upload:
    link: int
    sysid: int
    compid: int
    count: int
    next_seq: int
    items: list[MissionItem]
    last_rx_s: float


Send = Callable[[int, Any], None]


class MissionProtocol:
    """The stored mission plus the state machine that uploads and downloads it."""

    def __init__(self, home_item: Callable[[], MissionItem], send: Send,
                 on_changed: Callable[[], None], statustext: Callable[[int, str], None]) -> None:
        self._home_item = home_item
        self._send = send
        self._on_changed = on_changed
        self._statustext = statustext
        self.items: list[MissionItem] = []  # index 0 is the stored home placeholder
        self.current_seq = 0
        self._upload: _Upload | None = None
        self._warned_request = False
        self._warned_item = False

    # -- queries ----------------------------------------------------------------------------
    @property
    def count(self) -> int:
        """Number of items including home (ArduPilot's num_commands)."""
        return max(len(self.items), 1)

    def item(self, seq: int) -> MissionItem | None:
        if seq == 0:
            return replace(self._home_item(), seq=0, current=0)
        if 0 < seq < len(self.items):
            return self.items[seq]
        return None

    @property
    def receiving(self) -> bool:
        return self._upload is not None

    # -- helpers ------------------------------------------------------------------------------
    def _ack(self, link: int, msg: Any, result: int, mission_type: int = 0) -> None:
        self._send(link, mavlink.MAVLink_mission_ack_message(
            msg.get_srcSystem(), msg.get_srcComponent(), result, mission_type))

    def _request(self, up: _Upload) -> None:
        self._send(up.link, mavlink.MAVLink_mission_request_message(
            up.sysid, up.compid, up.next_seq, MISSION_TYPE_MISSION))

    def _cancel_allowed(self, link: int, msg: Any) -> bool:
        up = self._upload
        if up is None:
            return True
        if (msg.get_srcSystem(), msg.get_srcComponent()) != (up.sysid, up.compid):
            self._ack(link, msg, DENIED)
            return False
        self._upload = None
        return True

    # -- message handlers -----------------------------------------------------------------
    def handle_count(self, msg: Any, link: int, now_s: float) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type != MISSION_TYPE_MISSION:
            self._ack(link, msg, UNSUPPORTED, mission_type)
            return
        if not self._cancel_allowed(link, msg):
            return
        if msg.count > MAX_ITEMS:
            self._ack(link, msg, NO_SPACE)
            self._statustext(4, f"Only {MAX_ITEMS} items are supported")
            return
        up = _Upload(link, msg.get_srcSystem(), msg.get_srcComponent(), msg.count, 0, [],
                     now_s)
        if msg.count == 0:
            self._finish(up, msg)
            return
        self._upload = up
        self._request(up)

    def handle_item(self, msg: Any, link: int, now_s: float) -> bool:
        """MISSION_ITEM(_INT) during an upload; False if no upload is in progress."""
        up = self._upload
        if up is None:
            return False
        if getattr(msg, "mission_type", 0) != MISSION_TYPE_MISSION:
            self._ack(link, msg, UNSUPPORTED, msg.mission_type)
            return True
        if msg.get_type() == "MISSION_ITEM" and not self._warned_item:
            self._warned_item = True
            self._statustext(4, "got MISSION_ITEM; GCS should send MISSION_ITEM_INT")
        if msg.seq != up.next_seq:
            self._ack(link, msg, INVALID_SEQUENCE)
            return True
        if (msg.get_srcSystem(), msg.get_srcComponent()) != (up.sysid, up.compid):
            self._ack(link, msg, DENIED)
            return True
        item = MissionItem.from_message(msg)
        result = validate_item(item)
        if result != ACCEPTED:
            self._upload = None
            self._ack(link, msg, result)
            return True
        up.items.append(item)
        up.next_seq += 1
        up.last_rx_s = now_s
        if up.next_seq >= up.count:
            self._finish(up, msg)
        else:
            self._request(up)
        return True

    def _finish(self, up: _Upload, msg: Any) -> None:
        self._upload = None
        self.items = up.items
        self.current_seq = 1 if len(self.items) > 1 else 0
        self._ack(up.link, msg, ACCEPTED)
        if up.count:
            # MissionItemProtocol_Waypoints::complete: only the uploading link hears it; the
            # others see the change in MISSION_CURRENT.total
            self._send(up.link, mavlink.MAVLink_statustext_message(6, b"Flight plan received"))
        self._on_changed()

    def handle_request_list(self, msg: Any, link: int) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        if self._upload is not None and mission_type == MISSION_TYPE_MISSION:
            self._ack(link, msg, DENIED, mission_type)
            return
        count = self.count if mission_type == MISSION_TYPE_MISSION else 0
        self._send(link, mavlink.MAVLink_mission_count_message(
            msg.get_srcSystem(), msg.get_srcComponent(), count, mission_type))

    def handle_request(self, msg: Any, link: int) -> None:
        """MISSION_REQUEST_INT -> MISSION_ITEM_INT; legacy MISSION_REQUEST -> MISSION_ITEM."""
        mission_type = getattr(msg, "mission_type", 0)
        legacy = msg.get_type() == "MISSION_REQUEST"
        if self._upload is not None and not legacy:
            self._ack(link, msg, DENIED, mission_type)
            return
        item = self.item(msg.seq) if mission_type == MISSION_TYPE_MISSION else None
        if item is None:
            if mission_type == MISSION_TYPE_MISSION:
                self._send(link, mavlink.MAVLink_mission_count_message(
                    msg.get_srcSystem(), msg.get_srcComponent(), self.count, mission_type))
            self._ack(link, msg, INVALID_SEQUENCE, mission_type)
            return
        sysid, compid = msg.get_srcSystem(), msg.get_srcComponent()
        if legacy:
            if not self._warned_request:
                self._warned_request = True
                self._statustext(4, "got MISSION_REQUEST; use MISSION_REQUEST_INT!")
            self._send(link, item.to_item_float(sysid, compid))
        else:
            self._send(link, item.to_item_int(sysid, compid))

    def handle_clear_all(self, msg: Any, link: int) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type not in (MISSION_TYPE_MISSION, MISSION_TYPE_ALL):
            self._ack(link, msg, ACCEPTED, mission_type)
            return
        if not self._cancel_allowed(link, msg):
            return
        self.items = []
        self.current_seq = 0
        self._ack(link, msg, ACCEPTED, mission_type)
        self._on_changed()

    def set_current(self, seq: int) -> bool:
        if 0 < seq < len(self.items):
            self.current_seq = seq
            return True
        return False

    def update(self, now_s: float) -> None:
        """Cancel a stalled upload (ArduPilot sends OPERATION_CANCELLED)."""
        up = self._upload
        if up is not None and now_s - up.last_rx_s > UPLOAD_TIMEOUT_S:
            self._upload = None
            self._send(up.link, mavlink.MAVLink_mission_ack_message(
                up.sysid, up.compid, OPERATION_CANCELLED, MISSION_TYPE_MISSION))
