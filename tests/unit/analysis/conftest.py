"""The test logs read once per pytest run: pymavlink's reading (slow), the scan, the analysis."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from data.record_tlogs import MISSION_LOG
from unit.analysis.logbuild import (
    FIXTURE_LOGS,
    NOISY_MISSION,
    TLOG_DIR,
    Reference,
    noisy_log,
    pymavlink_read,
)

from papf_companion.analysis.summary import WANTED_TYPES, Analysis, analyze
from papf_companion.analysis.tlog import read_tlog
from papf_companion.analysis.tlog_scan import TlogScan

_REFERENCE: dict[str, Reference] = {}
_SCAN: dict[str, TlogScan] = {}
_ANALYSIS: dict[str, Analysis] = {}


@pytest.fixture(scope="session")
def log_path(tmp_path_factory) -> Any:
    """log_path(name) -> a committed test log, or the noisy mission log written for this run."""
    made: dict[str, Path] = {}

    def get(name: str) -> Path:
        if name in FIXTURE_LOGS:
            return TLOG_DIR / name
        assert name == NOISY_MISSION, name
        if name not in made:
            path = tmp_path_factory.mktemp("logs") / name
            path.write_bytes(noisy_log((TLOG_DIR / MISSION_LOG).read_bytes()))
            made[name] = path
        return made[name]

    return get


@pytest.fixture(scope="session")
def reference(log_path) -> Any:
    """reference(name) -> pymavlink's reading of one test log."""

    def get(name: str) -> Reference:
        if name not in _REFERENCE:
            _REFERENCE[name] = pymavlink_read(log_path(name))
        return _REFERENCE[name]

    return get


@pytest.fixture(scope="session")
def log_scan(log_path) -> Any:
    """log_scan(name) -> the reader's scan of one test log, decoding the analysis's types."""

    def get(name: str) -> TlogScan:
        if name not in _SCAN:
            _SCAN[name] = read_tlog(log_path(name), WANTED_TYPES)
        return _SCAN[name]

    return get


@pytest.fixture(scope="session")
def log_analysis(log_scan) -> Any:
    """log_analysis(name) -> the analysis of one test log."""

    def get(name: str) -> Analysis:
        if name not in _ANALYSIS:
            _ANALYSIS[name] = analyze(log_scan(name), file_name=name)
        return _ANALYSIS[name]

    return get
