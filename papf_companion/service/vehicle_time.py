"""When an input happens, on the vehicle's clock: the stamp every input of the core carries."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class VehicleTime:
    """When an input happens, on the vehicle's clock (the shell's VehicleClock).

    `now_s`: vehicle time now; `newest_s`: the newest timestamp the vehicle sent (None before
    the first; samples without their own stamp are dated by it, and the silence since it
    ages the estimate); `lag_s`: how far the newest message's stamp lay behind the clock.
    """

    now_s: float
    newest_s: float | None = None
    lag_s: float = 0.0
    sample_s: float | None = None
    """The message's own time as the clock judged it (unwrapped), if it carried one."""
    sample_rejected: bool = False
    """The message's own time is off the vehicle's stream: its samples are not used."""
