"""The starved-AIS watch: reports of a contact far rarer than it sends them, said once."""

from __future__ import annotations

import pytest

from papf_companion.estimation.ais_rate import (
    AisRateParams,
    AisRateWatch,
    nominal_interval_s,
)

UNDER_WAY_MPS = 3.0  # about 6 kn: a Class A vessel reports every 10 s


def feed(watch: AisRateWatch, mmsi: int, times_s: list[float], *, speed_mps: float = 3.0,
         nav_status: int = 0, range_m: float | None = 500.0) -> list:
    """Report at each time, checking after each one as the service does; the notices."""
    notices = []
    for t in times_s:
        watch.report(mmsi, t, speed_mps, nav_status, range_m)
        if (n := watch.check(t)) is not None:
            notices.append(n)
    return notices


def test_nominal_intervals_follow_the_ais_reporting_rules() -> None:
    assert nominal_interval_s(13.0, 0) == 2.0   # above 23 kn
    assert nominal_interval_s(8.0, 0) == 6.0    # above 14 kn
    assert nominal_interval_s(3.0, 0) == 10.0   # under way
    assert nominal_interval_s(None, 0) == 10.0  # no speed: assume under way
    assert nominal_interval_s(0.2, 0) == 180.0  # slow
    assert nominal_interval_s(3.0, 1) == 180.0  # at anchor, whatever the speed says


def test_a_contact_reported_at_its_own_rate_gives_no_notice() -> None:
    watch = AisRateWatch(ais_rate_hz=5.0)
    assert feed(watch, 1, [10.0 * i for i in range(30)]) == []
    assert watch.check(300.0) is None and watch.notice is None


def test_every_fourth_report_only_is_starved_and_the_notice_says_what_to_set() -> None:
    watch = AisRateWatch(ais_rate_hz=5.0)
    notices = feed(watch, 235100012, [40.0 * i for i in range(6)])
    assert len(notices) == 1
    n = notices[0]
    assert (n.mmsi, n.rule, n.observed_interval_s, n.expected_interval_s) == (
        235100012, "interval", 40.0, 10.0)
    assert n.reports == 4  # judged once it had three gaps
    text = n.text()
    assert "every 40 s" in text and "every 10 s" in text
    assert "SRn_ADSB 0" in text and "telemetry.ais_rate_hz" in text and "5 Hz" in text
    assert watch.notice is n


def test_a_class_b_vessel_every_30_s_is_not_taken_for_a_starved_one() -> None:
    watch = AisRateWatch(ais_rate_hz=5.0)
    assert feed(watch, 1, [30.0 * i for i in range(10)]) == []


def test_the_link_limit_raises_the_expectation() -> None:
    """20 contacts at 1 Hz of AIS_VESSEL: one slot per vessel every 20 s at best."""
    watch = AisRateWatch(ais_rate_hz=1.0)
    for mmsi in range(100, 119):
        watch.report(mmsi, 0.0, UNDER_WAY_MPS, 0, None)
    assert feed(watch, 1, [50.0 * i for i in range(6)], range_m=5000.0) == []
    assert watch.expected_interval_s(watch._seen[1]) == 20.0  # 20 contacts / 1 Hz
    # asked for nothing: the vessel's own interval only
    assert feed(AisRateWatch(ais_rate_hz=None), 1, [50.0 * i for i in range(6)],
                range_m=5000.0)[0].expected_interval_s == 10.0


def test_one_report_then_silence_of_a_near_vessel_under_way() -> None:
    watch = AisRateWatch(ais_rate_hz=5.0)
    feed(watch, 7, [0.0], range_m=800.0)
    assert watch.check(44.0) is None
    n = watch.check(46.0)
    assert n is not None and (n.rule, n.observed_interval_s, n.reports) == ("gap", 46.0, 1)
    assert "none for 46 s after 1" in n.text()


@pytest.mark.parametrize("why", ["far", "anchored", "slow", "no range"])
def test_silence_is_not_starvation_when_it_has_a_reason(why: str) -> None:
    kw = {"far": {"range_m": 8000.0}, "anchored": {"nav_status": 5},
          "slow": {"speed_mps": 0.3}, "no range": {"range_m": None}}[why]
    watch = AisRateWatch(ais_rate_hz=5.0)
    feed(watch, 7, [0.0], **kw)
    assert watch.check(59.0) is None


def test_the_notice_is_given_once() -> None:
    watch = AisRateWatch(ais_rate_hz=5.0)
    assert len(feed(watch, 1, [40.0 * i for i in range(6)])) == 1
    assert feed(watch, 2, [40.0 * i for i in range(6)]) == []
    assert watch.check(1000.0) is None


def test_a_forgotten_contact_starts_afresh() -> None:
    watch = AisRateWatch(ais_rate_hz=5.0)
    feed(watch, 1, [0.0, 40.0, 80.0])  # two gaps: not judged yet
    watch.forget(1)
    assert feed(watch, 1, [120.0, 130.0, 140.0, 150.0]) == []


def test_params_are_checked() -> None:
    with pytest.raises(ValueError, match="factor must be above 1"):
        AisRateParams(factor=0.5)
    with pytest.raises(ValueError, match="gap_s must be a positive number"):
        AisRateParams(gap_s=0.0)
    with pytest.raises(ValueError, match="min_gaps"):
        AisRateParams(min_gaps=0)
    watch = AisRateWatch(AisRateParams(factor=1.5, min_gaps=2))
    assert feed(watch, 1, [0.0, 20.0, 40.0])[0].observed_interval_s == 20.0
