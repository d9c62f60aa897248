"""The shell's second contact receiver: the NMEA AIS feed of `contacts.nmea`, opened, drained
into the core's tracker and closed with its counters.

Kept apart from service.app because it is the only input that does not come over the MAVLink
link: its reports are dated on the vehicle clock when they arrive (or at the lockstep frame).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from papf_companion.estimation.samples import AisSample, Rejected
from papf_companion.nmea.reader import NmeaAisReader

if TYPE_CHECKING:
    from papf_companion.guidance.outputs import Outputs
    from papf_companion.service.config import ServiceConfig
    from papf_companion.service.core import GuidanceCore
    from papf_companion.service.vehicle_time import VehicleTime


class NmeaFeedMixin:
    """`contacts.nmea` for CompanionService; `nmea` is the reader while `run` runs."""

    cfg: ServiceConfig
    core: GuidanceCore
    nmea: NmeaAisReader | None

    if TYPE_CHECKING:  # the shell's, used here
        def now_s(self) -> float: ...
        def _time(self) -> VehicleTime: ...
        def _apply(self, out: Outputs) -> None: ...
        def _event(self, kind: str, **fields: Any) -> None: ...

    async def open_nmea(self) -> None:
        """Bind the UDP port or open the serial device of `contacts.nmea` (if set).

        NmeaSourceError (port in use, no such device) ends the start-up: a source that
        cannot be opened is a setup error the operator must fix (`papf-companion run` exits
        2), not something to retry silently while the boat goes without its traffic.
        """
        url = self.cfg.nmea.url
        if url is None or self.nmea is not None:
            return
        reader = NmeaAisReader(url, now_s=self.now_s, own_mmsi=self.cfg.nmea.own_mmsi)
        await reader.start()
        self.nmea = reader
        self._event("nmea", state="open", source=str(reader.endpoint),
                    address=list(reader.local_address) if reader.local_address else None)

    def drain_nmea(self, at_s: float | None = None) -> None:
        """Hand what the NMEA feed decoded since the last call to the tracker (AIS_VESSEL's
        tracker: merged by MMSI). Each report is dated when it arrived on the vehicle clock,
        or `at_s` (lockstep: the frame's time, which is when the simulator sent it)."""
        reader = self.nmea
        if reader is None:
            return
        reader.pump()
        for t_s, item in reader.drain():
            if isinstance(item, Rejected):
                self._apply(self.core.on_contact_rejected(item, "NMEA", self.now_s()))
            else:
                self.on_contact(item, "NMEA", sample_t_s=t_s if at_s is None else at_s)

    async def close_nmea(self) -> None:
        """Close the feed and log its counters (sentences, decoded, rejected, dropped)."""
        reader, self.nmea = self.nmea, None
        if reader is None:
            return
        await reader.close()
        self._event("nmea", state="closed", source=str(reader.endpoint), **reader.counters,
                    last_error=reader.last_error or None)

    def on_contact(self, sample: AisSample, source: str, sample_t_s: float | None = None
                   ) -> None:
        """A contact report from a second receiver (AIS from NMEA over UDP, say), for the
        same tracker: dated `sample_t_s` on the vehicle's clock, by default the vehicle's
        newest timestamp (the report's own age is its `tslc_s`)."""
        t = self._time()
        if sample_t_s is None:
            sample_t_s = t.newest_s if t.newest_s is not None else t.now_s
        self._apply(self.core.on_contact(sample, sample_t_s, t, source))
