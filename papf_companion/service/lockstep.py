"""Who drives the shell's timers: the simulator's TIMESYNC requests in lockstep, else a timer.

In lockstep each TIMESYNC request ends one simulator frame: the shell runs what is due at that
vehicle time and answers last, so the run is the same whatever the load (docs/sitl_boat.md,
"The lockstep handshake"). A vehicle that sends no requests although `clock.lockstep` is set
is said once and then drives the timers with its telemetry.
"""

from __future__ import annotations

import asyncio
import sys
from typing import TYPE_CHECKING, Any

from papf_companion.mavlink import messages as mm

if TYPE_CHECKING:
    from papf_companion.guidance.outputs import Outputs
    from papf_companion.service.clock import VehicleClock
    from papf_companion.service.config import ServiceConfig
    from papf_companion.service.core import GuidanceCore

LOCKSTEP_MISSING_S = 2.0
"""Lockstep: vehicle seconds of telemetry without a TIMESYNC request before the service says
the vehicle is not in lockstep and runs its timers on the telemetry instead."""


class LockstepMixin:
    """The timer task and the TIMESYNC answers of CompanionService."""

    cfg: ServiceConfig
    core: GuidanceCore
    clock: VehicleClock
    _last_timesync_s: float | None
    _lockstep_warned: bool

    if TYPE_CHECKING:  # the shell's, used here
        def wall(self) -> float: ...
        def now_s(self) -> float: ...
        def send(self, msg: Any) -> None: ...
        def tick(self) -> None: ...
        def drain_nmea(self, at_s: float | None = None) -> None: ...
        def _run_due_cycle(self) -> None: ...
        def _apply(self, out: Outputs) -> None: ...
        def _event(self, kind: str, **fields: Any) -> None: ...

    async def timer_loop(self, stop: asyncio.Event) -> None:
        """The clock's own work. In lockstep the vehicle's TIMESYNC requests drive it (so it
        runs at the same vehicle times whatever the load); the timer only takes over when
        the link has gone silent for the clock's grace."""
        lockstep = self.cfg.clock.lockstep
        while not stop.is_set():
            await asyncio.sleep(self.clock.wall_interval_s(self.core.period_s / 2))
            if not lockstep or self.clock.silent(self.wall()):
                self.tick()

    @property
    def _timesync_driven(self) -> bool:
        """Lockstep with a vehicle that ends its frames with TIMESYNC requests."""
        return self.cfg.clock.lockstep and not self._lockstep_warned

    def _timesync(self, msg: Any) -> None:
        """Answer the vehicle's TIMESYNC requests (tc1 = our vehicle-time clock in ns).

        In lockstep each request ends what the simulator sent in one go, and its ts1 is the
        vehicle's boot time in ns: the clock takes it, the timers run at that time (so what
        they send is part of this answer), and the answer goes out last, after everything
        the service had to say. Leaving, the service stops answering at a vehicle time fixed
        when it decided to leave, so the simulator stops at the same frame in every run.
        """
        if int(msg.tc1) != 0:
            return  # the answer to a request of ours
        ts1 = int(msg.ts1)
        core = self.core
        if self.cfg.clock.lockstep:
            if ts1 >= 0:
                step = self.clock.observe(ts1 // 1_000_000, self.wall())
                if step:
                    core.rebase(step)
            now = self.now_s()
            self._last_timesync_s = now
            self.drain_nmea(at_s=now)
            if core.release_at_s is not None and core.may_leave(now):
                core.cycle_due = False
                return
            self._run_due_cycle()
            try:
                self.tick()
            except Exception as exc:  # the answer must still go, or the simulator waits
                self._apply(core.fault("running the timers", exc, self.now_s()))
        # tc1 0 would read as another request: at vehicle time 0 the answer says 1 ns
        self.send(mm.timesync(max(1, round(self.now_s() * 1e9)), ts1))

    def _lockstep_fallback(self, now: float) -> None:
        """`clock.lockstep` is set but the vehicle sends no TIMESYNC requests (it is not a
        simulator in lockstep): say so once, and let its messages drive the timers."""
        last = self._last_timesync_s
        if last is None:
            self._last_timesync_s = now
            return
        if now - last <= LOCKSTEP_MISSING_S:
            return
        if not self._lockstep_warned:
            self._lockstep_warned = True
            text = (f"clock.lockstep is set but the vehicle sent no TIMESYNC request for "
                    f"{LOCKSTEP_MISSING_S:g} s: not a simulator in --lockstep? Set "
                    f"clock.lockstep: false for a real vehicle")
            self._event("warning", text=text)
            print(f"papf-companion: warning: {text}", file=sys.stderr, flush=True)
        self.tick()
