"""STATUSTEXT reassembly: ArduPilot's long texts arrive in 50-character chunks.

Chunks share a non-zero id and end with a shorter (NUL-terminated) one; a text whose last
chunk was lost still reaches the caller after a timeout. Keeps the recent texts as history.
Fed by `vehicle.VehicleLink` with the autopilot's STATUSTEXTs only.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any

from papf_companion.mavlink.events import Event, StatusText

STATUSTEXT_CHUNK_LEN = 50
"""STATUSTEXT.text is 50 characters; ArduPilot splits longer texts into chunks sharing an id
and ends with a shorter (NUL-terminated) chunk."""
STATUSTEXT_CHUNK_TIMEOUT_S = 2.0
STATUSTEXT_HISTORY = 100


@dataclass(slots=True)
class _TextChunks:
    severity: int
    parts: list[str]
    started_s: float


class StatusTexts:
    """Whole texts out of STATUSTEXT chunks, and the last ``STATUSTEXT_HISTORY`` of them."""

    def __init__(self) -> None:
        self.history: deque[StatusText] = deque(maxlen=STATUSTEXT_HISTORY)
        self.pending: dict[int, _TextChunks] = {}
        """Chunked texts waiting for their last chunk, by id."""

    def on_message(self, msg: Any, text: str, now_s: float) -> list[Event]:
        """One STATUSTEXT whose decoded ``text`` is given; the whole texts it completes."""
        chunk_id = int(getattr(msg, "id", 0) or 0)
        if chunk_id == 0:
            return [self._text_event(msg.severity, text)]
        chunks = self.pending.get(chunk_id)
        if chunks is None:
            chunks = self.pending[chunk_id] = _TextChunks(msg.severity, [], now_s)
        chunks.parts.append(text)
        if len(text) < STATUSTEXT_CHUNK_LEN:
            del self.pending[chunk_id]
            return [self._text_event(chunks.severity, "".join(chunks.parts))]
        return []

    def stale(self, now_s: float) -> list[Event]:
        """A chunked STATUSTEXT whose last chunk was lost still reaches the caller."""
        events: list[Event] = []
        for chunk_id, chunks in list(self.pending.items()):
            if now_s - chunks.started_s > STATUSTEXT_CHUNK_TIMEOUT_S:
                del self.pending[chunk_id]
                events.append(self._text_event(chunks.severity, "".join(chunks.parts)))
        return events

    def _text_event(self, severity: int, text: str) -> StatusText:
        event = StatusText(int(severity), text)
        self.history.append(event)
        return event
