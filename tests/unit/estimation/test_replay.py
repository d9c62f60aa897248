"""Real ArduRover SITL telemetry (a tlog from ArduPilot's own simulator) through decode, the
own-ship filter and the contact tracker: real warts, no spurious rejections."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import pytest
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

TLOG = (Path(__file__).resolve().parents[3] / ".." / "shared" / "data" / "tlogs"
        / "ardurover_boat_guided_ais.tlog")
UNTIL_S = 90.0  # vehicle time: enough for the AIS traffic and the first manoeuvres


@dataclass
class Replay:
    outcomes: Counter[str] = field(default_factory=Counter)
    position_errors_m: list[float] = field(default_factory=list)
    moved_m: float = 0.0
    filter: OwnShipFilter | None = None
    tracker: ContactTracker | None = None
    end_s: float = 0.0
    ais_positions: dict[int, list[tuple[float, float, float]]] = field(default_factory=dict)


@pytest.fixture(scope="module")
def replay() -> Replay:
    out = Replay()
    log = mavutil.mavlink_connection(str(TLOG))
    t_s: float | None = None
    frame: LocalFrame | None = None
    start: tuple[float, float] | None = None
    while (msg := log.recv_match(blocking=False)) is not None:
        if (msg.get_srcSystem(), msg.get_srcComponent()) != (1, 1):
            continue  # the ground station's and companion's own messages
        if hasattr(msg, "time_boot_ms"):
            t_s = msg.time_boot_ms / 1000.0  # the vehicle's clock (SITL ran at 10x)
        if t_s is None:
            continue
        if t_s > UNTIL_S:
            break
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
                xy = frame.to_local(s.lat_deg, s.lon_deg)
                out.ais_positions.setdefault(s.mmsi, []).append((t_s - s.tslc_s, *xy))
        out.end_s = t_s
    return out


def test_own_ship_follows_the_autopilot(replay: Replay) -> None:
    o = replay.outcomes
    assert o["GLOBAL_POSITION_INT True ok"] > 300
    assert not [k for k in o if "jump" in k or "re-initialised" in k]
    assert o["rejected GLOBAL_POSITION_INT.lat"] > 0  # 0, 0 before the first fix
    assert o["rejected GPS_RAW_INT.fix_type"] > 0
    assert replay.moved_m > 20.0
    assert max(replay.position_errors_m) < 0.5
    assert replay.filter is not None
    est = replay.filter.estimate(replay.end_s)
    assert est is not None and est.valid, est


def test_contacts_from_ardupilot_sim_ais(replay: Replay) -> None:
    o = replay.outcomes
    assert not [k for k in o if k.startswith("AIS False") and "repeat" not in k], o
    assert replay.tracker is not None
    tracks = {t.mmsi: t for t in replay.tracker.tracks(replay.end_s)}
    assert len(tracks) >= 4
    for mmsi, reports in replay.ais_positions.items():
        if mmsi not in tracks or len(reports) < 5:
            continue
        # Velocity implied by the reports themselves (SIM_AIS's SOG and heading disagree
        # with how its vessels move, and it sends no COG).
        (t0, x0, y0), (t1, x1, y1) = reports[-5], reports[-1]
        vx, vy = (x1 - x0) / (t1 - t0), (y1 - y0) / (t1 - t0)
        track = tracks[mmsi]
        assert math.hypot(track.vx_mps - vx, track.vy_mps - vy) < 0.3, (mmsi, track)
