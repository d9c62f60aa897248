"""The lean reader against pymavlink on every test log: counts, bad data and decoded values."""

from __future__ import annotations

from collections import Counter

import pytest
from data.record_tlogs import GUIDED_LOG, MISSION_LOG
from unit.analysis.logbuild import FIXTURE_LOGS, KEPT_TYPES, LOGS

from papf_companion.analysis.summary import WANTED_TYPES
from papf_companion.analysis.tlog_scan import BAD_PREFIX


def test_every_test_log_is_there() -> None:
    real = {"copter_real_flight.tlog", "ardusub_small.tlog", "ardusub_bad_checksums.tlog"}
    assert set(FIXTURE_LOGS) == real | {GUIDED_LOG, MISSION_LOG}  # tests/data/tlogs/README.md
    assert set(KEPT_TYPES) <= set(WANTED_TYPES)  # so one scan serves both checks


@pytest.mark.parametrize("name", LOGS)
def test_counts_and_bad_data_equal_pymavlink(name: str, reference, log_scan) -> None:
    ref = reference(name)
    scan = log_scan(name)
    assert scan.counts == dict(ref.counts)
    assert scan.message_total == sum(ref.counts.values())
    mine = Counter(scan.bad_reasons)
    if scan.bad_data.get(BAD_PREFIX):
        mine["Bad prefix"] = scan.bad_data[BAD_PREFIX]
    assert mine == ref.bad_reasons
    assert (scan.first_tlog_s, scan.last_tlog_s) == (ref.first_timestamp, ref.last_timestamp)


@pytest.mark.parametrize("name", LOGS)
def test_decoded_values_equal_pymavlink(name: str, reference, log_scan) -> None:
    ref = reference(name)
    scan = log_scan(name)
    for kind in KEPT_TYPES:
        expected = [(m._timestamp, m.get_srcSystem(), m.get_srcComponent(), m.to_dict())
                    for m in ref.of(kind)]
        got = [(m._timestamp, m.get_srcSystem(), m.get_srcComponent(), m.to_dict())
               for m in scan.of(kind)]
        assert got == expected, kind
