"""sitl-boat's signing state: SETUP_SIGNING sets and clears the key, the state file keeps it."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.autopilot.codec import MavCodec
from sitl_boat.signing import VehicleSigning

KEY = hashlib.sha256(b"sea-trial-7").digest()


def _setup(key: bytes, stamp: int, target: int = 1) -> mavlink.MAVLink_setup_signing_message:
    return mavlink.MAVLink_setup_signing_message(target, 1, list(key), stamp)


def _heartbeat_from(key: bytes | None) -> bytes:
    mav = mavlink.MAVLink(None, 255, 190)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.timestamp = int((2.5e9 - 1_420_070_400) * 100_000)  # ahead of any clock
    return mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(mav)


def test_a_key_makes_every_link_sign_and_drop_unsigned_frames(tmp_path: Path) -> None:
    signing = VehicleSigning(tmp_path / "state.json", unix_time=lambda: 1.8e9)
    codec = MavCodec()
    signing.attach(3, codec)
    assert len(codec.decode(_heartbeat_from(None))) == 1  # no key yet: all is taken
    assert signing.handle_setup(_setup(KEY, 5))
    assert codec.decode(_heartbeat_from(None)) == []
    assert codec.decode(_heartbeat_from(b"x" * 32)) == []
    assert len(codec.decode(_heartbeat_from(KEY))) == 1
    frame = codec.encode(mavlink.MAVLink_heartbeat_message(11, 3, 0, 0, 0, 3))
    assert frame[2] & mavlink.MAVLINK_IFLAG_SIGNED and frame[-13] == 3  # link id
    radio = mavlink.MAVLink_radio_status_message(1, 2, 3, 4, 5, 0, 0)
    assert len(codec.decode(radio.pack(mavlink.MAVLink(None, 51, 68)))) == 1


def test_the_key_survives_a_restart_and_zeros_clear_it(tmp_path: Path) -> None:
    path = tmp_path / "state.json"
    VehicleSigning(path).handle_setup(_setup(KEY, 5))
    again = VehicleSigning(path)
    assert again.key == KEY and again.timestamp >= 5
    codec = MavCodec()
    again.attach(0, codec)
    assert codec.decode(_heartbeat_from(None)) == []
    again.handle_setup(_setup(bytes(32), 0))
    assert VehicleSigning(path).key is None
    assert len(codec.decode(_heartbeat_from(None))) == 1


def test_a_setup_for_another_vehicle_is_ignored(tmp_path: Path) -> None:
    signing = VehicleSigning(None)
    assert not signing.handle_setup(_setup(KEY, 5, target=9)) and signing.key is None


def test_a_damaged_state_file_is_a_clear_error(tmp_path: Path) -> None:
    path = tmp_path / "state.json"
    path.write_text("{not json")
    with pytest.raises(ValueError, match="remove it"):
        VehicleSigning(path)
