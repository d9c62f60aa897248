"""The autopilot parameters guidance depends on: WP_SPEED (full-throttle speed, which scales
the thrust of an attitude target) and the guided timeout (GUID_TIMEOUT where the vehicle has
it; Rover's is fixed in firmware at 3 s). Pure; what it concludes is logged once per change.
"""

from __future__ import annotations

import math

from papf_companion.guidance.outputs import Outbox
from papf_companion.mavlink.vehicle import VehicleLink

PARAMS_NEEDED = ("WP_SPEED",)
PARAMS_OPTIONAL = ("GUID_TIMEOUT",)
"""Asked for once: Copter has GUID_TIMEOUT, Rover's guided timeout is fixed in firmware."""
DEFAULT_GUID_TIMEOUT_S = 3.0
"""ArduRover's guided timeout (fixed in its firmware; it has no GUID_TIMEOUT parameter), used
unless the vehicle has a GUID_TIMEOUT parameter of its own."""


class VehicleParams:
    def __init__(self, link: VehicleLink, out: Outbox, period_s: float) -> None:
        self.link = link
        self.out = out
        self.period_s = period_s
        self._wp_speed_warned = False
        self._guid_timeout_logged: tuple[float, str] | None = None
        self._guid_timeout_warned = False

    def request(self, now_s: float) -> list:
        """PARAM_REQUEST_READs for a new link (the optional ones are asked once)."""
        return (self.link.request_params(list(PARAMS_NEEDED), now_s)
                + self.link.request_params(list(PARAMS_OPTIONAL), now_s, retries=0))

    def wp_speed_mps(self, now_s: float) -> float | None:
        """WP_SPEED when it is usable (finite, > 0); else None, reported once."""
        value = self.link.params.get("WP_SPEED")
        if value is None:
            return None
        if math.isfinite(value) and value > 0:
            return float(value)
        if not self._wp_speed_warned:
            self._wp_speed_warned = True
            problem = self.link.param_problems.get("WP_SPEED")
            self.out.log(now_s, "warning", text=(
                f"WP_SPEED: {problem} (not steering)" if problem else
                f"WP_SPEED is {value!r}: thrust cannot be scaled; set WP_SPEED > 0 on the "
                "autopilot (not steering)"))
        return None

    def guid_timeout_s(self) -> float:
        value = self.link.params.get("GUID_TIMEOUT")
        if value is None or not math.isfinite(value) or value <= 0:
            return DEFAULT_GUID_TIMEOUT_S
        return float(value)

    def on_param(self, name: str, now_s: float) -> None:
        """A PARAM_VALUE arrived (ParamReceived)."""
        if name == "GUID_TIMEOUT":
            self._log_guid_timeout(now_s)
        if name == "WP_SPEED":
            self._wp_speed_warned = False

    def on_param_failed(self, name: str, attempts: int, now_s: float) -> None:
        if name == "GUID_TIMEOUT":
            self._log_guid_timeout(now_s)  # Rover: none; its timeout is fixed in firmware
        else:
            self.out.log(now_s, "warning", text=f"parameter {name} not received after "
                                                f"{attempts} requests")

    def _log_guid_timeout(self, now_s: float) -> None:
        """Say which guided timeout the service works with, and where it came from (once
        per change)."""
        value = self.link.params.get("GUID_TIMEOUT")
        timeout_s = self.guid_timeout_s()
        if value is None:
            source = "fixed in firmware: the vehicle has no GUID_TIMEOUT parameter"
        elif timeout_s == value:
            source = "GUID_TIMEOUT parameter"
        else:
            source = f"default: GUID_TIMEOUT is {value!r}"
        if self._guid_timeout_logged != (timeout_s, source):
            self._guid_timeout_logged = (timeout_s, source)
            self.out.log(now_s, "guid_timeout", timeout_s=timeout_s, source=source)
        if self.period_s > timeout_s / 3 and not self._guid_timeout_warned:
            self._guid_timeout_warned = True
            self.out.log(now_s, "warning", text=f"guidance period {self.period_s:g} s is not "
                         f"well inside the guided timeout {timeout_s:g} s")
