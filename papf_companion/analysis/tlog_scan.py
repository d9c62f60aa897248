"""What one pass over a tlog found (`TlogScan`), and the names of the reasons a record is bad.

The result is plain data, so the summary, the CSV export and the tests read it without the
reader that filled it in.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from papf_companion.analysis.tlog_frames import type_name

BAD_PREFIX = "bad_prefix"
BAD_CRC = "bad_crc"
BAD_INCOMPAT_FLAGS = "bad_incompat_flags"
UNDECODABLE = "undecodable"


@dataclass
class TlogScan:
    """What a pass over a tlog found: counts of everything, decoded messages of wanted types."""

    size_bytes: int
    counts_by_id: dict[int, int] = field(default_factory=dict)
    """Good frames by message id; unknown ids are counted without a CRC check (as pymavlink)."""
    bad_data: dict[str, int] = field(default_factory=dict)
    """Unusable records by reason: bad_prefix, bad_crc, bad_incompat_flags, undecodable."""
    bad_crc_by_id: dict[int, int] = field(default_factory=dict)
    bad_reasons: dict[str, int] = field(default_factory=dict)
    """pymavlink's own reason text for every unusable record but junk (bad_prefix)."""
    junk_bytes: int = 0
    truncated_tail_bytes: int = 0
    timestamp_rescans: int = 0
    """Times the timestamp after damage was implausible and the reader slid forward."""
    timestamp_scan_bytes: int = 0
    """Bytes slid over by those scans: read as nothing, not even as junk (as pymavlink)."""
    frames_v1: int = 0
    frames_v2: int = 0
    signed_frames: int = 0
    good_bytes: int = 0
    first_tlog_s: float | None = None
    last_tlog_s: float | None = None
    messages: dict[str, list[Any]] = field(default_factory=dict)
    """Wanted types in log order: pymavlink message objects, `_timestamp` = tlog seconds and
    `_index` = position among all good messages."""

    @property
    def counts(self) -> dict[str, int]:
        """Good frames by type name, as pymavlink names them (BAD_DATA not included)."""
        return {type_name(mid): n for mid, n in self.counts_by_id.items()}

    @property
    def message_total(self) -> int:
        return sum(self.counts_by_id.values())

    def of(self, type_name_: str) -> list[Any]:
        """Decoded messages of one wanted type (empty when none or not wanted)."""
        return self.messages.get(type_name_, [])


def decoded_share(scan: TlogScan) -> float:
    """The share of the file's bytes in good frames (and their stamps)."""
    return scan.good_bytes / scan.size_bytes if scan.size_bytes else 0.0
