"""Reconnecting: the retry loop around open_transport, the back-off that keeps a peer that
accepts and hangs up from being reconnected hundreds of times a second, and RepeatLog, which
keeps the log of such a run to a line now and then."""

from __future__ import annotations

import asyncio
import contextlib
from collections import Counter
from collections.abc import Callable

from papf_companion.mavlink.transport.base import Transport, TransportError
from papf_companion.mavlink.transport.opening import open_transport
from papf_companion.mavlink.urls import Endpoint


class ReconnectBackoff:
    """How long to wait before the next attempt to open one endpoint.

    Refused attempts back off exponentially (``initial_s``, doubling, capped at ``max_s``).
    So do links that open and then close at once (a peer that accepts and hangs up, a router
    whose upstream is down): a session shorter than ``stable_s`` counts as a failure, or the
    service would reconnect hundreds of times a second. A session that lasted resets it.
    ``short_sessions`` counts the consecutive short ones, for a log line with a count.
    """

    def __init__(self, initial_s: float = 0.1, max_s: float = 5.0,
                 stable_s: float = 5.0) -> None:
        for name, value in (("initial_s", initial_s), ("max_s", max_s),
                            ("stable_s", stable_s)):
            if not value > 0:
                raise ValueError(f"{name} must be > 0, got {value!r}")
        self.initial_s = min(initial_s, max_s)
        self.max_s = max_s
        self.stable_s = stable_s
        self.delay_s = 0.0
        self.short_sessions = 0
        self._opened_at_s: float | None = None

    def failed(self) -> float:
        """An attempt was refused: the wait before the next one."""
        self.delay_s = self.initial_s if self.delay_s == 0.0 else min(self.delay_s * 2.0,
                                                                       self.max_s)
        return self.delay_s

    def opened(self, now_s: float) -> None:
        self._opened_at_s = now_s

    def before_open(self, now_s: float) -> float:
        """The wait before opening again, judged by how long the last session lasted."""
        opened = self._opened_at_s
        if opened is None:
            return 0.0
        self._opened_at_s = None
        if now_s - opened >= self.stable_s:
            self.delay_s = 0.0
            self.short_sessions = 0
            return 0.0
        self.short_sessions += 1
        return self.failed()


_BACKOFFS: dict[str, ReconnectBackoff] = {}
"""One back-off per endpoint for callers that do not keep their own: it must outlive the
call, because the session it judges happens between two calls."""


def backoff_for(endpoint: Endpoint) -> ReconnectBackoff:
    return _BACKOFFS.setdefault(str(endpoint), ReconnectBackoff())


async def connect_with_retry(endpoint: Endpoint, stop_event: asyncio.Event,
                             max_backoff_s: float = 2.0, *, initial_backoff_s: float = 0.1,
                             on_error: Callable[[TransportError], None] | None = None,
                             backoff: ReconnectBackoff | None = None,
                             on_short_session: Callable[[int, float], None] | None = None,
                             ) -> Transport | None:
    """Open the link, retrying with exponential backoff until it opens or ``stop_event`` is
    set (then None). The autopilot may boot after us, a router may restart, a USB radio may
    be re-plugged: none of that should need a restart of the service.

    Called again after the link closed, it first waits out the back-off if that session was
    short (see ReconnectBackoff; ``backoff`` defaults to one kept per endpoint), and tells
    ``on_short_session(count, wait_s)`` so the caller can log one line with a count.
    """
    loop = asyncio.get_running_loop()
    policy = backoff if backoff is not None else backoff_for(endpoint)
    wait_s = policy.before_open(loop.time())
    if wait_s > 0:
        if on_short_session is not None:
            on_short_session(policy.short_sessions, wait_s)
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop_event.wait(), wait_s)
    backoff_s = min(initial_backoff_s, max_backoff_s)
    while not stop_event.is_set():
        try:
            transport = await open_transport(endpoint)
        except TransportError as exc:
            if on_error is not None:
                on_error(exc)
        else:
            policy.opened(loop.time())
            return transport
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop_event.wait(), backoff_s)
        backoff_s = min(backoff_s * 2.0, max_backoff_s)
    return None


class RepeatLog:
    """Say a repeating message once, then once per ``every`` repeats with the count.

    ``note(key)`` returns the count to log now (1 the first time, then every ``every``-th),
    or None to stay quiet; ``flush(key)`` returns the repeats not yet reported (say them
    when the repetition ends). So 550 reconnects a second make two lines, not 22,346.
    """

    def __init__(self, every: int = 100) -> None:
        if every < 1:
            raise ValueError(f"every must be >= 1, got {every!r}")
        self.every = every
        self.counts: Counter[str] = Counter()
        self._reported: Counter[str] = Counter()

    def note(self, key: str) -> int | None:
        self.counts[key] += 1
        n = self.counts[key]
        if n == 1 or n % self.every == 0:
            self._reported[key] = n
            return n
        return None

    def flush(self, key: str) -> int:
        """Repeats since the last report (0 if none), and start counting afresh."""
        unreported = self.counts[key] - self._reported[key]
        self.counts[key] = self._reported[key] = 0
        return unreported
