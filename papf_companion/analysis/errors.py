"""The one error type for a log that cannot be analysed at all."""

from __future__ import annotations


class LogError(ValueError):
    """The input is not a usable telemetry log (missing, empty, not a tlog, a bad event log).

    Callers give up (exit 2) on it: no retry helps until another file is given. A log that is
    merely damaged is not a LogError: it is analysed as far as it goes and the damage listed.
    """
