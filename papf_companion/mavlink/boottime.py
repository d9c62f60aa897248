"""Judge a message's time_boot_ms against the vehicle's clock: adopt, keep as late, or reject.

One message stamped far off (a corrupted field, a spoofed frame, a message relayed from
another vehicle) must not move the clock, freeze the estimator ("every later sample is not
newer") or fake a reboot. So a time is taken only when it fits the stream seen so far: a
little behind the newest (a late message, kept but it moves nothing), or ahead by no more
than `max_step_s` (plus however far the caller's running clock says the vehicle has moved
on). Anything else is rejected and counted, and remembered as a *candidate*: when
`confirm` consecutive off-stream times agree with each other (each no older than the last
and at most `max_step_s` ahead of it), the vehicle really has moved there and the judge
follows. Behind the old stream that is a reboot; ahead it is a long outage.

A boot banner (ArduPilot's firmware text, "ArduRover V4.5.7 (...)", or anything else the caller
takes as the vehicle's word that it restarted) lets the next step back be a reboot at once.
ArduPilot also repeats its banner when a ground station fetches the parameters, so a banner
alone is no reboot: it lapses at the next time that continues the old stream.

Times are uint32 milliseconds on the wire; a step back of more than half the range is the
counter wrapping after 49.7 days, which the judge unwraps into a continuing vehicle time.
Pure: no clock is read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

UINT32_MS = 1 << 32
WRAP_S = UINT32_MS / 1000.0

ACCEPTED = "accepted"
"""On the stream and the newest: adopt it."""
LATE = "late"
"""On the stream but older than the newest (reordered or delayed): use, but moves nothing."""
REJECTED = "rejected"
"""Off the stream: do not use the sample or its time."""
REBOOTED = "rebooted"
"""A confirmed step back: the vehicle restarted; the new time is adopted."""
JUMPED = "jumped"
"""A confirmed step ahead: the stream resumed further on; the new time is adopted."""


@dataclass(frozen=True, slots=True)
class Verdict:
    kind: str
    vehicle_s: float
    """The sample's time on the unwrapped vehicle clock (seconds since boot)."""
    reason: str = ""

    @property
    def usable(self) -> bool:
        """The sample may be used (the first three kinds are not rejections)."""
        return self.kind != REJECTED


@dataclass
class _Candidate:
    first_s: float
    last_s: float
    count: int


class BootTimeJudge:
    """Keeps the newest accepted vehicle time and judges each new one against it."""

    def __init__(self, *, late_s: float = 2.0, max_step_s: float = 10.0,
                 confirm: int = 3) -> None:
        for name, value in (("late_s", late_s), ("max_step_s", max_step_s)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if isinstance(confirm, bool) or not isinstance(confirm, int) or confirm < 1:
            raise ValueError(f"confirm must be a whole number >= 1, got {confirm!r}")
        self.late_s = late_s
        self.max_step_s = max_step_s
        self.confirm = confirm
        self.newest_s: float | None = None
        self.rejected_ahead = 0
        self.rejected_behind = 0
        self.reboots = 0
        self.jumps = 0
        self._epoch_s = 0.0
        self._candidate: _Candidate | None = None
        self._banner = False

    @property
    def rejected(self) -> int:
        return self.rejected_ahead + self.rejected_behind

    def boot_banner(self) -> None:
        """The vehicle said it has just started: the next step back (beyond `late_s`) is a
        reboot at once."""
        self._banner = True

    def judge_ms(self, time_boot_ms: int, expected_s: float | None = None) -> Verdict:
        """Judge a wire time_boot_ms (uint32 ms)."""
        return self.judge((int(time_boot_ms) % UINT32_MS) / 1000.0, expected_s)

    def judge(self, boot_s: float, expected_s: float | None = None) -> Verdict:
        """Judge a time in seconds since boot as sent (before unwrapping).

        `expected_s`, if given, is where the caller's running clock puts the vehicle now
        (after a silence it has run on): times up to `max_step_s` past it are on the stream.
        """
        if not math.isfinite(boot_s):
            self.rejected_ahead += 1
            return Verdict(REJECTED, boot_s, "time is not a finite number")
        newest = self.newest_s
        if newest is None:
            self.newest_s = boot_s
            return Verdict(ACCEPTED, boot_s, "first time")
        t = boot_s + self._epoch_s
        if newest - t > WRAP_S / 2 and self._on_stream(t + WRAP_S, newest, expected_s):
            self._epoch_s += WRAP_S  # the uint32 counter wrapped after 49.7 days
            t += WRAP_S
        if self._on_stream(t, newest, expected_s):
            self._candidate = None
            if t <= newest:
                return Verdict(LATE, t, "older than the newest time")
            self.newest_s = t
            self._banner = False  # the stream went on: the banner was not a boot
            return Verdict(ACCEPTED, t)
        return self._off_stream(boot_s, t, newest)

    def _on_stream(self, t: float, newest: float, expected_s: float | None) -> bool:
        limit = max(newest, expected_s if expected_s is not None else -math.inf)
        return newest - self.late_s <= t <= limit + self.max_step_s

    def _off_stream(self, boot_s: float, t: float, newest: float) -> Verdict:
        behind = t < newest
        if behind and self._banner:
            return self._reboot(boot_s, "step back after a boot banner")
        c = self._candidate
        if c is not None and c.last_s <= t <= c.last_s + self.max_step_s \
                and (t < newest) == (c.first_s < newest):
            c.last_s, c.count = t, c.count + 1
        else:
            c = self._candidate = _Candidate(t, t, 1)
        if c.count >= self.confirm:
            self._candidate = None
            if behind:
                return self._reboot(boot_s, f"{c.count} consecutive times "
                                            f"{newest - t:.1f} s behind")
            self.jumps += 1
            self.newest_s = t
            return Verdict(JUMPED, t, f"{c.count} consecutive times {t - newest:.1f} s ahead")
        if behind:
            self.rejected_behind += 1
            return Verdict(REJECTED, t, f"{newest - t:.1f} s behind the vehicle's newest time")
        self.rejected_ahead += 1
        return Verdict(REJECTED, t, f"{t - newest:.1f} s ahead of the vehicle's newest time")

    def _reboot(self, boot_s: float, why: str) -> Verdict:
        self.reboots += 1
        self._banner = False
        self._candidate = None
        self._epoch_s = 0.0
        self.newest_s = boot_s
        return Verdict(REBOOTED, boot_s, why)
