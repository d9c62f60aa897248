"""The vehicle-time judge: one odd stamp is rejected and counted; only a stream moves it."""

from __future__ import annotations

import pytest

from papf_companion.mavlink.boottime import (
    ACCEPTED,
    JUMPED,
    LATE,
    REBOOTED,
    REJECTED,
    BootTimeJudge,
)


def stream(judge: BootTimeJudge, start_ms: int, n: int, step_ms: int = 100) -> list[str]:
    return [judge.judge_ms(start_ms + i * step_ms).kind for i in range(n)]


def test_a_single_future_stamp_is_rejected_not_adopted() -> None:
    j = BootTimeJudge()
    assert set(stream(j, 10_000, 20)) == {ACCEPTED}
    v = j.judge_ms(12_000 + (1 << 31))
    assert v.kind == REJECTED and j.rejected_ahead == 1
    assert j.newest_s == pytest.approx(11.9)
    assert stream(j, 12_000, 5) == [ACCEPTED] * 5


def test_a_single_past_stamp_is_not_a_reboot() -> None:
    j = BootTimeJudge()
    stream(j, 100_000, 10)
    assert j.judge_ms(95_000).kind == REJECTED
    assert j.reboots == 0 and j.rejected_behind == 1
    assert j.judge_ms(101_000).kind == ACCEPTED


def test_a_message_100_s_ahead_is_rejected() -> None:
    j = BootTimeJudge()
    stream(j, 100_000, 10)
    assert j.judge_ms(200_000).kind == REJECTED
    assert j.judge_ms(101_000).kind == ACCEPTED


def test_a_late_message_is_kept_but_moves_nothing() -> None:
    j = BootTimeJudge()
    stream(j, 100_000, 10)
    v = j.judge_ms(100_300)
    assert v.kind == LATE and v.usable
    assert j.newest_s == pytest.approx(100.9)


def test_a_consistent_stream_behind_is_a_reboot() -> None:
    j = BootTimeJudge(confirm=3)
    stream(j, 600_000, 10)
    kinds = stream(j, 1_000, 4)
    assert kinds == [REJECTED, REJECTED, REBOOTED, ACCEPTED]
    assert j.reboots == 1 and j.newest_s == pytest.approx(1.3)


def test_a_boot_banner_makes_the_next_step_back_a_reboot() -> None:
    j = BootTimeJudge()
    stream(j, 600_000, 10)
    j.boot_banner()
    assert j.judge_ms(1_000).kind == REBOOTED
    assert j.judge_ms(1_100).kind == ACCEPTED


def test_scattered_stamps_never_confirm() -> None:
    j = BootTimeJudge(confirm=3)
    stream(j, 600_000, 10)
    for bad in (5_000, 300_000, 20_000, 250_000, 1_000):
        assert j.judge_ms(bad).kind == REJECTED
        j.judge_ms(601_000)  # the real stream goes on between them
    assert j.reboots == 0


def test_a_long_outage_is_followed_after_a_consistent_stream() -> None:
    j = BootTimeJudge(confirm=3)
    stream(j, 100_000, 10)
    assert stream(j, 160_000, 3) == [REJECTED, REJECTED, JUMPED]
    assert j.jumps == 1


def test_the_running_clock_lets_an_outage_through_at_once() -> None:
    j = BootTimeJudge()
    stream(j, 100_000, 10)
    assert j.judge_ms(160_000, expected_s=159.0).kind == ACCEPTED


def test_the_uint32_wrap_continues_the_clock() -> None:
    j = BootTimeJudge()
    near_end = (1 << 32) - 300
    assert j.judge_ms(near_end).kind == ACCEPTED
    v = j.judge_ms(200)
    assert v.kind == ACCEPTED and v.vehicle_s == pytest.approx(((1 << 32) + 200) / 1000)
    assert j.reboots == 0


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="confirm"):
        BootTimeJudge(confirm=0)
    with pytest.raises(ValueError, match="max_step_s"):
        BootTimeJudge(max_step_s=float("nan"))


def test_a_banner_followed_by_the_old_stream_lapses() -> None:
    """ArduPilot repeats its banner on a parameter fetch: not a reboot."""
    j = BootTimeJudge()
    stream(j, 600_000, 10)
    j.boot_banner()
    assert j.judge_ms(601_000).kind == ACCEPTED
    assert j.judge_ms(595_000).kind == REJECTED and j.reboots == 0
