"""A simulator link that keeps what it is sent, for tests of sitl_boat's main loop."""

from __future__ import annotations

from sitl_boat.autopilot.codec import MavCodec


class FakeLink:
    """Has a codec like a real link; sending appends the bytes to ``sent``."""

    def __init__(self) -> None:
        self.codec = MavCodec()
        self.sent: list[bytes] = []

    def send(self, data: bytes) -> None:
        self.sent.append(data)
