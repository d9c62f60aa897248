"""What is wrong with the log itself: damage in its bytes and in its two clocks.

Each finding goes to `Problems`, the summary's `problems` list (kind, count, detail), so that a
reader sees in one place why a number may be off; the damage counts are also the `bad_data`
section, and the clocks' findings decide which wall stamps the log's span is taken from.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from papf_companion.analysis.timebase import TimeBase
from papf_companion.analysis.tlog_frames import type_name
from papf_companion.analysis.tlog_scan import BAD_PREFIX, TlogScan

IMPLAUSIBLE_WALL_S = 86400.0
"""A tlog stamp this far from the rest of the log is damage or a clock being set."""
DAMAGED_SHARE = 0.1
"""Up to this share of stamps off the rest is damage; more is the clock itself being set."""
EARLIEST_WALL_S = 946_684_800.0
"""2000-01-01 UTC: a tlog stamped before it came from a ground station whose clock was unset."""


class Problems:
    """The summary's `problems` list, filled in by every part of the analysis."""

    def __init__(self) -> None:
        self.items: list[dict[str, Any]] = []

    def add(self, kind: str, detail: str, count: int | None = None) -> None:
        self.items.append({"kind": kind, "count": count, "detail": detail})


def scan_problems(scan: TlogScan, problems: Problems) -> dict[str, Any]:
    """The damage the reader skipped, as problems and as the `bad_data` section."""
    bad = dict(scan.bad_data)
    if scan.bad_crc_by_id:
        by_type = Counter({type_name(k): v for k, v in scan.bad_crc_by_id.items()})
        top = ", ".join(f"{k} {v}" for k, v in by_type.most_common(4))
        problems.add("bad_crc", f"frames with a bad checksum, skipped ({top}); a steady stream "
                     "of one type usually means the sender's definition differs from this "
                     "dialect's", bad.get("bad_crc", 0))
    if bad.get(BAD_PREFIX):
        problems.add("junk_bytes", f"{scan.junk_bytes} bytes that are not MAVLink, in "
                     f"{bad[BAD_PREFIX]} stretches", bad[BAD_PREFIX])
    for reason in ("bad_incompat_flags", "undecodable"):
        if bad.get(reason):
            problems.add(reason, "MAVLink 2 frames with incompatibility flags this reader "
                         "does not know" if reason == "bad_incompat_flags"
                         else "frames that failed to decode", bad[reason])
    if scan.timestamp_rescans:
        problems.add("timestamp_rescans", "after damage the next timestamp was implausible and "
                     "the reader slid forward to a plausible one, over "
                     f"{scan.timestamp_scan_bytes} bytes read as nothing", scan.timestamp_rescans)
    if scan.truncated_tail_bytes:
        problems.add("truncated_last_record", "the last record is cut off "
                     f"({scan.truncated_tail_bytes} bytes left unread)", 1)
    unknown = {k: v for k, v in scan.counts_by_id.items() if type_name(k).startswith("UNKNOWN_")}
    if unknown:
        ids = ", ".join(str(k) for k in sorted(unknown)[:8])
        problems.add("unknown_message_ids", f"messages with ids outside the ardupilotmega "
                     f"dialect (ids {ids}); counted, not decoded", sum(unknown.values()))
    crc_types = Counter({type_name(k): v for k, v in scan.bad_crc_by_id.items()})
    return {
        "total": sum(bad.values()),
        "by_reason": bad,
        "junk_bytes": scan.junk_bytes,
        "bad_crc_by_type": dict(crc_types.most_common()),
        "truncated_tail_bytes": scan.truncated_tail_bytes,
        "timestamp_rescans": scan.timestamp_rescans,
        "timestamp_scan_bytes": scan.timestamp_scan_bytes,
        "skipped_bytes": scan.junk_bytes + scan.timestamp_scan_bytes,
    }


