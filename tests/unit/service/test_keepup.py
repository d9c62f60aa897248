"""Keep-up figures: the fixed-memory distribution and when the service counts itself behind."""

from __future__ import annotations

import numpy as np
import pytest

from papf_companion.service.keepup import BIN_S, BINS, Behind, Distribution, KeepUp


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_percentiles_match_numpy_within_a_bin(seed: int) -> None:
    rng = np.random.default_rng(seed)
    values = np.concatenate([rng.gamma(2.0, 0.05, 3000), rng.uniform(0.0, 2.0, 500)])
    rng.shuffle(values)
    d = Distribution()
    for v in values:
        d.add(float(v))
    assert d.n == len(values)
    assert d.max_s == float(values.max())
    for q in (0.01, 0.1, 0.5, 0.9, 0.99, 1.0):
        got = d.percentile_s(q)
        assert got is not None
        # the q-quantile as the smallest value with at least q of the data at or below it,
        # reported as the upper edge of its bin (never above the maximum)
        want = float(np.percentile(values, 100 * q, method="inverted_cdf"))
        assert want - 1e-12 <= got <= want + BIN_S + 1e-12, q
        assert abs(got - float(np.percentile(values, 100 * q))) <= 2 * BIN_S, q


def test_empty_distribution_and_its_summary() -> None:
    d = Distribution()
    assert d.percentile_s(0.5) is None
    assert d.summary() == {"n": 0, "max": None, "p50": None, "p99": None}


def test_memory_is_fixed_and_long_values_keep_their_maximum() -> None:
    d = Distribution()
    for v in (0.001, 12.3456, 9999.0, -0.5):
        d.add(v)
    assert len(d.counts) == BINS
    assert d.n == 4 and sum(d.counts) == 4
    assert d.max_s == 9999.0
    assert d.counts[0] == 2  # a negative duration counts as 0
    assert d.counts[-1] == 2  # beyond the last bin: in the last bin
    top = d.percentile_s(1.0)
    assert top is not None and (BINS - 1) * BIN_S <= top <= d.max_s  # in the last bin
    s = d.summary()
    assert s["n"] == 4 and s["max"] == 9999.0


def test_a_percentile_never_exceeds_the_maximum() -> None:
    d = Distribution()
    d.add(0.0012)
    assert d.percentile_s(0.5) == pytest.approx(0.0012)


def make() -> KeepUp:
    return KeepUp(max_telemetry_age_s=0.5, max_target_interval_s=1.0, failsafe_gap_fraction=0.5)


def test_telemetry_age_past_the_limit_is_behind() -> None:
    k = make()
    assert k.cycle(0.1) is None
    assert k.cycle(0.5) is None  # at the limit: not past it
    assert k.cycle(0.75) == Behind("telemetry_age", 0.75, 0.5)
    assert k.late_cycles == 1
    assert k.telemetry_age.n == 3
    assert k.telemetry_age.max_s == 0.75


def test_target_intervals_only_within_a_steering_stretch() -> None:
    k = make()
    assert k.gap_s(10.0) is None
    assert k.target_sent(10.0) is None  # the first of a stretch: no interval
    assert k.gap_s(10.3) == pytest.approx(0.3)
    assert k.target_sent(10.2) is None
    assert k.target_sent(10.4) is None
    assert k.target_interval.n == 2
    behind = k.target_sent(11.6)
    assert behind is not None and behind.what == "target_interval"
    assert behind.value_s == pytest.approx(1.2) and behind.limit_s == 1.0
    assert k.target_gaps == 1
    k.steering_stopped()
    assert k.gap_s(20.0) is None
    assert k.target_sent(30.0) is None  # a new stretch: the 18 s break is no gap
    assert k.target_interval.n == 3 and k.target_interval.max_s == pytest.approx(1.2)
    assert k.target_gaps == 1
    assert k.targets_sent == 5


def test_gap_cause_at_the_fraction_of_guid_timeout() -> None:
    k = make()
    assert k.gap_cause(5.0, 3.0) == ""  # no stretch yet
    k.target_sent(5.0)
    assert k.gap_cause(6.49, 3.0) == ""  # below 0.5 x 3 s
    assert k.failsafe_gaps == 0
    cause = k.gap_cause(6.5, 3.0)
    assert "GUID_TIMEOUT" in cause and "1.50" in cause
    assert k.failsafe_gaps == 1
    assert k.gap_cause(6.5, 4.0) == ""  # a longer GUID_TIMEOUT: not near it yet
    assert k.gap_cause(7.1, 4.0) != ""
    k.steering_stopped()
    assert k.gap_cause(100.0, 3.0) == ""
    assert k.failsafe_gaps == 2


def test_summary_fields() -> None:
    k = make()
    k.cycle(0.05)
    k.cycle(0.9)
    k.target_sent(1.0)
    k.target_sent(1.2)
    k.target_sent(2.7)
    k.target_sent(2.9)
    k.gap_cause(5.0, 3.0)
    s = k.summary()
    assert s["targets_sent"] == 4
    assert s["late_cycles"] == 1 and s["target_gaps"] == 1 and s["failsafe_gaps"] == 1
    assert s["limit_telemetry_age_s"] == 0.5 and s["limit_target_interval_s"] == 1.0
    assert s["failsafe_gap_fraction"] == 0.5
    assert s["telemetry_age_s"]["n"] == 2 and s["telemetry_age_s"]["max"] == 0.9
    ti = s["target_interval_s"]
    assert ti["n"] == 3 and ti["max"] == pytest.approx(1.5)
    assert ti["p50"] == pytest.approx(0.2, abs=BIN_S)
    assert ti["p99"] == pytest.approx(1.5, abs=BIN_S)
