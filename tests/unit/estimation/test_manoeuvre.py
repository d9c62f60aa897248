"""A track follows a vessel getting under way, and still ignores a receiver in wrong units."""

from __future__ import annotations

import math

import pytest

from papf_companion.estimation.contacts import ContactParams, ContactTracker
from papf_companion.estimation.manoeuvre import ManoeuvreWatch
from tests.unit.estimation.test_contacts import FRAME, only, sample

NORTH = math.pi / 2


def test_a_vessel_getting_under_way_is_followed_from_its_first_report() -> None:
    """At rest reporting SOG 0, then 2 m/s on 105 deg from 7.2 s (the suites' traffic): the
    positions at rest must not hold the velocity down (they held it at 1.2 m/s, then 1.6)."""
    course = math.radians(105.0)
    v = (2.0 * math.cos(course), 2.0 * math.sin(course))
    trk = ContactTracker(ContactParams(), FRAME)
    trk.update(sample(77.7, 10.2, speed_mps=0.0, cog_enu_rad=0.0), 1.2)
    for t_s in (7.4, 17.4, 27.4):
        dt = t_s - 7.2
        r = trk.update(sample(77.7 + v[0] * dt, 10.2 + v[1] * dt, speed_mps=2.0,
                              cog_enu_rad=course), t_s)
        assert r.accepted
        track = only(trk.tracks(t_s))
        assert (track.vx_mps, track.vy_mps) == pytest.approx(v, abs=0.05)


def _hard_turn(trk: ContactTracker) -> list[float]:
    """2 m/s east for 60 s, then 2 m/s north, reports every 3 s; the northward velocity
    after each report once turned."""
    for k in range(21):
        trk.update(sample(6.0 * k, 0.0, speed_mps=2.0, cog_enu_rad=0.0,
                          position_accurate=True), 3.0 * k)
    out = []
    for k in range(1, 7):
        trk.update(sample(120.0, 6.0 * k, speed_mps=2.0, cog_enu_rad=NORTH,
                          position_accurate=True), 60.0 + 3.0 * k)
        out.append(only(trk.tracks(60.0 + 3.0 * k)).vy_mps)
    return out


def test_a_hard_turn_is_followed_from_its_second_report() -> None:
    north = _hard_turn(ContactTracker(ContactParams(), FRAME))
    slow = _hard_turn(ContactTracker(ContactParams(manoeuvre_reports=100), FRAME))
    assert north[1] > 1.6 and all(v == pytest.approx(2.0, abs=0.3) for v in north[2:])
    assert slow[1] < north[1] - 0.3  # without the watch the positions alone lag


def test_a_receiver_contradicting_the_positions_does_not_drag_the_track() -> None:
    """Positions say 3 m/s east; a receiver says 6 m/s north, report after report."""
    trk = ContactTracker(ContactParams(), FRAME)
    for k in range(10):
        trk.update(sample(30.0 * k, 0.0, speed_mps=3.0, cog_enu_rad=0.0,
                          position_accurate=True), 10.0 * k)
    for k in range(10, 20):
        r = trk.update(sample(30.0 * k, 0.0, speed_mps=6.0, cog_enu_rad=NORTH,
                              position_accurate=True), 10.0 * k)
        assert r.accepted and "position only" in r.reason
    track = only(trk.tracks(190.0))
    assert (track.vx_mps, track.vy_mps) == pytest.approx((3.0, 0.0), abs=0.1)


def test_the_watch_needs_agreeing_reports_in_a_row() -> None:
    watch = ManoeuvreWatch(consistency_mps=0.5, reports=2)
    still = (0.0, 0.0)
    assert not watch.add(0.0, 0.0, 0.0, (0.0, 2.0), False, still)  # on the track: no run
    assert watch.count == 0
    assert not watch.add(0.0, 0.0, 0.0, (0.0, 2.0), True, still)
    # a second report that disagrees with the first starts a new run
    assert not watch.add(3.0, 0.0, 6.0, (2.0, 0.0), True, still)
    assert watch.count == 1
    assert watch.add(6.0, 6.0, 6.0, (2.0, 0.0), False, still)  # positions moved 2 m/s east
    assert watch.count == 0  # the run is over once told
    # positions that side with the track, not the reports, are no manoeuvre
    assert not watch.add(0.0, 0.0, 0.0, (0.0, 4.0), True, (0.0, 2.0))
    assert not watch.add(3.0, 0.0, 6.0, (0.0, 4.0), True, (0.0, 2.0))


def test_a_drifting_vessel_keeps_its_track_instead_of_restarting() -> None:
    """Drifting east at 0.15 m/s, SOG reported on both sides of the 0.2 m/s "stopped" line:
    still at rest, so no report restarts the velocity (each restart would seed it from one
    noisy report), and the track stays a slow one."""
    trk = ContactTracker(ContactParams(), FRAME)
    sogs = (0.1, 0.3, 0.15, 0.35, 0.1, 0.25, 0.05, 0.4, 0.2, 0.1)
    for k, sog in enumerate(sogs):
        t_s = 10.0 * k
        r = trk.update(sample(0.15 * t_s, 0.0, speed_mps=sog, cog_enu_rad=0.3 * (-1) ** k,
                              position_accurate=True), t_s)
        assert r.accepted and "under way" not in r.reason
    assert only(trk.tracks(90.0)).speed_mps < 0.4


def test_a_vessel_gathering_way_slowly_restarts_once_under_way() -> None:
    """0, 0.3, 0.45 m/s (still at rest: below the 0.5 m/s under way), then 1.0 m/s east: the
    velocity restarts at that report, not at the first one past "stopped"."""
    trk = ContactTracker(ContactParams(), FRAME)
    reasons = []
    for t_s, x_m, sog in ((0.0, 0.0, 0.0), (10.0, 1.5, 0.3), (20.0, 5.25, 0.45),
                          (30.0, 12.5, 1.0)):
        r = trk.update(sample(x_m, 0.0, speed_mps=sog, cog_enu_rad=0.0,
                              position_accurate=True), t_s)
        reasons.append(r.reason)
    assert ["under way" in r for r in reasons] == [False, False, False, True]
    track = only(trk.tracks(30.0))
    assert (track.vx_mps, track.vy_mps) == pytest.approx((1.0, 0.0), abs=0.05)


def test_under_way_is_not_below_stopped() -> None:
    with pytest.raises(ValueError, match="under_way_speed_mps"):
        ContactParams(stopped_speed_mps=0.5, under_way_speed_mps=0.3)
