"""The pymavlink reading of each shared log, computed once per pytest run (it is slow)."""

from __future__ import annotations

from typing import Any

import pytest
from unit.analysis.logbuild import TLOG_DIR, Reference, pymavlink_read

_CACHE: dict[str, Reference] = {}


@pytest.fixture(scope="session")
def reference() -> Any:
    """reference(name) -> pymavlink's reading of one shared log."""

    def get(name: str) -> Reference:
        if name not in _CACHE:
            _CACHE[name] = pymavlink_read(TLOG_DIR / name)
        return _CACHE[name]

    return get
