"""Simulated-time pacing: real time, speed-up and lockstep."""

from __future__ import annotations

import pytest

from sitl_boat.clock import FrameClock


class FakeWall:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_speedup_paces_frames_against_the_wall() -> None:
    wall = FakeWall()
    clock = FrameClock(0.02, 10.0, wall=wall)
    assert clock.wall_wait_s() == 0.0
    clock.advance()
    assert clock.wall_wait_s() == pytest.approx(0.002)
    wall.t += 0.002
    assert clock.wall_wait_s() == pytest.approx(0.0)
    assert clock.sim_time_s == pytest.approx(0.02)


def test_lockstep_never_waits_and_reanchors_when_late() -> None:
    wall = FakeWall()
    lock = FrameClock(0.02, None, wall=wall)
    for _ in range(100):
        lock.advance()
        assert lock.wall_wait_s() == 0.0
    assert lock.sim_time_s == pytest.approx(2.0)
    rt = FrameClock(0.02, 1.0, wall=wall)
    wall.t += 10.0  # the machine stalled: do not race to catch up
    assert rt.wall_wait_s() == 0.0
    rt.advance()
    assert rt.wall_wait_s() == pytest.approx(0.02)


def test_set_speedup_changes_pacing() -> None:
    wall = FakeWall()
    clock = FrameClock(0.02, 1.0, wall=wall)
    clock.set_speedup(100.0)
    clock.advance()
    assert clock.wall_wait_s() == pytest.approx(0.0002)
    with pytest.raises(ValueError):
        clock.set_speedup(0.0)
