"""A recorded sitl_boat tlog (tests/data/tlogs, a pymavlink ground station driving the boat
with AIS traffic about) through decode, the own-ship filter and the contact tracker: the
autopilot's warts before its fix, no spurious rejections, and the vessels the scenario sails."""

from __future__ import annotations

import math
import statistics
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml
from data.record_tlogs import ATTITUDE_LEGS, GUIDED_LOG, SCENARIO
from pymavlink import mavutil

from papf_companion.estimation import ContactParams, ContactTracker, OwnShipFilter
from papf_companion.estimation.decode import decode_message
from papf_companion.estimation.samples import (
    AisSample,
    GpsQuality,
    HeadingSample,
    PositionSample,
    Rejected,
)
from papf_companion.geodesy import LocalFrame

TLOG = Path(__file__).resolve().parents[2] / "data" / "tlogs" / GUIDED_LOG
UNTIL_S = 90.0  # vehicle time: the AIS traffic and the heading-and-thrust legs
WORLD = yaml.safe_load(SCENARIO.read_text())


@dataclass
class Replay:
    outcomes: Counter[str] = field(default_factory=Counter)
    fixed_positions: int = 0
    """The vehicle's GLOBAL_POSITION_INT with a position (not 0, 0) in the replay."""
    h_acc_m: list[float] = field(default_factory=list)
    position_errors_m: list[float] = field(default_factory=list)
    moved_m: float = 0.0
    filter: OwnShipFilter | None = None
    tracker: ContactTracker | None = None
    end_s: float = 0.0


@pytest.fixture(scope="module")
def replay() -> Replay:
    out = Replay()
    log = mavutil.mavlink_connection(str(TLOG))
    t_s: float | None = None
    frame: LocalFrame | None = None
    start: tuple[float, float] | None = None
    while (msg := log.recv_match(blocking=False)) is not None:
        if (msg.get_srcSystem(), msg.get_srcComponent()) != (1, 1):
            continue  # the ground station's own messages
        if hasattr(msg, "time_boot_ms"):
            t_s = msg.time_boot_ms / 1000.0  # the vehicle's clock
        if t_s is None:
            continue
        if t_s > UNTIL_S:
            break
        if msg.get_type() == "GLOBAL_POSITION_INT" and (msg.lat, msg.lon) != (0, 0):
            out.fixed_positions += 1
        if msg.get_type() == "GPS_RAW_INT" and msg.h_acc > 0:
            out.h_acc_m.append(msg.h_acc / 1000.0)
        for s in decode_message(msg):
            if isinstance(s, Rejected):
                out.outcomes[f"rejected {msg.get_type()}.{s.field}"] += 1
                continue
            if frame is None and isinstance(s, PositionSample):
                frame = LocalFrame(s.lat_deg, s.lon_deg)
                out.filter = OwnShipFilter(frame)
                out.tracker = ContactTracker(ContactParams(), frame)
            if out.filter is None or out.tracker is None or frame is None:
                continue
            if isinstance(s, GpsQuality):
                out.filter.update_quality(s, t_s)
            elif isinstance(s, PositionSample):
                r = out.filter.update_position(s, t_s)
                out.outcomes[f"{s.source} {r.accepted} {r.reason.split(':')[0]}"] += 1
                if r.accepted and s.source == "GLOBAL_POSITION_INT":
                    x, y = frame.to_local(s.lat_deg, s.lon_deg)
                    start = start or (x, y)
                    out.moved_m = max(out.moved_m, math.hypot(x - start[0], y - start[1]))
                    est = out.filter.estimate(t_s)
                    assert est is not None
                    out.position_errors_m.append(math.hypot(est.x_m - x, est.y_m - y))
            elif isinstance(s, HeadingSample):
                out.outcomes[f"{s.source} {out.filter.update_heading(s, t_s).accepted}"] += 1
            elif isinstance(s, AisSample):
                r = out.tracker.update(s, t_s)
                out.outcomes[f"AIS {r.accepted} {r.reason}"] += 1
        out.end_s = t_s
    log.close()
    return out


def test_own_ship_follows_the_autopilot(replay: Replay) -> None:
    o = replay.outcomes
    # Every position with a fix is taken, none is a jump or a restart.
    assert o["GLOBAL_POSITION_INT True ok"] == replay.fixed_positions > 0
    assert not [k for k in o if "jump" in k or "re-initialised" in k]
    assert o["rejected GLOBAL_POSITION_INT.lat"] > 0  # 0, 0 before the first fix
    assert o["rejected GPS_RAW_INT.fix_type"] > 0
    # Half of what the first leg alone commands (thrust x WP_SPEED for its duration).
    first_from, first_to, _, thrust = ATTITUDE_LEGS[0]
    assert replay.moved_m > 0.5 * thrust * WORLD["params"]["WP_SPEED"] * (first_to - first_from)
    # The estimate stays within the GPS's own stated accuracy of every fix.
    assert max(replay.position_errors_m) < statistics.median(replay.h_acc_m)
    assert replay.filter is not None
    est = replay.filter.estimate(replay.end_s)
    assert est is not None and est.valid, est


def _scenario_velocity(vessel: dict, t_s: float) -> tuple[float, float]:
    """(east, north) m/s the scenario gives a vessel at t_s (straight courses and one-leg
    routes only, as in the recording's scenario)."""
    if t_s < vessel.get("start_time_s", 0.0) or vessel["speed_mps"] == 0.0:
        return 0.0, 0.0
    if "course_deg" in vessel:
        course = math.radians(vessel["course_deg"])
    else:
        (x0, y0), (x1, y1) = vessel["route"][:2]
        course = math.atan2(x1 - x0, y1 - y0)
    return vessel["speed_mps"] * math.sin(course), vessel["speed_mps"] * math.cos(course)


def test_contacts_follow_the_scenario_vessels(replay: Replay) -> None:
    o = replay.outcomes
    assert not [k for k in o if k.startswith("AIS False") and "repeat" not in k], o
    assert replay.tracker is not None
    tracks = {t.mmsi: t for t in replay.tracker.tracks(replay.end_s)}
    assert set(tracks) == {v["mmsi"] for v in WORLD["traffic"]}
    for vessel in WORLD["traffic"]:
        vx, vy = _scenario_velocity(vessel, replay.end_s)
        track = tracks[vessel["mmsi"]]
        # AIS sends SOG in 0.1 kn and COG in 0.1 deg; the track's velocity is filtered.
        assert math.hypot(track.vx_mps - vx, track.vy_mps - vy) < 0.3, (vessel["name"], track)
