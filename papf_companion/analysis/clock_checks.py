"""The sample-level checks behind the vehicle clock: its rate, outliers, re-sent blocks.

Each works on one series of boot times against their tlog stamps, so that `timebase` can
decide what to keep before it builds the clock (see its docstring for why both clocks are
checked against each other).
"""

from __future__ import annotations

import math

import numpy as np

REBOOT_JUMP_S = 5.0
"""Boot time going back by more than this is a reboot; less is reordering and is clamped."""
JUMP_S = 5.0
"""Boot time may run ahead of the wall clock (at the log's rate) by this much before the step
is a jump: arrival in bursts moves the wall stamps by far less."""
RATE_TOLERANCE = 2.0
"""A boot-time step may be up to this many times the wall step at the log's rate."""
MAX_OUTLIER_RUN = 5
"""At most this many consecutive timed messages can be outliers; a longer run is the clock."""
RATE_WINDOW_S = 2.0
"""The vehicle clock's rate is the median over stretches of at least this much wall time."""
RATE_SPREAD = 2.0
"""Stretches within this factor of the median rate are summed into the rate; the rest (a
reboot, a jump, a wall-clock step) are left out."""
WALL_STEP_S = 2.0
"""A wall-clock step exceeding the vehicle's step (at the log's rate) by more is a clock step."""

def window_rate(boot_s: np.ndarray, wall_s: np.ndarray) -> float | None:
    """Vehicle seconds per wall second: the median over consecutive stretches of >= 2 s wall.

    The stretches within a factor of two of their median rate are summed (vehicle seconds over
    wall seconds), so a reboot, a jump, an outlier or a wall-clock step spoils only the one or
    two stretches it falls in and is left out; stretches where the vehicle clock went back are
    left out, and the wall clock going back by more than a clock step starts them afresh. A
    sum, not the median: over a radio link the arrival delay grows slowly as a queue fills and
    falls at once as it drains, so most stretches read a little slow (0.98 in a real log whose
    span reads 1.0005) and a few fast. Stretches run between the first samples at or past a
    fixed grid of wall times, so both ends of each are chosen alike.
    """
    ok = np.isfinite(wall_s)
    b, w = boot_s[ok], wall_s[ok]
    ratios: list[np.ndarray] = []
    cuts = np.flatnonzero(np.diff(w) < -WALL_STEP_S) + 1
    for lo, hi in zip(np.r_[0, cuts], np.r_[cuts, len(w)], strict=True):
        seg_w = np.maximum.accumulate(w[lo:hi])  # small reorderings do not end a stretch
        if seg_w.size < 2 or seg_w[-1] - seg_w[0] < RATE_WINDOW_S:
            continue
        # The first sample in each RATE_WINDOW_S bin of wall time from the stretch's start.
        bins = np.floor((seg_w - seg_w[0]) / RATE_WINDOW_S)
        ends = np.r_[0, np.flatnonzero(np.diff(bins) > 0) + 1]
        db = np.diff(b[lo:hi][ends])
        dw = np.diff(seg_w[ends])
        good = (db > 0.0) & (dw >= 0.5 * RATE_WINDOW_S)
        ratios.append(np.column_stack((db[good], dw[good])))
    steps = np.concatenate(ratios) if ratios else np.zeros((0, 2))
    if not steps.size:
        return None
    ratio = steps[:, 0] / steps[:, 1]
    median = float(np.median(ratio))
    usual = np.abs(np.log(ratio / median)) <= math.log(RATE_SPREAD)
    return float(steps[usual, 0].sum() / steps[usual, 1].sum())


def allowed_s(d_wall_s: np.ndarray | float, rate: float) -> np.ndarray:
    """The most the vehicle clock may move while the wall clock moves by d_wall_s."""
    wall = np.asarray(d_wall_s, dtype=float)
    wall = np.where(np.isfinite(wall) & (wall > 0.0), wall, 0.0)  # NaN, negative allow nothing
    return JUMP_S + RATE_TOLERANCE * rate * wall


