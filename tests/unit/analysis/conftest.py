"""Shared logs read once per pytest run: pymavlink's reading (slow), the scan, the analysis."""

from __future__ import annotations

from typing import Any

import pytest
from unit.analysis.logbuild import TLOG_DIR, Reference, pymavlink_read

from papf_companion.analysis.summary import WANTED_TYPES, Analysis, analyze
from papf_companion.analysis.tlog import TlogScan, read_tlog

_REFERENCE: dict[str, Reference] = {}
_SCAN: dict[str, TlogScan] = {}
_ANALYSIS: dict[str, Analysis] = {}


@pytest.fixture(scope="session")
def reference() -> Any:
    """reference(name) -> pymavlink's reading of one shared log."""

    def get(name: str) -> Reference:
        if name not in _REFERENCE:
            _REFERENCE[name] = pymavlink_read(TLOG_DIR / name)
        return _REFERENCE[name]

    return get


@pytest.fixture(scope="session")
def shared_scan() -> Any:
    """shared_scan(name) -> the reader's scan of one shared log, decoding the analysis's types."""

    def get(name: str) -> TlogScan:
        if name not in _SCAN:
            _SCAN[name] = read_tlog(TLOG_DIR / name, WANTED_TYPES)
        return _SCAN[name]

    return get


@pytest.fixture(scope="session")
def shared_analysis(shared_scan) -> Any:
    """shared_analysis(name) -> the analysis of one shared log."""

    def get(name: str) -> Analysis:
        if name not in _ANALYSIS:
            _ANALYSIS[name] = analyze(shared_scan(name), file_name=name)
        return _ANALYSIS[name]

    return get
