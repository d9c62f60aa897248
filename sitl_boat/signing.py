"""MAVLink 2 signing as ArduPilot does it (libraries/GCS_MAVLink/GCS_Signing.cpp).

- A SETUP_SIGNING addressed to this vehicle sets the key and the timestamp and activates them
  at once on every link; a key and timestamp of all zeros turns signing off again. Once a key
  is set, a SETUP_SIGNING is only heard if it is itself signed with that key, because:
- with a key, every link signs what it sends (link id = the link's number) and its parser
  drops every frame that is unsigned or wrongly signed, except RADIO_STATUS and RADIO (a
  telemetry radio cannot sign its status). ArduPilot also trusts its channel 0 (USB) unsigned;
  the simulator has no such port, every link is a network link.
- the replay check is shared by all links (ArduPilot's `signing_streams`): a frame's timestamp
  must rise per (link id, system, component), and a new stream may start at most a minute
  behind the vehicle's own timestamp.
- the key and the newest timestamp are kept in the state file (ArduPilot: its parameter
  storage), so a restart of the simulator keeps them; the timestamp never starts below the
  wall clock, as ArduPilot moves it up to GPS time.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot.codec import VEHICLE_SYSID, MavCodec

SIGNING_EPOCH_UNIX_S = 1_420_070_400
ACCEPT_UNSIGNED_IDS = frozenset({mavlink.MAVLINK_MSG_ID_RADIO_STATUS,
                                 mavlink.MAVLINK_MSG_ID_RADIO})


def _accept_unsigned(_mav: Any, msg_id: int) -> bool:
    return msg_id in ACCEPT_UNSIGNED_IDS


def wall_timestamp(unix_s: float) -> int:
    return max(0, int((unix_s - SIGNING_EPOCH_UNIX_S) * 100_000))


class VehicleSigning:
    """The vehicle's signing key and timestamp, applied to each link's codec."""

    def __init__(self, state_path: Path | None = None,
                 unix_time: Callable[[], float] = time.time) -> None:
        self.state_path = state_path
        self._unix_time = unix_time
        self.key: bytes | None = None
        self.timestamp = 0
        self.streams: dict[tuple[int, int, int], int] = {}
        """Newest timestamp per (link id, system, component), shared by every link."""
        self.setups = 0
        self._codecs: dict[int, MavCodec] = {}
        if state_path is not None:
            self._load(state_path)

    @property
    def active(self) -> bool:
        return self.key is not None

    # -- the state file ----------------------------------------------------------------------
    def _load(self, path: Path) -> None:
        if not path.exists():
            return
        try:
            state = json.loads(path.read_text(encoding="utf-8"))
            signing = state.get("signing") or {}
            key_hex = signing.get("key_hex")
            stamp = int(signing.get("timestamp", 0))
        except (OSError, ValueError, AttributeError, TypeError) as exc:
            raise ValueError(f"--state {path}: unreadable state file ({exc}); remove it to "
                             "start without a signing key") from None
        if key_hex:
            key = bytes.fromhex(key_hex)
            if len(key) != 32:
                raise ValueError(f"--state {path}: the signing key is not 32 bytes")
            self.key = key
        self.timestamp = stamp

    def save(self) -> None:
        """Write the key and the newest timestamp (private to the user: it is the key)."""
        if self.state_path is None:
            return
        self.timestamp = max([self.timestamp] + [int(c.mav.signing.timestamp)
                                                 for c in self._codecs.values()])
        state = {"signing": {"key_hex": self.key.hex() if self.key else None,
                             "timestamp": self.timestamp}}
        tmp = self.state_path.with_name(self.state_path.name + ".tmp")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(state, fh)
        tmp.replace(self.state_path)

    # -- links -----------------------------------------------------------------------------------
    def attach(self, link_id: int, codec: MavCodec) -> None:
        """A new link: it signs and checks as the others do."""
        self._codecs[link_id] = codec
        self._apply(link_id, codec)

    def detach(self, link_id: int) -> None:
        codec = self._codecs.pop(link_id, None)
        if codec is not None:
            self.timestamp = max(self.timestamp, int(codec.mav.signing.timestamp))

    def _apply(self, link_id: int, codec: MavCodec) -> None:
        s = codec.mav.signing
        if self.key is None:
            s.secret_key = None
            s.sign_outgoing = False
            s.allow_unsigned_callback = None
            return
        s.secret_key = self.key
        s.sign_outgoing = True
        s.link_id = link_id % 256
        s.timestamp = max(int(s.timestamp), self.timestamp,
                          wall_timestamp(self._unix_time()))
        s.allow_unsigned_callback = _accept_unsigned
        s.stream_timestamps = self.streams
        codec.mav.check_signature = _signature_first(codec.mav, self.key)

    def handle_setup(self, msg: Any) -> bool:
        """A SETUP_SIGNING that reached us (past the parser): set or clear the key."""
        if msg.target_system not in (0, VEHICLE_SYSID):
            return False
        key = bytes(msg.secret_key)
        stamp = int(msg.initial_timestamp)
        self.setups += 1
        if stamp == 0 and not any(key):
            self.key = None
            self.timestamp = 0
        else:
            self.key = key
            self.timestamp = stamp
        self.streams.clear()
        for link_id, codec in self._codecs.items():
            codec.mav.signing.timestamp = 0
            self._apply(link_id, codec)
        self.save()
        return True


def _signature_first(mav: Any, key: bytes) -> Callable[[bytearray, int, int], bool]:
    """Check the signature before the stream's timestamp moves, as the C library does
    (pymavlink records the timestamp first, so one forged frame could lock out a stream)."""
    original = type(mav).check_signature.__get__(mav)  # pymavlink's own, never a wrapper

    def check(msgbuf: bytearray, src_system: int, src_component: int) -> bool:
        if hashlib.sha256(key + bytes(msgbuf[:-6])).digest()[:6] != bytes(msgbuf[-6:]):
            return False
        return bool(original(msgbuf, src_system, src_component))

    return check
