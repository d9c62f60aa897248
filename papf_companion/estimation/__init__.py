"""Estimation: MAVLink telemetry and AIS in, own-ship and contact estimates (with age) out.

`decode` turns messages into SI samples (or `Rejected`), `OwnShipFilter` and `ContactTracker`
fuse them in local ENU metres, `cpa_tcpa` / `encounter` describe how close a contact will come.
No I/O and no clock: the caller passes every time in.
"""

from papf_companion.estimation.contacts import (
    ContactParams,
    ContactTrack,
    ContactTracker,
    encounter,
)
from papf_companion.estimation.cpa import cpa_tcpa
from papf_companion.estimation.ownship import OwnShipEstimate, OwnShipFilter, OwnShipFilterParams
from papf_companion.estimation.samples import (
    AisSample,
    GpsQuality,
    HeadingSample,
    PositionSample,
    Rejected,
    UpdateResult,
)

__all__ = [
    "AisSample",
    "ContactParams",
    "ContactTrack",
    "ContactTracker",
    "GpsQuality",
    "HeadingSample",
    "OwnShipEstimate",
    "OwnShipFilter",
    "OwnShipFilterParams",
    "PositionSample",
    "Rejected",
    "UpdateResult",
    "cpa_tcpa",
    "encounter",
]
