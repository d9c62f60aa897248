"""The numbers on damaged, re-sent and radio-delayed copies of the committed test logs.

Each copy is built in the test run (tests/unit/analysis/damage.py) from a log whose true values
are known from its clean analysis, so what the damage must not move is checked against that.
"""

from __future__ import annotations

import numpy as np
import pytest
from unit.analysis.damage import (
    auto_as_guided_go_to,
    damage_stamps,
    delay_arrivals,
    flip_bytes,
    resend_block,
)
from unit.analysis.logbuild import TLOG_DIR, boat_log, gcs_heartbeat, packer, record

from papf_companion.analysis.errors import LogError
from papf_companion.analysis.report import human_summary
from papf_companion.analysis.summary import WANTED_TYPES, analyze
from papf_companion.analysis.timebase import TIMED_TYPES
from papf_companion.analysis.tlog import MIN_DECODED_SHARE, read_tlog, scan_tlog_bytes
from papf_companion.analysis.tlog_scan import decoded_share

GUIDED_LOG = "sitl_boat_guided_ais.tlog"
MISSION_LOG = "sitl_boat_mission_gcs.tlog"
COPTER_LOG = "copter_real_flight.tlog"


def _summary(data: bytes) -> dict:
    return analyze(scan_tlog_bytes(data, WANTED_TYPES), file_name="x.tlog").summary


def _kinds(s: dict) -> dict[str, int | None]:
    return {p["kind"]: p["count"] for p in s["problems"]}


@pytest.fixture(scope="module")
def guided_clean(log_analysis) -> dict:
    return log_analysis(GUIDED_LOG).summary


# --- 1: a re-sent block must not fake a turn rate ----------------------------------------
@pytest.mark.parametrize("back_s", [3.0, 20.0])
def test_resent_block_fakes_no_turn_rate(guided_clean, back_s: float) -> None:
    """The boat turns to 090 at 46 s; that turn's samples are sent again at 52 (3 s back, within
    the reordering the clock clamps) or 66 s (20 s back, past the reboot threshold)."""
    data, n = resend_block((TLOG_DIR / GUIDED_LOG).read_bytes(), 46.0 + back_s + 3.0, back_s,
                           3.0)
    assert n > 40
    s = _summary(data)
    clean = guided_clean["travel"]
    assert s["travel"]["turn_rate"]["max_deg_per_s"] == pytest.approx(
        clean["turn_rate"]["max_deg_per_s"], rel=1e-6)
    assert s["travel"]["distance_m"] == pytest.approx(clean["distance_m"], rel=1e-6)
    assert s["log"]["reboots"] == 0
    assert _kinds(s)["vehicle_clock_resent"] == n
    assert s["log"]["duration_s"] == pytest.approx(guided_clean["log"]["duration_s"], abs=1e-6)


def test_reboot_is_still_a_reboot() -> None:
    """A boot time that goes back for good (the clock carries on from the low value) is kept."""
    data = boat_log(400, boot_ms=lambda i: 1000 + 100 * i if i < 200 else 500 + 100 * (i - 200))
    s = _summary(data)
    assert s["log"]["reboots"] == 1
    assert "vehicle_clock_resent" not in _kinds(s)
    assert s["travel"]["positions"] == 400


# --- 2: damaged stamps must not set the wall times ---------------------------------------
def test_damaged_stamps_leave_the_wall_span(log_analysis) -> None:
    """Two records in the middle and the last one stamped in the year 2589."""
    clean = log_analysis(MISSION_LOG).summary["log"]
    year_2589 = 19_500_000_000.0
    data = damage_stamps((TLOG_DIR / MISSION_LOG).read_bytes(), (1500, 3000, -1), year_2589)
    s = _summary(data)
    assert _kinds(s)["implausible_timestamps"] >= 2
    assert s["log"]["wall_start_utc"] == clean["wall_start_utc"]
    assert s["log"]["wall_end_utc"][:16] == clean["wall_end_utc"][:16]
    # The last plausible stamp of the messages read: within a record or two of the true end.
    assert s["log"]["wall_duration_s"] == pytest.approx(clean["wall_duration_s"], abs=0.1)
    assert s["link"]["gaps"] == []


# --- 3: analyse whatever decodes; refuse only when no vehicle does ----------------------
def test_badly_damaged_log_is_analysed(tmp_path) -> None:
    path = tmp_path / "flipped.tlog"
    path.write_bytes(flip_bytes((TLOG_DIR / COPTER_LOG).read_bytes(), 0.05, seed=5))
    scan = read_tlog(path, WANTED_TYPES)
    assert decoded_share(scan) < MIN_DECODED_SHARE  # the case that was refused
    s = analyze(scan, file_name=path.name).summary
    assert s["vehicle"]["type"] == "QUADROTOR"
    assert s["log"]["decoded_share"] == pytest.approx(decoded_share(scan))
    assert _kinds(s)["mostly_undecodable"] == scan.message_total > 20
    assert f"{decoded_share(scan):.2%} of the bytes decode" in human_summary(s).splitlines()[0]


