"""MAVLink 2 signing on the companion's codec: signs all it sends, drops what is not signed."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.mavlink import messages
from papf_companion.mavlink.codec import MavCodec
from papf_companion.mavlink.signing import (
    SigningKeyError,
    SigningSetup,
    passphrase_key,
    read_key_file,
    signing_timestamp,
)

KEY = passphrase_key("sea-trial-7")
T0 = signing_timestamp(1_800_000_000.0)


def _vehicle(key: bytes | None, link_id: int = 0) -> mavlink.MAVLink:
    mav = mavlink.MAVLink(None, 1, 1)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id
        mav.signing.timestamp = T0
    return mav


def _heartbeat() -> mavlink.MAVLink_heartbeat_message:
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 4, 4, 3)


def test_everything_sent_is_signed_with_link_id_and_rising_timestamp() -> None:
    codec = MavCodec(signing=SigningSetup(KEY, link_id=7, initial_timestamp=T0))
    frames = [codec.encode(messages.companion_heartbeat()) for _ in range(3)]
    checker = _vehicle(KEY)
    checker.signing.allow_unsigned_callback = lambda *_: False
    stamps = []
    for f in frames:
        assert f[2] & mavlink.MAVLINK_IFLAG_SIGNED
        msg = checker.decode(bytearray(f))  # raises on a bad signature
        assert msg.get_signed() and msg.get_link_id() == 7
        stamps.append(int.from_bytes(f[-12:-6], "little"))
    assert stamps[0] >= T0 and stamps == sorted(set(stamps))


def test_require_signed_drops_unsigned_and_wrongly_signed_frames() -> None:
    codec = MavCodec(signing=SigningSetup(KEY, initial_timestamp=T0, require_signed=True))
    good = _heartbeat().pack(_vehicle(KEY))
    unsigned = _heartbeat().pack(_vehicle(None))
    stranger = _heartbeat().pack(_vehicle(passphrase_key("not-the-key")))
    got = codec.feed(unsigned + stranger + good)
    assert [m.get_type() for m in got] == ["HEARTBEAT"] and got[0].get_signed()
    assert codec.counters["bad_signature"] >= 2


def test_a_radios_unsigned_status_is_still_taken() -> None:
    codec = MavCodec(signing=SigningSetup(KEY, initial_timestamp=T0, require_signed=True))
    radio = mavlink.MAVLink_radio_status_message(200, 190, 80, 10, 5, 0, 0)
    (msg,) = codec.feed(radio.pack(mavlink.MAVLink(None, 51, 68)))
    assert msg.get_type() == "RADIO_STATUS"


def test_a_replayed_frame_is_dropped() -> None:
    codec = MavCodec(signing=SigningSetup(KEY, initial_timestamp=T0, require_signed=True))
    frame = _heartbeat().pack(_vehicle(KEY))
    assert len(codec.feed(frame)) == 1
    assert codec.feed(frame) == []  # same timestamp again


def test_without_require_signed_unsigned_frames_still_arrive() -> None:
    codec = MavCodec(signing=SigningSetup(KEY, initial_timestamp=T0))
    assert len(codec.feed(_heartbeat().pack(_vehicle(None)))) == 1


def test_key_file_hex_or_passphrase_and_permissions(tmp_path: Path) -> None:
    path = tmp_path / "signing.key"
    path.write_text("sea-trial-7\n")
    os.chmod(path, 0o600)
    assert read_key_file(path) == KEY  # as MAVProxy's `signing setup sea-trial-7`
    path.write_text(KEY.hex())
    assert read_key_file(path) == KEY
    os.chmod(path, 0o640)
    with pytest.raises(SigningKeyError, match="chmod 600"):
        read_key_file(path)
    os.chmod(path, 0o604)
    with pytest.raises(SigningKeyError, match="group or others"):
        read_key_file(path)
    with pytest.raises(SigningKeyError, match="cannot read"):
        read_key_file(tmp_path / "missing.key")
    empty = tmp_path / "empty.key"
    empty.write_text("\n")
    os.chmod(empty, 0o600)
    with pytest.raises(SigningKeyError, match="one line"):
        read_key_file(empty)


def test_a_forged_frame_stamped_ahead_cannot_lock_out_the_vehicle() -> None:
    """pymavlink alone would record the forger's timestamp before checking its signature."""
    codec = MavCodec(signing=SigningSetup(KEY, initial_timestamp=T0, require_signed=True))
    forger = _vehicle(passphrase_key("not-the-key"))
    forger.signing.timestamp = T0 + 10**9
    assert codec.feed(_heartbeat().pack(forger)) == []
    assert len(codec.feed(_heartbeat().pack(_vehicle(KEY)))) == 1
