"""MAVLink 2 signing end to end on a real sitl-boat process (ArduPilot's side of it).

A ground station sets the key with SETUP_SIGNING; from then on the simulator signs what it
sends and drops what is unsigned or signed with another key, so a stranger on the same links
(system 77) can neither change the mode nor steer; the key survives a restart through the
state file. Driven by vehicle time in lockstep; wall-clock limits only guard against hangs.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import threading
import time
from pathlib import Path
from typing import Any

from pymavlink import mavutil
from support.mavclient import connect, join_lockstep, wait_for

GUARD_S = 60.0
PASSPHRASE = "sea-trial-7"
KEY = hashlib.sha256(PASSPHRASE.encode("ascii")).digest()
MANUAL, GUIDED, HOLD = 0, 15, 4
STRANGER = 77


def _signing_now() -> int:
    return int((time.time() - 1_420_070_400) * 100_000)


def _sign(m: mavutil.mavfile, key: bytes, link_id: int = 1) -> None:
    m.setup_signing(key, sign_outgoing=True, link_id=link_id,
                    allow_unsigned_callback=lambda *_: True)


def _set_key(m: mavutil.mavfile) -> None:
    """What MAVProxy's `signing setup PASSPHRASE` does: SETUP_SIGNING, then sign locally."""
    m.mav.setup_signing_send(1, 1, list(KEY), _signing_now())
    _sign(m, KEY)


def _stranger(port: int, key: bytes | None = None) -> mavutil.mavfile:
    s = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=STRANGER,
                                   source_component=190, autoreconnect=False)
    if key is not None:
        _sign(s, key, link_id=3)
    return s


def _heartbeat(m: mavutil.mavfile) -> Any:
    return wait_for(m, lambda h: h.get_srcComponent() == 1, "HEARTBEAT", GUARD_S)


def _guided_and_armed(m: mavutil.mavfile) -> None:
    m.mav.request_data_stream_send(1, 1, 0, 10, 1)
    wait_for(m, lambda e: e.flags & 16, "EKF_STATUS_REPORT", GUARD_S)
    m.mav.command_long_send(1, 1, 176, 0, 1, GUIDED, 0, 0, 0, 0, 0)
    wait_for(m, lambda a: a.command == 176 and a.result == 0, "COMMAND_ACK", GUARD_S)
    m.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
    wait_for(m, lambda a: a.command == 400 and a.result == 0, "COMMAND_ACK", GUARD_S)


def _attack(s: mavutil.mavfile) -> None:
    """The stranger's DO_SET_MODE (HOLD), SET_MODE and a turn to the south."""
    s.mav.command_long_send(1, 1, 176, 0, 1, HOLD, 0, 0, 0, 0, 0)
    s.mav.set_mode_send(1, 1, HOLD)
    yaw = math.pi
    s.mav.set_attitude_target_send(0, 1, 1, 39, [math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)],
                                   0, 0, 0, 0.8)


def _steer_north_while(m: mavutil.mavfile, s: mavutil.mavfile, vehicle_s: float,
                       vehicle: Any) -> tuple[list[float], list[int], int]:
    """The ground station holds heading north; the stranger attacks every 0.5 s of vehicle
    time. Returns the headings (deg) and modes seen, and acks addressed to the stranger."""
    headings: list[float] = []
    modes: list[int] = []
    acks_to_stranger = [0]
    sent: list[int] = []

    def each(msg: Any, now_ms: int) -> None:
        kind = msg.get_type()
        if kind == "VFR_HUD":
            headings.append(float(msg.heading))
        elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
            modes.append(int(msg.custom_mode))
        if now_ms >= 0 and (not sent or now_ms >= sent[-1] + 500):
            m.mav.set_attitude_target_send(0, 1, 1, 39, [1, 0, 0, 0], 0, 0, 0, 0.5)
            _attack(s)
            sent.append(now_ms)

    vehicle.read_for(m, vehicle_s, each)
    while True:  # the vehicle answers a command on the link it came from
        msg = s.recv_msg()
        if msg is None:
            break
        if msg.get_type() == "COMMAND_ACK" and msg.target_system == STRANGER:
            acks_to_stranger[0] += 1
    return headings, modes, acks_to_stranger[0]


def _heading_error_deg(h: float) -> float:
    return abs((h + 180.0) % 360.0 - 180.0)


def test_without_a_key_a_stranger_steers_the_boat(sitl, vehicle) -> None:
    """The threat, shown: with no key set the stranger's HOLD and turn are obeyed."""
    m = connect(sitl.port, lockstep=True, timeout_s=GUARD_S)
    _guided_and_armed(m)
    s = _stranger(sitl.port)
    _, modes, acks = _steer_north_while(m, s, 3.0, vehicle)
    assert HOLD in modes and acks >= 1
    s.close()
    m.close()


