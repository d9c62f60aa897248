"""How the guidance cycle's state changes are told. Pure.

Two audiences: the shell's `on_intent` gets an `Intent` (`intent`), the ground station a
typed `operator.intent` event through the operator view's rate limit (`tell`). The keep-up
figures past their limit (`behind`) and the periodic `estimate` record are logged here too, so
the cycle's decisions stay apart from how they are reported.
"""

from __future__ import annotations

import math

from papf_companion.estimation.ownship import OwnShipEstimate
from papf_companion.geodesy import LocalFrame
from papf_companion.guidance.outputs import Intent, Outbox
from papf_companion.operator import intent as said
from papf_companion.service.keepup import Behind
from papf_companion.service.operator_view import OperatorView

BEHIND_EVENTS_LOGGED = 20
"""`behind` events logged one by one; after that every 100th (all are counted)."""


class Reporter:
    """Intent, operator events and the cycle's own records, for one service."""

    def __init__(self, out: Outbox, view: OperatorView | None, *,
                 estimate_every_s: float) -> None:
        self.out = out
        self.view = view
        """Where state changes become STATUSTEXT / NAMED_VALUE_FLOAT (None: not told)."""
        self.estimate_every_s = estimate_every_s
        self._behind_count = 0
        self._last_estimate_log_s = -math.inf

    def rebase(self, step_s: float) -> None:
        self._last_estimate_log_s += step_s

    def intent(self, now: float, kind: str, text: str, severity: int = 6,
               value: float | None = None) -> None:
        """Operator intent: the one place state changes become words for a person."""
        self.out.intent(Intent(now, kind, text, severity, value))

    def tell(self, event: said.IntentEvent, now: float) -> None:
        """A typed state change for the ground station (STATUSTEXT, rate-limited)."""
        if self.view is not None:
            self.view.event(event, now)

    def behind(self, behind: Behind | None, now: float) -> None:
        """Log a keep-up figure past its limit (the first ones, then every 100th)."""
        if behind is None:
            return
        self._behind_count += 1
        n = self._behind_count
        self.tell(said.Behind(f"{behind.what.replace('_', ' ')} over {behind.limit_s:g} s"), now)
        if n <= BEHIND_EVENTS_LOGGED or n % 100 == 0:
            self.out.defer(now, "behind", what=behind.what, value_s=round(behind.value_s, 3),
                           limit_s=behind.limit_s, count=n)

    def log_estimate(self, now: float, est: OwnShipEstimate | None,
                     frame: LocalFrame | None) -> None:
        """The `estimate` record, at most once every `estimate_every_s`."""
        if est is None or now - self._last_estimate_log_s < self.estimate_every_s:
            return
        self._last_estimate_log_s = now
        assert frame is not None
        lat, lon = frame.to_geodetic(est.x_m, est.y_m)
        self.out.log(now, "estimate", x_m=round(est.x_m, 3), y_m=round(est.y_m, 3),
                     lat_deg=round(lat, 8), lon_deg=round(lon, 8),
                     heading_deg=round(math.degrees(est.heading_enu_rad), 2),
                     speed_mps=round(est.speed_mps, 3), pos_std_m=round(est.pos_std_m, 3),
                     position_age_s=round(est.position_age_s, 3), valid=est.valid,
                     reason=est.reason)
