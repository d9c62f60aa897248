"""Defaults shared by the analysis and its command line (kept import-free for a fast start)."""

from __future__ import annotations

NEAR_MISS_M = 5.0
"""Closer than this to an obstacle or a contact, without touching, is a near miss."""
LINK_GAP_S = 1.0
"""Heartbeat silence beyond the usual interval by more than this is a link gap."""
