"""Damaged, re-sent and re-timed copies of the committed test logs, built in the test run.

Each function takes a clean tlog's bytes and returns a changed copy, so a test can compare the
analysis of the copy with that of the original: whatever the change must not move (a turn
rate, a wall time, a mode's duration) is known from the original.
"""

from __future__ import annotations

import random
import struct
from collections.abc import Callable

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from unit.analysis.logbuild import packer, record, records

TIMED_IDS = frozenset({mavlink.MAVLINK_MSG_ID_ATTITUDE, mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT})


def stamp_s(rec: bytes) -> float:
    return struct.unpack(">Q", rec[:8])[0] * 1e-6


def msg_id(rec: bytes) -> int:
    frame = rec[8:]
    if frame[0] == 0xFE:
        return frame[5]
    return frame[7] | frame[8] << 8 | frame[9] << 16


def restamp(rec: bytes, t_s: float) -> bytes:
    return struct.pack(">Q", round(t_s * 1e6)) + rec[8:]


def decode(rec: bytes) -> mavlink.MAVLink_message:
    return mavlink.MAVLink(None).decode(bytearray(rec[8:]))


def repack(msg: mavlink.MAVLink_message, rec: bytes) -> bytes:
    """The record with `msg` packed in its place (same source, sequence and version)."""
    mav = packer(msg.get_srcSystem(), msg.get_srcComponent())
    mav.seq = msg.get_seq()
    frame = bytes(msg.pack(mav, force_mavlink1=rec[8] == 0xFE))
    return rec[:8] + frame


def resend_block(data: bytes, at_s: float, back_s: float, block_s: float) -> tuple[bytes, int]:
    """The vehicle's ATTITUDE and GLOBAL_POSITION_INT records from `back_s` before `at_s` (for
    `block_s`) sent again right after the record at `at_s`, stamped as they arrive then.

    Returns the log and the number of records re-sent.
    """
    recs = records(data)
    t0 = stamp_s(recs[0])
    at = next(i for i, r in enumerate(recs) if stamp_s(r) - t0 >= at_s)
    lo, hi = at_s - back_s, at_s - back_s + block_s
    block = [r for r in recs[:at] if msg_id(r) in TIMED_IDS and lo <= stamp_s(r) - t0 < hi]
    arrive = stamp_s(recs[at])
    again = [restamp(r, arrive + 1e-4 * k) for k, r in enumerate(block, start=1)]
    return b"".join([*recs[: at + 1], *again, *recs[at + 1 :]]), len(again)


def damage_stamps(data: bytes, positions: tuple[int, ...], t_s: float) -> bytes:
    """The records at `positions` (negative from the end) stamped `t_s` (a damaged stamp)."""
    recs = records(data)
    for p in positions:
        recs[p] = restamp(recs[p], t_s)
    return b"".join(recs)


def flip_bytes(data: bytes, share: float, seed: int) -> bytes:
    """Every byte replaced by a different random one with probability `share`."""
    rng = random.Random(seed)
    out = bytearray(data)
    for i in range(len(out)):
        if rng.random() < share:
            out[i] ^= rng.randrange(1, 256)
    return bytes(out)


def delay_arrivals(data: bytes, delay_s: Callable[[float], float]) -> bytes:
    """Every record stamped later by delay_s(its own stamp from the start), kept in order."""
    recs = records(data)
    t0 = stamp_s(recs[0])
    out, last = [], 0.0
    for r in recs:
        t = stamp_s(r)
        last = max(last, t + delay_s(t - t0))
        out.append(restamp(r, last))
    return b"".join(out)


def auto_as_guided_go_to(data: bytes, every_s: float = 0.0) -> tuple[bytes, int]:
    """An AUTO run made a GUIDED "go to": the vehicle's heartbeats say GUIDED where they said
    AUTO, and a ground station sends a position target (SET_POSITION_TARGET_GLOBAL_INT, velocity
    and yaw ignored) every `every_s` while it is so. Returns the log and the targets sent."""
    auto, guided = 10, 15
    mask = 8 | 16 | 32 | 64 | 128 | 256 | 1024 | 2048
    gcs = packer(255, 190)
    out: list[bytes] = []
    last_target, sent = -1e9, 0
    for r in records(data):
        if msg_id(r) == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            hb = decode(r)
            if hb.get_srcSystem() == 1 and hb.custom_mode == auto:
                hb.custom_mode = guided
                r = repack(hb, r)
                t = stamp_s(r)
                if t - last_target >= every_s:
                    target = mavlink.MAVLink_set_position_target_global_int_message(
                        0, 1, 1, mavlink.MAV_FRAME_GLOBAL_INT, mask, 0, 0, 10.0, 0, 0, 0, 0, 0,
                        0, 0, 0)
                    out.append(r)
                    r = record(bytes(target.pack(gcs)), round((t + 1e-4) * 1e6))
                    last_target, sent = t, sent + 1
        out.append(r)
    return b"".join(out), sent