def _consistent(d_boot_s: float, d_wall_s: float, rate: float) -> bool:
    """Could the vehicle clock have moved by d_boot_s while the wall clock moved by d_wall_s?"""
    return bool(-REBOOT_JUMP_S <= d_boot_s <= float(allowed_s(d_wall_s, rate)))


def _agrees_ahead(boot: np.ndarray, wall: np.ndarray, i: int, rate: float) -> bool:
    """Sample i agrees with most of the next few (a first sample must not be an outlier)."""
    ahead = range(i + 1, min(i + 1 + MAX_OUTLIER_RUN, len(boot)))
    votes = [_consistent(boot[j] - boot[i], wall[j] - wall[i], rate) for j in ahead]
    return not votes or sum(votes) * 2 > len(votes)


def drop_outliers(boot: np.ndarray, wall: np.ndarray, rate: float) -> np.ndarray:
    """Which samples to keep: a short run that leaves the clock and comes back is dropped."""
    n = len(boot)
    keep = np.ones(n, dtype=bool)
    start = 0
    while start < min(n - 1, MAX_OUTLIER_RUN) and not _agrees_ahead(boot, wall, start, rate):
        start += 1
    keep[:start] = False
    db = np.diff(boot)
    # Samples whose step from the one before is not consistent: only there is anything to do.
    odd = np.flatnonzero(~((db >= -REBOOT_JUMP_S) & (db <= allowed_s(np.diff(wall), rate)))) + 1
    k, i = start, start + 1
    while i < n:
        if k == i - 1:  # skip the run of consistent steps
            at = int(np.searchsorted(odd, i))
            if at == len(odd):
                break
            i = int(odd[at])
            k = i - 1
        if _consistent(boot[i] - boot[k], wall[i] - wall[k], rate):
            k, i = i, i + 1
            continue
        last = min(i + 1 + MAX_OUTLIER_RUN, n)
        back = next((j for j in range(i + 1, last)
                     if _consistent(boot[j] - boot[k], wall[j] - wall[k], rate)), None)
        if back is None and n - i < MAX_OUTLIER_RUN:
            keep[i:] = False  # too few samples after the jump to call it the clock
            break
        if back is not None:
            keep[i:back] = False
            k, i = back, back + 1
        else:
            k, i = i, i + 1  # the clock stays where it went: a reboot or a jump
    return keep


def drop_resent(boot: np.ndarray, wall: np.ndarray, rate: float) -> np.ndarray:
    """Which samples to keep: runs whose boot time goes back and after which the clock resumes.

    A run of samples at or below the highest boot time so far (of one type: its boot time
    never repeats) is re-sent (or reordered) data when the
    first sample after it carries on from that high as the wall clock says it should; then the
    run is dropped. Otherwise it is a reboot (the clock stays where it went) and is kept, and
    the search starts afresh from it.
    """
    n = len(boot)
    keep = np.ones(n, dtype=bool)
    start = 0
    while start < n - 1:
        high = np.maximum.accumulate(boot[start:])
        behind = np.flatnonzero(boot[start + 1 :] <= high[:-1]) + start + 1
        if behind.size == 0:
            break
        # Runs of consecutive behind samples: [first, last] each.
        breaks = np.flatnonzero(np.diff(behind) > 1)
        firsts = behind[np.r_[0, breaks + 1]]
        lasts = behind[np.r_[breaks, behind.size - 1]]
        rebooted = None
        for first, last in zip(firsts.tolist(), lasts.tolist(), strict=True):
            top = first - 1  # the high itself: the sample before a run is never behind
            back_s = float(boot[top] - boot[first])
            if last + 1 >= n:
                resumed = back_s <= REBOOT_JUMP_S  # a short step back at the very end
            else:
                d_boot = float(boot[last + 1] - boot[top])
                d_wall = float(wall[last + 1] - wall[top])
                if not math.isfinite(d_wall):
                    resumed = back_s <= REBOOT_JUMP_S
                else:
                    resumed = (d_boot <= float(allowed_s(d_wall, rate))
                               and d_boot >= 0.5 * rate * max(d_wall, 0.0) - JUMP_S)
            if resumed:
                keep[first : last + 1] = False
            else:
                rebooted = first
                break
        if rebooted is None:
            break
        start = rebooted
    return keep
