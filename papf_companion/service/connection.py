"""The shell's link to the vehicle: connect (with back-off), read, say what the link did.

Kept apart from service.app so the reconnect and its reporting (one line per lasting session,
a counted line now and then for a run of short ones) can be read on their own; the bytes read
go to `on_bytes`, which the shell owns.
"""

from __future__ import annotations

import asyncio
import sys
import time
from typing import TYPE_CHECKING, Any

from papf_companion.mavlink import messages as mm
from papf_companion.mavlink.transport import (
    LinkClosed,
    ReconnectBackoff,
    RepeatLog,
    Transport,
    connect_with_retry,
)

if TYPE_CHECKING:
    from papf_companion.guidance.outputs import Outputs
    from papf_companion.mavlink.urls import Endpoint
    from papf_companion.service.config import ServiceConfig
    from papf_companion.service.core import GuidanceCore


class ConnectionMixin:
    """The io task of CompanionService: one session after another until `stop` is set."""

    cfg: ServiceConfig
    core: GuidanceCore
    endpoint: Endpoint
    transport: Transport | None
    _connect_errors: int
    _backoff: ReconnectBackoff
    _repeats: RepeatLog

    if TYPE_CHECKING:  # the shell's, used here
        def now_s(self) -> float: ...
        def send(self, msg: Any) -> None: ...
        def on_bytes(self, data: bytes) -> None: ...
        def _apply(self, out: Outputs) -> None: ...
        def _event(self, kind: str, **fields: Any) -> None: ...

    async def io_loop(self, stop: asyncio.Event) -> None:
        while not stop.is_set():
            transport = await connect_with_retry(self.endpoint, stop,
                                                 on_error=self._connect_error,
                                                 backoff=self._backoff,
                                                 on_short_session=self._short_session)
            if transport is None:
                return
            self.transport = transport
            self._connect_errors = 0
            opened_s = time.monotonic()
            if (n := self._repeats.note("open")) is not None:
                self._event("transport", state="open", peer=transport.peer, count=n)
            if self.cfg.clock.lockstep:
                # join the simulator's lockstep: a TIMESYNC request (see docs/sitl_boat.md)
                self.send(mm.timesync(0, round(self.now_s() * 1e9)))
            try:
                while True:
                    data = await transport.recv()
                    self.on_bytes(data)
            except LinkClosed as exc:
                self._transport_closed(str(exc) or "peer closed",
                                       time.monotonic() - opened_s)
            finally:
                self.transport = None
                await transport.close()
            self._apply(self.core.transport_closed(self.now_s()))

    def _transport_closed(self, reason: str, session_s: float) -> None:
        """A session that lasted is said in full (with the short ones not yet said before
        it); a run of short ones (a peer that accepts and hangs up) makes one line now and
        then with a count, not two per reconnect."""
        if session_s >= self._backoff.stable_s:
            unsaid = self._repeats.flush("open") + self._repeats.flush("closed")
            self._event("transport", state="closed", reason=reason,
                        session_s=round(session_s, 3), unreported=unsaid)
        elif (n := self._repeats.note("closed")) is not None:
            self._event("transport", state="closed", reason=reason,
                        session_s=round(session_s, 3), count=n)

    def _short_session(self, count: int, wait_s: float) -> None:
        if (n := self._repeats.note("short_session")) is not None:
            self._event("transport", state="backoff", short_sessions=count,
                        wait_s=round(wait_s, 3), count=n)

    def _connect_error(self, exc: BaseException) -> None:
        """Say why the link does not open (first time, then now and then), and keep trying."""
        self._connect_errors += 1
        n = self._connect_errors
        if n == 1 or n % 50 == 0:
            self._event("transport", state="error", error=str(exc), attempts=n)
            print(f"papf-companion: cannot open {self.endpoint}: {exc} (attempt {n}; "
                  f"retrying)", file=sys.stderr, flush=True)
