"""Every outgoing message must fit the wire; one that does not is dropped and counted."""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink
from support.fakelink import FakeLink as _FakeLink

from sitl_boat.autopilot import MavCodec, Outgoing
from sitl_boat.scenario import default_scenario
from sitl_boat.sim import SimOptions, Simulation


def test_vfr_hud_throttle_is_the_unsigned_percentage_while_braking(harness) -> None:
    """The guided-timeout repro: heading + thrust 0.5, then silence; the loiter brakes and
    goes astern (negative throttle), which VFR_HUD (uint16) must report as |throttle|."""
    h = harness.ready_guided()
    q = [1.0, 0.0, 0.0, 0.0]
    for _ in range(15):
        h.send(h.gcs.set_attitude_target_encode(0, 1, 1, 39, q, 0, 0, 0, 0.5))
        h.run(0.5)
    negative = []
    h.clear()
    for _ in range(15 * 50):  # timeout, then 10+ s of loiter
        h.run(0.02)
        if h.world.actuators.throttle < -0.05:
            negative.append(h.world.actuators.throttle)
    assert "target not received last 3secs, stopping" in h.texts()
    assert negative, "the loiter never braked: the repro did not exercise astern throttle"
    throttles = [m.throttle for m in h.msgs("VFR_HUD")]
    assert all(0 <= t <= 100 for t in throttles)
    assert max(throttles) > 0


def test_codec_numbers_frames_and_drops_unpackable_ones() -> None:
    codec = MavCodec()
    hb = mavlink.MAVLink_heartbeat_message(11, 3, 1, 0, 4, 3)
    seqs = [codec.encode(hb)[4] for _ in range(3)]
    assert seqs == [0, 1, 2]
    bad = mavlink.MAVLink_vfr_hud_message(0.0, 0.0, 0, -5, 0.0, 0.0)
    assert codec.try_encode(bad) is None
    assert codec.encode_failed == {"VFR_HUD": 1}
    assert codec.encode(hb)[4] == 3  # the dropped message used no sequence number




def test_simulation_counts_and_drops_a_bad_message_and_keeps_sending(tmp_path) -> None:
    sim = Simulation(default_scenario(), SimOptions(listens=[], speedup=None,
                                                    tlog_path=tmp_path / "x.tlog"))
    link = _FakeLink()
    sim.hub.links[7] = link  # type: ignore[assignment]
    good = mavlink.MAVLink_heartbeat_message(11, 3, 1, 0, 4, 3)
    bad = mavlink.MAVLink_vfr_hud_message(0.0, 0.0, 0, 70000, 0.0, 0.0)
    nan_int = mavlink.MAVLink_mission_current_message(math.nan, 0, 0, 0)
    sim._send([Outgoing(None, good), Outgoing(None, bad), Outgoing(7, nan_int),
               Outgoing(7, good)])
    assert len(link.sent) == 2
    assert sim.autopilot.counters.encode_failed == 2
    assert link.codec.encode_failed == {"VFR_HUD": 1, "MISSION_CURRENT": 1}