def test_with_a_key_a_strangers_mode_changes_and_targets_change_nothing(
        sitl_factory, vehicle, tmp_path: Path) -> None:
    state = tmp_path / "sim-state.json"
    sitl = sitl_factory("--lockstep", "--scenario", str(Path(__file__).with_name(
        "fast_boot.yaml")), "--state", str(state))
    m = connect(sitl.port, lockstep=True, timeout_s=GUARD_S)
    _set_key(m)
    assert _heartbeat(m).get_signed()  # the vehicle signs from now on
    _guided_and_armed(m)  # our signed commands are taken
    for key in (None, hashlib.sha256(b"not-the-key").digest()):
        s = _stranger(sitl.port, key)
        headings, modes, acks = _steer_north_while(m, s, 10.0, vehicle)
        assert set(modes) == {GUIDED} and acks == 0
        assert max(_heading_error_deg(h) for h in headings[len(headings) // 2:]) < 20.0
        s.close()
    m.close()
    stored = json.loads(state.read_text())
    assert stored["signing"]["key_hex"] == KEY.hex()
    assert os.stat(state).st_mode & 0o077 == 0


def test_the_key_survives_a_restart(sitl_factory, vehicle, tmp_path: Path) -> None:
    state = tmp_path / "sim-state.json"
    fast = str(Path(__file__).with_name("fast_boot.yaml"))
    first = sitl_factory("--lockstep", "--scenario", fast, "--state", str(state))
    m = connect(first.port, lockstep=True, timeout_s=GUARD_S)
    _set_key(m)
    _heartbeat(m)
    m.close()
    first.proc.terminate()
    first.proc.wait(10)
    second = sitl_factory("--lockstep", "--scenario", fast, "--state", str(state))
    unsigned = connect(second.port, timeout_s=GUARD_S)  # it hears the signed heartbeats
    assert _heartbeat(unsigned).get_msgbuf()[2] & mavutil.mavlink.MAVLINK_IFLAG_SIGNED
    unsigned.mav.command_long_send(1, 1, 176, 0, 1, HOLD, 0, 0, 0, 0, 0)
    signed = mavutil.mavlink_connection(f"tcp:127.0.0.1:{second.port}", source_system=255,
                                        source_component=190, autoreconnect=False)
    _sign(signed, KEY)
    join_lockstep(signed)
    signed.mav.request_data_stream_send(1, 1, 0, 4, 1)
    acks: list[Any] = []
    vehicle.read_for(signed, 3.0, lambda msg, _: acks.append(msg)
                     if msg.get_type() == "COMMAND_ACK" else None)
    assert acks == []  # the unsigned DO_SET_MODE was dropped
    signed.mav.command_long_send(1, 1, 176, 0, 1, MANUAL, 0, 0, 0, 0, 0)
    wait_for(signed, lambda a: a.command == 176 and a.result == 0, "COMMAND_ACK", GUARD_S)
    signed.close()
    unsigned.close()


def test_mavproxy_with_the_same_key_is_still_the_ground_station(
        sitl_factory, vehicle, tmp_path: Path) -> None:
    """`signing key PASSPHRASE` in MAVProxy, then `mode HOLD`: the vehicle obeys it."""
    from support.processes import BIN

    state = tmp_path / "sim-state.json"
    fast = str(Path(__file__).with_name("fast_boot.yaml"))
    sitl = sitl_factory("--lockstep", "--scenario", fast, "--state", str(state))
    m = connect(sitl.port, lockstep=True, timeout_s=GUARD_S)
    _set_key(m)
    m.mav.request_data_stream_send(1, 1, 0, 4, 1)
    assert _heartbeat(m).get_signed()
    proxy = subprocess.Popen(
        [str(BIN / "mavproxy.py"), f"--master=tcp:127.0.0.1:{sitl.port}",
         "--source-system=250", f"--state-basedir={tmp_path}",
         "--default-modules=signing,mode,cmdlong", "--streamrate=-1"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, cwd=tmp_path)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(proxy.stdout.readline, "")),
                              daemon=True)
    reader.start()
    assert proxy.stdin is not None
    try:
        proxy.stdin.write(f"signing key {PASSPHRASE}\n")
        proxy.stdin.flush()
        vehicle.read_until(m, lambda *_: any("online system 1" in ln for ln in lines))
        proxy.stdin.write("mode HOLD\n")
        proxy.stdin.flush()
        vehicle.read_until(m, lambda h, _: h.get_type() == "HEARTBEAT"
                           and h.get_srcComponent() == 1 and h.custom_mode == HOLD)
        # MAVProxy prints the ACK after the vehicle has switched: give its output a moment
        # (a guard against a loaded machine, not a bound the test judges)
        guard = time.monotonic() + GUARD_S
        while not any("DO_SET_MODE: ACCEPTED" in ln for ln in lines) and \
                time.monotonic() < guard and proxy.poll() is None:
            time.sleep(0.05)
    finally:
        proxy.kill()
        proxy.wait(10)
        reader.join(10)
    assert any("DO_SET_MODE: ACCEPTED" in ln for ln in lines), "".join(lines)
    m.close()


def test_the_service_signs_and_requires_signatures_on_a_voyage(tmp_path: Path) -> None:
    """The service with `require_signed` and the simulator with the same key: the voyage is
    made, and every frame the service sent the vehicle was signed."""
    from support.loop import run_loop, tlog_messages

    key_file = tmp_path / "signing.key"
    key_file.write_text(PASSPHRASE + "\n")
    os.chmod(key_file, 0o600)
    state = tmp_path / "sim-state.json"
    state.write_text(json.dumps({"signing": {"key_hex": KEY.hex(), "timestamp": 0}}))
    result = run_loop(tmp_path, "open_water.yaml", max_wall_s=240.0,
                      overrides={"connection": {"signing_key_file": str(key_file),
                                                "require_signed": True}},
                      sitl_args=("--state", str(state)))
    assert result.service_rc == 0, result.service_stderr
    assert result.events_of("finished"), result.events[-5:]
    from_service = [m for m in tlog_messages(result.out / "vehicle.tlog")
                    if m.get_srcComponent() == 191]
    assert len(from_service) > 100
    assert all(m.get_msgbuf()[2] & mavutil.mavlink.MAVLINK_IFLAG_SIGNED for m in from_service)
