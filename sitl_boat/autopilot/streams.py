"""Per-link telemetry scheduling: ArduPilot's stream groups, SRn_ rates and message intervals.

Each link (MAVLink channel) has its own rates, as each serial port has on an autopilot: group
rates come from that channel's SRn_ parameters and REQUEST_DATA_STREAM; SET_MESSAGE_INTERVAL
overrides single messages. All times are simulated seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

# MAVLink message ids used in the stream groups
HEARTBEAT = 0
SYS_STATUS = 1
SYSTEM_TIME = 2
GPS_RAW_INT = 24
GPS_GLOBAL_ORIGIN = 49
ATTITUDE = 30
LOCAL_POSITION_NED = 32
GLOBAL_POSITION_INT = 33
MISSION_CURRENT = 42
NAV_CONTROLLER_OUTPUT = 62
VFR_HUD = 74
POSITION_TARGET_GLOBAL_INT = 87
AUTOPILOT_VERSION = 148
EKF_STATUS_REPORT = 193
HOME_POSITION = 242
AIS_VESSEL = 301

# Stream groups (STREAM_*_msgs in Rover/GCS_Mavlink.cpp), restricted to what is emulated, keyed
# by the SRn_ parameter suffix.
GROUPS: dict[str, tuple[int, ...]] = {
    "RAW_SENS": (),
    "EXT_STAT": (SYS_STATUS, MISSION_CURRENT, GPS_RAW_INT, NAV_CONTROLLER_OUTPUT,
                 POSITION_TARGET_GLOBAL_INT),
    "RC_CHAN": (),
    "RAW_CTRL": (),
    "POSITION": (GLOBAL_POSITION_INT, LOCAL_POSITION_NED),
    "EXTRA1": (ATTITUDE,),
    "EXTRA2": (VFR_HUD,),
    "EXTRA3": (SYSTEM_TIME, EKF_STATUS_REPORT),
    "PARAMS": (),
    "ADSB": (AIS_VESSEL,),
}
GROUP_OF: dict[int, str] = {msg: group for group, msgs in GROUPS.items() for msg in msgs}

# MAV_DATA_STREAM ids -> group (ADSB and PARAMS have none; STREAM_ALL = 0 sets the groups
# before PARAMS in ArduPilot's order, so it never switches AIS on).
DATA_STREAM_GROUPS: dict[int, tuple[str, ...]] = {
    0: ("RAW_SENS", "EXT_STAT", "RC_CHAN", "RAW_CTRL", "POSITION", "EXTRA1", "EXTRA2",
        "EXTRA3"),
    1: ("RAW_SENS",), 2: ("EXT_STAT",), 3: ("RC_CHAN",), 4: ("RAW_CTRL",), 6: ("POSITION",),
    10: ("EXTRA1",), 11: ("EXTRA2",), 12: ("EXTRA3",),
}

# Messages that SET_MESSAGE_INTERVAL / REQUEST_MESSAGE know (others are DENIED / FAILED).
SCHEDULABLE = frozenset({HEARTBEAT, *GROUP_OF, HOME_POSITION, GPS_GLOBAL_ORIGIN})
REQUESTABLE = SCHEDULABLE | {AUTOPILOT_VERSION}

MAX_RATE_HZ = 50.0


@dataclass
class LinkStreams:
    """Stream rates and due times of one link."""

    channel: int
    group_rate_hz: dict[str, float]
    overrides_s: dict[int, float | None] = field(default_factory=dict)
    next_due_s: dict[int, float] = field(default_factory=dict)
    intervals_s: dict[int, float] = field(default_factory=dict)
    _earliest_due_s: float = field(default=-math.inf, init=False, repr=False, compare=False)
    """The soonest due time of any message (-inf: not known, look at each): most frames send
    nothing, and one comparison tells."""

    def __post_init__(self) -> None:
        self.recompute()

    def default_interval_s(self, msg_id: int) -> float | None:
        if msg_id == HEARTBEAT:
            return 1.0
        group = GROUP_OF.get(msg_id)
        if group is None:
            return None
        rate = min(self.group_rate_hz.get(group, 0.0), MAX_RATE_HZ)
        return 1.0 / rate if rate > 0.0 else None

    def interval_s(self, msg_id: int) -> float | None:
        if msg_id in self.overrides_s:
            return self.overrides_s[msg_id]
        return self.default_interval_s(msg_id)

    def recompute(self) -> None:
        """Rebuild the active interval table after a rate change."""
        ids = {HEARTBEAT, *GROUP_OF, *self.overrides_s}
        intervals: dict[int, float] = {}
        for msg_id in ids:
            interval = self.interval_s(msg_id)
            if interval is not None:
                intervals[msg_id] = interval
        for msg_id in list(self.next_due_s):
            if msg_id not in intervals:
                del self.next_due_s[msg_id]
        self.intervals_s = intervals
        self._earliest_due_s = -math.inf

    def set_group_rate(self, group: str, rate_hz: float) -> None:
        self.group_rate_hz[group] = max(0.0, rate_hz)
        for msg_id in GROUPS[group]:
            self.next_due_s.pop(msg_id, None)
        self.recompute()

    def set_interval(self, msg_id: int, interval_us: float) -> None:
        """SET_MESSAGE_INTERVAL semantics: -1 off, 0 back to the default, >0 microseconds."""
        if interval_us < 0:
            self.overrides_s[msg_id] = None
        elif interval_us == 0:
            self.overrides_s.pop(msg_id, None)
        else:
            self.overrides_s[msg_id] = max(interval_us * 1e-6, 1.0 / MAX_RATE_HZ)
        self.next_due_s.pop(msg_id, None)
        self.recompute()

    def due(self, now_s: float) -> list[int]:
        """Message ids whose interval has elapsed; advances their due times."""
        out: list[int] = []
        if now_s + 1e-9 < self._earliest_due_s:
            return out
        next_due = self.next_due_s
        for msg_id, interval in self.intervals_s.items():
            due = next_due.get(msg_id)
            if due is None or now_s + 1e-9 >= due:
                out.append(msg_id)
                if due is None or now_s - due > interval:
                    next_due[msg_id] = now_s + interval
                else:
                    next_due[msg_id] = due + interval
        # every scheduled message now has a due time (set_group_rate / set_interval drop
        # some, and recompute() forgets the earliest)
        self._earliest_due_s = min(next_due.values()) if next_due else math.inf
        return out