def test_log_without_a_vehicle_is_refused_saying_so(tmp_path) -> None:
    """A few good frames in junk, none from a vehicle: refused, and the message says why."""
    rng = np.random.default_rng(3)
    gcs = packer(255, 190)
    data = b"".join(record(gcs_heartbeat(gcs), 1_700_000_000_000_000 + k) +
                    rng.integers(0, 0xFD, 5000, dtype=np.uint8).tobytes() for k in range(3))
    path = tmp_path / "gcs_only.tlog"
    path.write_bytes(data)
    with pytest.raises(LogError, match="nothing from a vehicle decodes"):
        read_tlog(path, WANTED_TYPES)


# --- 4: the clock rate on a radio link ---------------------------------------------------
def test_rate_of_a_real_radio_log_is_its_span_ratio(reference, log_analysis) -> None:
    """copter_real_flight.tlog came over a telemetry radio: the rate must match the ratio of
    vehicle to wall time over its longest stretch without a reboot (pymavlink's reading)."""
    ref = reference(COPTER_LOG)
    msgs = sorted((m for n in TIMED_TYPES for m in ref.of(n) if m.get_srcSystem() == 1
                   and m.get_srcComponent() == 1), key=lambda m: m._timestamp)
    boot = np.array([m.time_boot_ms for m in msgs], dtype=float) / 1000.0
    wall = np.array([m._timestamp for m in msgs])
    cut = int(np.argmin(np.diff(boot))) + 1  # the reboot
    b, w = (boot[cut:], wall[cut:]) if len(boot) - cut > cut else (boot[:cut], wall[:cut])
    span = (b[-1] - b[0]) / (w[-1] - w[0])
    assert log_analysis(COPTER_LOG).summary["log"]["vehicle_per_wall"] == pytest.approx(
        span, rel=2e-3)


def test_rate_with_a_filling_queue_is_the_span_ratio() -> None:
    """A radio's queue: the delay grows by 0.5 s over 20 s, then drains at once. Most 2 s
    stretches read 2 / 2.05 = 0.976; the rate must still be the span's."""
    data = delay_arrivals((TLOG_DIR / GUIDED_LOG).read_bytes(), lambda t: 0.025 * (t % 20.0))
    scan = scan_tlog_bytes(data, WANTED_TYPES)
    timed = sorted((m for n in TIMED_TYPES for m in scan.of(n)), key=lambda m: m._index)
    span = ((timed[-1].time_boot_ms - timed[0].time_boot_ms) / 1000.0
            / (timed[-1]._timestamp - timed[0]._timestamp))
    rate = analyze(scan).summary["log"]["vehicle_per_wall"]
    assert rate == pytest.approx(span, rel=2e-3)


# --- 5: heartbeats before the first timed message; a guided "go to" ---------------------
def test_initialising_heartbeats_keep_their_time(log_scan, log_analysis) -> None:
    s = log_analysis(GUIDED_LOG).summary
    hb = [m for m in log_scan(GUIDED_LOG).of("HEARTBEAT") if m.get_srcSystem() == 1
          and m.get_srcComponent() == 1]
    first_other = next(m for m in hb if m.custom_mode != hb[0].custom_mode)
    wall_s = first_other._timestamp - hb[0]._timestamp
    first = s["modes"][0]
    assert first["mode"] == "INITIALISING"
    assert wall_s >= 0.9
    assert first["duration_s"] == pytest.approx(wall_s * s["log"]["vehicle_per_wall"], rel=0.05)


def test_guided_go_to_is_tracked_by_nav_controller(log_analysis) -> None:
    data, sent = auto_as_guided_go_to((TLOG_DIR / MISSION_LOG).read_bytes())
    assert sent > 10
    s = _summary(data)
    g = s["guided"]
    assert g["targets_by_kind"] == {"position": sent}
    assert "NAV_CONTROLLER_OUTPUT.nav_bearing" in g["source"]
    auto = log_analysis(MISSION_LOG).summary["guided"]["heading"]
    assert g["heading"]["samples"] > 0.9 * auto["samples"]
    assert g["heading"]["error"]["mean_abs_deg"] == pytest.approx(
        auto["error"]["mean_abs_deg"], rel=0.1)
