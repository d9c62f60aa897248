"""AIS contact tracks: velocity from noisy reports at real AIS intervals, re-sends, gating,
expiry, dimensions, and the whole chain from an ArduPilot-style AIS_VESSEL message."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from papf_companion.estimation.contacts import (
    ContactParams,
    ContactTrack,
    ContactTracker,
    encounter,
)
from papf_companion.estimation.decode import decode_ais_vessel
from papf_companion.estimation.samples import AisSample
from papf_companion.geodesy import LocalFrame
from sitl_boat.autopilot.ais import vessel_info

FRAME = LocalFrame(50.78, -1.2)
MMSI = 235000002


def sample(x_m: float, y_m: float, speed_mps: float | None = None,
           cog_enu_rad: float | None = None, **over: object) -> AisSample:
    lat, lon = FRAME.to_geodetic(x_m, y_m)
    base = AisSample(mmsi=MMSI, lat_deg=lat, lon_deg=lon, cog_enu_rad=cog_enu_rad,
                     speed_mps=speed_mps, heading_enu_rad=cog_enu_rad, turn_rate_radps=None,
                     length_m=None, beam_m=None, name="CROSSER", callsign="", nav_status=0,
                     tslc_s=0.0)
    return replace(base, **over)  # type: ignore[arg-type]


def tracker() -> ContactTracker:
    return ContactTracker(ContactParams(), FRAME)


def only(tracks: list[ContactTrack]) -> ContactTrack:
    assert len(tracks) == 1
    return tracks[0]


def cv_truth(t_s: float, v: tuple[float, float]) -> tuple[float, float]:
    return 500.0 + v[0] * t_s, 450.0 + v[1] * t_s


@pytest.mark.parametrize(("interval_s", "with_sog_cog"), [(10.0, True), (10.0, False),
                                                          (2.0, True), (30.0, True)])
def test_velocity_from_noisy_reports_at_ais_intervals(interval_s: float,
                                                      with_sog_cog: bool) -> None:
    rng = np.random.default_rng(7)
    course = math.radians(-160.0)
    v = (3.0 * math.cos(course), 3.0 * math.sin(course))
    trk = tracker()
    t = 0.0
    while t <= 300.0:
        x, y = cv_truth(t, v)
        noisy = (x + rng.normal(0, 5.0), y + rng.normal(0, 5.0))
        if with_sog_cog:  # AIS quantises SOG to 0.1 kn and COG to 0.1 deg
            sog = round((3.0 + rng.normal(0, 0.1)) / 0.0514444) * 0.0514444
            cog = round(math.degrees(course + rng.normal(0, 0.02)), 1)
            s = sample(*noisy, speed_mps=sog, cog_enu_rad=math.radians(cog))
        else:
            s = sample(*noisy)
        assert trk.update(s, t).accepted
        t += interval_s
    now = t - interval_s + 0.5 * interval_s  # between reports: a real prediction
    track = only(trk.tracks(now))
    x, y = cv_truth(now, v)
    # Raw reports: 5 m per axis, SOG 0.1 m/s, COG 0.02 rad.
    assert math.hypot(track.vx_mps - v[0], track.vy_mps - v[1]) < (0.25 if with_sog_cog else 0.4)
    assert math.hypot(track.x_m - x, track.y_m - y) < 12.0
    assert track.speed_mps == pytest.approx(3.0, abs=0.4)
    assert track.n_reports == int(300.0 // interval_s) + 1
    assert track.age_s == pytest.approx(0.5 * interval_s)


def test_moored_vessel_reporting_every_3_minutes_stays_put() -> None:
    rng = np.random.default_rng(3)
    trk = tracker()
    for k in range(8):
        s = sample(300.0 + rng.normal(0, 10.0), -200.0 + rng.normal(0, 10.0), speed_mps=0.0,
                   cog_enu_rad=None, nav_status=5)
        assert trk.update(s, 180.0 * k).accepted
    track = only(trk.tracks(180.0 * 7 + 150.0))
    assert track.speed_mps < 0.2
    assert math.hypot(track.x_m - 300.0, track.y_m + 200.0) < 25.0  # fixes: 10 m per axis


def test_first_report_seeds_velocity_from_cog_sog() -> None:
    trk = tracker()
    trk.update(sample(0.0, 0.0, speed_mps=4.0, cog_enu_rad=math.pi / 2), 0.0)
    track = only(trk.tracks(10.0))
    assert (track.vx_mps, track.vy_mps) == pytest.approx((0.0, 4.0), abs=1e-9)
    assert (track.x_m, track.y_m) == pytest.approx((0.0, 40.0), abs=1e-6)
    # A heading is not a course: with SOG but no COG the velocity waits for the positions.
    trk = tracker()
    trk.update(sample(0.0, 0.0, speed_mps=2.0, cog_enu_rad=None, heading_enu_rad=0.0), 0.0)
    assert only(trk.tracks(0.0)).speed_mps == 0.0
    trk.update(sample(20.0, 0.0, speed_mps=2.0, cog_enu_rad=None, heading_enu_rad=0.0), 10.0)
    assert only(trk.tracks(10.0)).vx_mps == pytest.approx(2.0, abs=0.3)


def test_cog_sog_contradicting_the_track_is_left_out() -> None:
    """Positions say 3 m/s east; a receiver reports 6 m/s north: the update is position-only."""
    trk = tracker()
    for k in range(10):
        assert trk.update(sample(30.0 * k, 0.0, speed_mps=3.0, cog_enu_rad=0.0), 10.0 * k)\
            .accepted
    r = trk.update(sample(300.0, 0.0, speed_mps=6.0, cog_enu_rad=math.pi / 2), 100.0)
    assert r.accepted and "position only" in r.reason
    track = only(trk.tracks(100.0))
    assert (track.vx_mps, track.vy_mps) == pytest.approx((3.0, 0.0), abs=0.1)


def test_resent_reports_are_not_new_reports() -> None:
    """ArduPilot re-sends an unchanged vessel every 30 s with a growing tslc."""
    trk = tracker()
    trk.update(sample(0.0, 0.0, speed_mps=0.0, cog_enu_rad=0.0, nav_status=1), 100.0)
    r = trk.update(sample(0.0, 0.0, speed_mps=0.0, cog_enu_rad=0.0, nav_status=1, tslc_s=30.0),
                   130.0)
    assert not r.accepted and r.ignored and "repeat" in r.reason
    track = only(trk.tracks(160.0))
    assert track.age_s == pytest.approx(60.0) and track.n_reports == 1
    # The next real report (tslc back to 0), same anchored position: a new report.
    assert trk.update(sample(0.0, 0.0, speed_mps=0.0, cog_enu_rad=0.0, nav_status=1), 280.0)\
        .accepted
    assert only(trk.tracks(280.0)).n_reports == 2
    # A report dated before the last one is ignored.
    r = trk.update(sample(5.0, 5.0, tslc_s=100.0), 290.0)
    assert not r.accepted and r.ignored and "older" in r.reason


def test_report_time_comes_from_tslc() -> None:
    trk = tracker()
    trk.update(sample(0.0, 0.0, speed_mps=2.0, cog_enu_rad=0.0), 0.0)
    # Heard at t = 10 s (x = 20 m), delivered at 14 s: dt is 10 s, not 14.
    assert trk.update(sample(20.0, 0.0, speed_mps=2.0, cog_enu_rad=0.0, tslc_s=4.0), 14.0)\
        .accepted
    track = only(trk.tracks(14.0))
    assert track.age_s == pytest.approx(4.0)
    assert track.x_m == pytest.approx(28.0, abs=0.5)


def test_jumps_are_gated_then_the_track_restarts() -> None:
    trk = tracker()
    for t in range(0, 60, 10):
        assert trk.update(sample(2.0 * t, 0.0, speed_mps=2.0, cog_enu_rad=0.0), float(t))\
            .accepted
    r = trk.update(sample(2000.0, 0.0, speed_mps=2.0, cog_enu_rad=0.0), 60.0)
    assert not r.accepted and not r.ignored and "jump" in r.reason
    assert only(trk.tracks(60.0)).x_m == pytest.approx(120.0, abs=2.0)
    needed = ContactParams().reset_after_rejections
    results = [trk.update(sample(2000.0 + 20.0 * i, 0.0, speed_mps=2.0, cog_enu_rad=0.0),
                          60.0 + 10.0 * i) for i in range(1, needed)]
    assert [r.accepted for r in results] == [False] * (needed - 2) + [True]
    assert results[-1].reset
    track = only(trk.tracks(60.0 + 10.0 * (needed - 1)))
    assert track.x_m == pytest.approx(2000.0 + 20.0 * (needed - 1), abs=1e-6)
    assert track.name == "CROSSER" and track.n_reports == 1


def test_expiry_under_way_and_at_anchor() -> None:
    trk = tracker()
    trk.update(sample(0.0, 0.0, speed_mps=3.0, cog_enu_rad=0.0), 0.0)
    trk.update(sample(100.0, 0.0, speed_mps=0.0, cog_enu_rad=0.0, mmsi=2), 0.0)  # stopped
    trk.update(sample(200.0, 0.0, nav_status=5, mmsi=3), 0.0)  # moored, no speed sent
    assert [t.mmsi for t in trk.tracks(59.0)] == [2, 3, MMSI]
    assert [t.mmsi for t in trk.tracks(61.0)] == [2, 3]  # excluded, not yet removed
    assert len(trk) == 3
    assert trk.expire(61.0) == [MMSI] and len(trk) == 2
    assert trk.expire(200.0) == []
    assert [t.mmsi for t in trk.tracks(209.0)] == [2, 3]
    assert trk.expire(211.0) == [2, 3] and trk.tracks(211.0) == []


def test_dimensions_default_when_not_reported() -> None:
    trk = tracker()
    trk.update(sample(0.0, 0.0), 0.0)
    trk.update(sample(50.0, 0.0, mmsi=9, length_m=120.0, beam_m=18.0), 0.0)
    a, b = trk.tracks(0.0)
    assert (a.length_m, a.beam_m, a.dimensions_reported) == (120.0, 18.0, True)
    p = ContactParams()
    assert (b.length_m, b.beam_m, b.dimensions_reported) == (p.default_length_m,
                                                             p.default_beam_m, False)
    # A later position report without dimensions keeps the ones already heard.
    trk.update(sample(60.0, 0.0, mmsi=9), 5.0)
    assert trk.tracks(5.0)[0].length_m == 120.0


def test_bad_samples_are_refused() -> None:
    trk = tracker()
    assert "lat_deg" in trk.update(sample(0.0, 0.0, lat_deg=math.nan), 0.0).reason
    assert "t_s" in trk.update(sample(0.0, 0.0), math.inf).reason
    assert "tslc_s" in trk.update(sample(0.0, 0.0, tslc_s=-1.0), 0.0).reason
    assert len(trk) == 0


def test_encounter() -> None:
    track = ContactTrack(mmsi=1, name="", x_m=0.0, y_m=1000.0, vx_mps=0.0, vy_mps=-3.0,
                         speed_mps=3.0, course_enu_rad=-math.pi / 2, heading_enu_rad=None,
                         length_m=20.0, beam_m=6.0, pos_std_m=5.0, age_s=0.0, n_reports=3)
    cpa, tcpa, rng, bearing = encounter(track, (0.0, 0.0), (0.0, 2.0))
    assert cpa == pytest.approx(0.0, abs=1e-9) and tcpa == pytest.approx(200.0)
    assert rng == pytest.approx(1000.0) and bearing == pytest.approx(math.pi / 2)
    _, _, _, bearing = encounter(track, (100.0, 1000.0), (0.0, 0.0))
    assert bearing == pytest.approx(math.pi)


def test_whole_chain_from_ardupilot_style_ais_vessel() -> None:
    """Reports quantised and packed as AP_AIS does them, through pymavlink, into a track."""
    link = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    course_compass = math.radians(250.0)
    v = (2.5 * math.sin(course_compass), 2.5 * math.cos(course_compass))  # east, north
    trk = tracker()
    for k in range(16):
        t = 10.0 * k
        x, y = 800.0 + v[0] * t, 300.0 + v[1] * t
        lat, lon = FRAME.to_geodetic(x, y)
        report = SimpleNamespace(mmsi=MMSI, lat_deg=lat, lon_deg=lon, cog_rad=course_compass,
                                 sog_mps=2.5, heading_rad=course_compass, turn_rate_radps=0.0,
                                 length_m=20.0, beam_m=6.0, name="CROSSER", callsign="",
                                 nav_status=0)
        msg = vessel_info(report, t).message(t + 1.0)
        decoded = decode_ais_vessel(link.decode(bytearray(msg.pack(link))))
        assert isinstance(decoded, AisSample)
        assert trk.update(decoded, t + 1.0).accepted
    track = only(trk.tracks(155.0))
    x, y = 800.0 + v[0] * 155.0, 300.0 + v[1] * 155.0
    assert math.hypot(track.x_m - x, track.y_m - y) < 2.0
    assert math.hypot(track.vx_mps - v[0], track.vy_mps - v[1]) < 0.1
    assert track.heading_enu_rad == pytest.approx(math.radians(90.0 - 250.0), abs=1e-9)
    assert (track.name, track.length_m, track.beam_m) == ("CROSSER", 20.0, 6.0)


def test_params_validate() -> None:
    with pytest.raises(ValueError, match="expire_under_way_s"):
        ContactParams(expire_under_way_s=0.0)
    with pytest.raises(ValueError, match="reset_after_rejections"):
        ContactParams(reset_after_rejections=True)


def test_an_expired_contact_does_not_return_on_a_resent_old_report() -> None:
    from papf_companion.estimation.contacts import ContactParams, ContactTracker
    from papf_companion.estimation.samples import AisSample
    from papf_companion.geodesy import LocalFrame

    tracker = ContactTracker(ContactParams(), LocalFrame(50.78, -1.2))

    def report(tslc_s: float) -> AisSample:
        return AisSample(mmsi=235000009, lat_deg=50.781, lon_deg=-1.2, cog_enu_rad=0.0,
                         speed_mps=2.0, heading_enu_rad=None, turn_rate_radps=None,
                         length_m=10.0, beam_m=3.0, name="OLD", callsign="", nav_status=0,
                         tslc_s=tslc_s)

    assert tracker.update(report(0.0), 10.0).accepted
    assert [m for m in tracker.expire(100.0)] == [235000009]
    # the autopilot re-sends the same report, now 90 s old, with an expiry of 60 s under way
    result = tracker.update(report(90.0), 100.0)
    assert not result.accepted and result.ignored
    assert tracker.tracks(100.0) == []