def _plausible(walls: np.ndarray) -> np.ndarray:
    """Stamps within a day of the longest run (in log order) without a step of a day."""
    ok = np.ones(walls.size, dtype=bool)
    breaks = np.flatnonzero(np.abs(np.diff(walls)) > IMPLAUSIBLE_WALL_S)
    if breaks.size:
        edges = np.concatenate(([0], breaks + 1, [walls.size]))
        k = int(np.argmax(np.diff(edges)))
        level = float(np.median(walls[edges[k] : edges[k + 1]]))
        ok = np.abs(walls - level) <= IMPLAUSIBLE_WALL_S
    return ok


def _off_the_main_run(walls: np.ndarray) -> int:
    """Stamps more than a day from the longest run (in log order) without such a step."""
    return int((~_plausible(walls)).sum())


def wall_span(scan: TlogScan, walls: np.ndarray, damaged: bool) -> tuple[float | None,
                                                                         float | None]:
    """The tlog's first and last stamp, from plausible stamps only when some are damaged.

    The scan's own first and last stamps (of every good record) are used when they are
    plausible; a damaged one (year 2589) gives way to the first or last plausible decoded one.
    """
    first, last = scan.first_tlog_s, scan.last_tlog_s
    if not damaged or walls.size == 0:
        return first, last
    ok = _plausible(walls)
    good = walls[ok]
    if good.size == 0:
        return first, last
    level_lo, level_hi = float(good.min()), float(good.max())

    def near(v: float | None) -> bool:
        return v is not None and level_lo - IMPLAUSIBLE_WALL_S <= v <= level_hi + IMPLAUSIBLE_WALL_S

    return (first if near(first) else float(good[0]), last if near(last) else float(good[-1]))


def clock_problems(tb: TimeBase, walls: np.ndarray, problems: Problems) -> bool:
    """What checking the vehicle clock and the tlog's wall clock against each other found.

    True when some tlog stamps are damaged: then `wall_span` takes the plausible ones.
    """
    if not tb.vehicle_clock:
        problems.add("no_vehicle_clock", "no message carries the vehicle's time_boot_ms: times "
                     "are tlog wall-clock seconds from the first record", None)
    if tb.reboots:
        problems.add("vehicle_reboots", "the vehicle's boot time went back (a reboot); its "
                     "clock is continued across", tb.reboots)
    if tb.outliers:
        problems.add("vehicle_clock_outliers", "messages whose time_boot_ms leaves the others' "
                     "and comes back, which the wall clock does not show (corrupted values); "
                     "they are placed by their position in the log", tb.outliers)
    if tb.vehicle_jumps:
        big = max(tb.vehicle_jumps, key=lambda j: j.vehicle_s)
        problems.add("vehicle_clock_jumps", "the vehicle's boot time jumped forward by more "
                     f"than the wall clock allows (largest {big.vehicle_s:.1f} s in "
                     f"{big.wall_s:.1f} s of wall time); bridged by the wall time, not counted",
                     len(tb.vehicle_jumps))
    if tb.wall_steps:
        big = max(tb.wall_steps, key=lambda w: abs(w.excess_wall_s))
        problems.add("wall_clock_steps", "the tlog's wall clock stepped where the vehicle's "
                     f"did not (largest {big.wall_s:+.1f} s against {big.vehicle_s:.1f} s of "
                     "vehicle time: the ground station's clock was set); not counted as link "
                     "silence", len(tb.wall_steps))
    if tb.resent:
        problems.add("vehicle_clock_resent", "the vehicle's messages whose time_boot_ms went "
                     "back to times already logged while the wall clock ran on (a block sent "
                     "again, or out of order): left out of the clock, the track, the heading and "
                     "the figures", tb.resent)
    damaged = False
    if walls.size:
        odd = _off_the_main_run(walls)
        if odd and (odd <= DAMAGED_SHARE * walls.size or not tb.wall_steps):
            damaged = True
            problems.add("implausible_timestamps", "tlog timestamps more than a day from the "
                         "rest (damage, or a clock set while logging); vehicle time is used "
                         "instead, and the wall times are the plausible stamps'", odd)
        early = int((walls < EARLIEST_WALL_S).sum())
        if early:
            problems.add("wall_clock_unset", "tlog timestamps before 2000 (the ground "
                         "station's clock was not set, or the stamps are not Unix time): wall "
                         "times, link gaps and the start date are unreliable", early)
    return damaged
