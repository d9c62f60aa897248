"""Bad-data totals reach the log periodically and at exit (they were counted, never shown)."""

from __future__ import annotations

from collections import Counter

from papf_companion.service.baddata import BadDataReport, flatten


def test_reports_what_grew_once_a_period_and_everything_at_exit() -> None:
    codec = Counter(received=100, bad_crc=0)
    link = Counter(other_source=0)
    report = BadDataReport(period_s=60.0)
    assert report.due(0.0, flatten(codec=codec, link=link)) is None
    codec["bad_crc"] += 3
    assert report.due(30.0, flatten(codec=codec, link=link)) is None  # not yet a period
    s = report.due(61.0, flatten(codec=codec, link=link))
    assert s is not None and s.since_last == {"codec.bad_crc": 3}
    assert "codec.received" not in s.totals
    assert report.due(130.0, flatten(codec=codec, link=link)) is None  # nothing new
    link["other_source"] += 7
    s = report.due(200.0, flatten(codec=codec, link=link))
    assert s is not None and s.since_last == {"link.other_source": 7}
    assert s.line() == "bad data since the last report: link.other_source 7"
    end = report.final(210.0, flatten(codec=codec, link=link))
    assert end.totals == {"codec.bad_crc": 3, "link.other_source": 7}
    assert end.line() == "bad data, totals: codec.bad_crc 3, link.other_source 7"
