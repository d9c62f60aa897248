"""Vehicle time, read from the vehicle's own messages and carried between them.

The service times everything (the guidance rate, estimate ages, the link timeout, the goal and
failsafe logic) on the vehicle's clock, not the companion's: then the same service runs a
simulator at 20x speed-up exactly as it runs a boat in real time, the way ArduPilot's autotest
waits on simulated time. Between messages the clock runs on at `time_scale` vehicle seconds per
wall second, so silence still ages the data and the safety layer sees it. Pure: the wall time
is passed in.

In *lockstep* (a simulator that advances only when the service has answered, see
docs/sitl_boat.md) the clock does not run between messages at all: it is the newest vehicle
time, so every decision is a function of what the vehicle said, never of how fast this machine
is. Only when nothing has arrived for `silence_grace_s` of wall time (a dead link: the
simulator then goes on at real time without us) does it run on, at one vehicle second per wall
second from the newest vehicle time, so the link timeout and the stale-data checks still fire.

Every timestamp passes a `BootTimeJudge` first: one message stamped far off the stream is
rejected and counted (`judge.rejected`), never adopted, so it can neither freeze the clock
ahead nor fake a reboot; a reboot is a step back the vehicle confirms with a consistent
stream of new times (or a boot banner, `boot_banner()`).
"""

from __future__ import annotations

from papf_companion.mavlink.boottime import LATE, REJECTED, BootTimeJudge, Verdict

STEP_BACK_S = 0.5
"""Running this far ahead of the vehicle's newest timestamp, the clock steps back to it."""


class VehicleClock:
    """Seconds since the vehicle booted, monotonic, extrapolated between messages."""

    def __init__(self, time_scale: float = 1.0, *, lockstep: bool = False,
                 silence_grace_s: float = 5.0, judge: BootTimeJudge | None = None) -> None:
        if not time_scale > 0:
            raise ValueError(f"time_scale must be > 0, got {time_scale!r}")
        if not silence_grace_s > 0:
            raise ValueError(f"silence_grace_s must be > 0, got {silence_grace_s!r}")
        self.time_scale = time_scale
        self.lockstep = lockstep
        self.silence_grace_s = silence_grace_s
        self.last_lag_s = 0.0
        """How far the newest message's stamp lay behind the running clock when it arrived."""
        self._anchor_vehicle_s: float | None = None
        self._anchor_wall_s = 0.0
        self._last_now_s = 0.0
        self._first_wall_s: float | None = None
        self._newest_s: float | None = None
        self.judge = judge if judge is not None else BootTimeJudge()
        self.last_verdict: Verdict | None = None
        """The judge's word on the newest timestamp (REJECTED: do not use that sample)."""

    @property
    def reboots(self) -> int:
        """Reboots the vehicle's own time stream confirmed."""
        return self.judge.reboots

    def boot_banner(self) -> None:
        """The vehicle announced a fresh boot (its firmware banner): see BootTimeJudge."""
        self.judge.boot_banner()

    @property
    def last_observed_s(self) -> float | None:
        """The newest vehicle timestamp seen (None before the first)."""
        return self._newest_s

    def observe(self, time_boot_ms: int, wall_s: float) -> float:
        """Take a vehicle timestamp; returns the step the clock took (0.0 normally).

        The clock anchors on the newest timestamp. It steps (and says by how much, so the
        caller can move its timers with it) when it first learns the vehicle's time, when the
        vehicle reboots (`reboots` counts them), and when it finds itself more than
        STEP_BACK_S ahead of the vehicle: the vehicle (or a simulator) paused while the
        clock ran on. Small differences, a message's own latency, are absorbed: `now_s`
        holds still for them instead of running backwards.
        """
        before = self.now_s(wall_s)
        first = self._anchor_vehicle_s is None
        verdict = self.last_verdict = self.judge.judge_ms(
            time_boot_ms, expected_s=None if first else before)
        if verdict.kind in (REJECTED, LATE):
            if verdict.kind == LATE:
                self.last_lag_s = max(0.0, before - verdict.vehicle_s)
            return 0.0  # off the stream, or an older message arriving late: nothing new
        vehicle_s = verdict.vehicle_s
        self.last_lag_s = 0.0 if first else max(0.0, before - vehicle_s)
        self._newest_s = vehicle_s
        self._anchor_vehicle_s, self._anchor_wall_s = vehicle_s, wall_s
        if first or vehicle_s < before - STEP_BACK_S:
            self._last_now_s = vehicle_s
            return vehicle_s - before
        return 0.0

    def _extrapolate(self, wall_s: float) -> float:
        if self._anchor_vehicle_s is None:
            if self._first_wall_s is None:
                self._first_wall_s = wall_s
            if self.lockstep:
                return 0.0
            return (wall_s - self._first_wall_s) * self.time_scale
        if self.lockstep:
            return self._anchor_vehicle_s + max(0.0, wall_s - self._anchor_wall_s
                                                - self.silence_grace_s)
        return self._anchor_vehicle_s + (wall_s - self._anchor_wall_s) * self.time_scale

    def silent(self, wall_s: float) -> bool:
        """Lockstep: nothing has arrived for the grace, and the clock runs on by itself."""
        return (self.lockstep and self._anchor_vehicle_s is not None
                and wall_s - self._anchor_wall_s > self.silence_grace_s)

    def now_s(self, wall_s: float) -> float:
        """Vehicle time now (before the first message: scaled wall time since the first call)."""
        now = max(self._extrapolate(wall_s), self._last_now_s)
        self._last_now_s = now
        return now

    def wall_interval_s(self, vehicle_interval_s: float) -> float:
        """The wall time a vehicle-time interval takes (for sleeping; lockstep: real time)."""
        return vehicle_interval_s / (1.0 if self.lockstep else self.time_scale)
