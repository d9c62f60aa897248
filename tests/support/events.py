"""An in-memory stand-in for the service's event log, for in-process service tests."""

from __future__ import annotations

from typing import Any


class Events:
    """Keeps (kind, fields) in the order the service wrote them."""

    def __init__(self) -> None:
        self.records: list[tuple[str, dict[str, Any]]] = []

    def write(self, t_s: float, event: str, **fields: Any) -> None:
        self.records.append((event, {"t_s": t_s, **fields}))

    def close(self) -> None:
        pass

    def of(self, kind: str) -> list[dict[str, Any]]:
        return [f for k, f in self.records if k == kind]

    def kinds(self) -> list[str]:
        return [k for k, _ in self.records]
