"""Pre-flight checks: what the autopilot reported -> one finding per check, OK or what to set.

Pure: `run_checks(observed, settings)` takes what `preflight.session` gathered from the link
(parameters, heartbeat, message counts over a window of vehicle time, GPS and EKF reports, AIS
vessels heard) and returns findings, the way ArduPilot's pre-arm checks report: each one
names the parameter and the value to set, and says why. A finding is `required` when guided
operation is unsafe or impossible without it; the others are advice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from papf_companion.mavlink.readiness import ekf_problem

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
FRAME_CLASS_BOAT = 2
SERIAL_PROTOCOL_MAVLINK2 = 2
ROVER_GUIDED_TIMEOUT_S = 3.0
MAX_SANE_WP_SPEED_MPS = 15.0
"""About 29 kn: beyond this a small USV steered around traffic by this planner is untested."""
FS_ACTIONS_THAT_STOP = {1: "RTL", 2: "Hold", 3: "SmartRTL or RTL", 4: "SmartRTL or Hold",
                        6: "Loiter or Hold"}
MAX_FS_TIMEOUT_S = 5.0
RATE_MARGIN = 0.8
"""A stream counts as delivered at 80 % of the rate asked for (jitter, a window's edges)."""
MIN_FIX_TYPE = 3

# What a serial port's SERIALn_BAUD means (ArduPilot's AP_SerialManager::map_baudrate).
BAUD_CODES = {1: 1200, 2: 2400, 4: 4800, 9: 9600, 19: 19200, 38: 38400, 57: 57600,
              111: 111100, 115: 115200, 230: 230400, 256: 256000, 460: 460800, 500: 500000,
              921: 921600, 1500: 1500000, 2000: 2000000}


def baud_of_code(code: float) -> int:
    """SERIALn_BAUD -> bits per second (codes above 2000 are the rate itself)."""
    value = int(code)
    return BAUD_CODES.get(value, value if value > 2000 else value * 1000)


@dataclass(frozen=True)
class Finding:
    name: str
    ok: bool
    text: str
    required: bool = True

    def line(self) -> str:
        tag = "OK  " if self.ok else ("FAIL" if self.required else "WARN")
        return f"{tag} {self.name}: {self.text}"


@dataclass(frozen=True)
class Settings:
    """What the companion will ask of the autopilot (defaults: config/service.yaml's)."""

    serial_port: int = 2
    """The autopilot's SERIALn the companion is wired to (TELEM2 is SERIAL2)."""
    url_baud: int | None = None
    """The baud of a serial --connect URL (None: a network URL, the rate is the router's)."""
    system_id: int = 1
    guidance_rate_hz: float = 5.0
    planner_max_speed_mps: float = 3.5
    rates_hz: dict[str, float] = field(default_factory=lambda: {
        "GLOBAL_POSITION_INT": 5.0, "ATTITUDE": 10.0, "VFR_HUD": 2.0, "GPS_RAW_INT": 2.0})
    """Messages and the rates the service requests (SET_MESSAGE_INTERVAL)."""
    ais_wanted: bool = True
    nmea_source: str | None = None


@dataclass
class Observed:
    """What the link gave within the window."""

    autopilot: int | None = None
    vehicle_type: int | None = None
    params: dict[str, float] = field(default_factory=dict)
    window_s: float = 0.0
    """Vehicle seconds the message counts cover."""
    counts: dict[str, int] = field(default_factory=dict)
    gps_fix_type: int | None = None
    gps_satellites: int | None = None
    ekf_flags: int | None = None
    prearm_ok: bool | None = None
    ais_mmsis: set[int] = field(default_factory=set)


def _param(obs: Observed, name: str) -> float | None:
    value = obs.params.get(name)
    return value if value is not None and math.isfinite(value) else None


def _missing(name: str, why: str) -> Finding:
    return Finding(name, False, f"not reported by the autopilot ({why})")


def _frame(obs: Observed) -> list[Finding]:
    out = []
    if obs.autopilot != MAV_AUTOPILOT_ARDUPILOTMEGA:
        out.append(Finding("autopilot", False, f"HEARTBEAT autopilot {obs.autopilot}, not "
                           "ArduPilot (3): these checks and the guided commands are ArduRover's"))
    fc = _param(obs, "FRAME_CLASS")
    if fc is None:
        out.append(_missing("FRAME_CLASS", "a Rover has it; is this ArduRover?"))
    elif int(fc) != FRAME_CLASS_BOAT:
        out.append(Finding("FRAME_CLASS", False, f"is {fc:g}: set FRAME_CLASS = 2 (boat), so "
                           "the vehicle holds its position in GUIDED when targets stop and "
                           "uses boat navigation"))
    else:
        out.append(Finding("FRAME_CLASS", True, "2 (boat)"))
    return out


def _speeds(obs: Observed, s: Settings) -> list[Finding]:
    out = []
    wp = _param(obs, "WP_SPEED")
    if wp is None:
        out.append(_missing("WP_SPEED", "the service scales and caps its speed by it"))
    elif not 0.0 < wp <= MAX_SANE_WP_SPEED_MPS:
        out.append(Finding("WP_SPEED", False, f"is {wp:g} m/s: set WP_SPEED to the boat's "
                           f"safe top speed under autopilot, > 0 and <= {MAX_SANE_WP_SPEED_MPS:g}"
                           " m/s; the service never commands faster and sends thrust = "
                           "speed / WP_SPEED"))
    elif wp < s.planner_max_speed_mps:
        out.append(Finding("WP_SPEED", False, f"{wp:g} m/s is below the planner's "
                           f"max_speed_mps {s.planner_max_speed_mps:g}: the service stays "
                           f"at or under {wp:g} m/s; set WP_SPEED >= "
                           f"{s.planner_max_speed_mps:g} or lower planner.max_speed_mps",
                           required=False))
    else:
        out.append(Finding("WP_SPEED", True, f"{wp:g} m/s"))
    period_s = 1.0 / s.guidance_rate_hz
    gt = _param(obs, "GUID_TIMEOUT")
    if gt is None:
        out.append(Finding("GUID_TIMEOUT", period_s <= ROVER_GUIDED_TIMEOUT_S / 4,
                           f"no such parameter (Rover): its fixed {ROVER_GUIDED_TIMEOUT_S:g} s "
                           f"applies; guidance period {period_s:g} s"))
    elif not 4 * period_s <= gt <= 10.0:
        out.append(Finding("GUID_TIMEOUT", False, f"is {gt:g} s: set GUID_TIMEOUT between "
                           f"{4 * period_s:g} s (4 guidance periods, so one late target does "
                           "not stop the boat) and 10 s (so a dead companion stops it soon)"))
    else:
        out.append(Finding("GUID_TIMEOUT", True, f"{gt:g} s"))
    return out


def _failsafes(obs: Observed) -> list[Finding]:
    out = []
    action = _param(obs, "FS_ACTION")
    if action is None:
        out.append(_missing("FS_ACTION", "the failsafe action"))
    elif int(action) not in FS_ACTIONS_THAT_STOP:
        out.append(Finding("FS_ACTION", False, f"is {action:g}: set FS_ACTION = 2 (Hold) or "
                           "6 (Loiter or Hold), so a lost ground-station or RC link stops "
                           "the boat instead of letting it run on (0) or disarming it (5)"))
    else:
        out.append(Finding("FS_ACTION", True,
                           f"{action:g} ({FS_ACTIONS_THAT_STOP[int(action)]})"))
    timeout = _param(obs, "FS_TIMEOUT")
    if timeout is None:
        out.append(_missing("FS_TIMEOUT", "how long a link may be silent"))
    elif not 0.0 < timeout <= MAX_FS_TIMEOUT_S:
        out.append(Finding("FS_TIMEOUT", False, f"is {timeout:g} s: set FS_TIMEOUT <= "
                           f"{MAX_FS_TIMEOUT_S:g} s (default 1.5), so a failsafe acts "
                           "before the boat has covered much water"))
    else:
        out.append(Finding("FS_TIMEOUT", True, f"{timeout:g} s"))
    gcs = _param(obs, "FS_GCS_ENABLE")
    if gcs is None:
        out.append(_missing("FS_GCS_ENABLE", "the ground-station failsafe"))
    elif int(gcs) == 0:
        out.append(Finding("FS_GCS_ENABLE", False, "is 0: set FS_GCS_ENABLE = 1, so losing "
                           "the operator's ground station for FS_TIMEOUT triggers FS_ACTION "
                           "(it arms only once a ground station has been heard)"))
    else:
        out.append(Finding("FS_GCS_ENABLE", True, f"{gcs:g}"))
    ekf = _param(obs, "FS_EKF_ACTION")
    if ekf is None:
        out.append(_missing("FS_EKF_ACTION", "the EKF failsafe"))
    elif int(ekf) != 1:
        out.append(Finding("FS_EKF_ACTION", False, f"is {ekf:g}: set FS_EKF_ACTION = 1 "
                           "(Hold), so a position estimate gone bad stops the boat"))
    else:
        out.append(Finding("FS_EKF_ACTION", True, "1 (Hold)"))
    thr = _param(obs, "FS_THR_ENABLE")
    if thr is not None and int(thr) == 0:
        out.append(Finding("FS_THR_ENABLE", False, "is 0: set FS_THR_ENABLE = 1 if an RC "
                           "transmitter is the safety pilot's override", required=False))
    elif thr is not None:
        out.append(Finding("FS_THR_ENABLE", True, f"{thr:g}", required=False))
    return out


def _serial(obs: Observed, s: Settings) -> list[Finding]:
    n = s.serial_port
    out = []
    sysid = _param(obs, "SYSID_THISMAV")
    if sysid is not None and int(sysid) != s.system_id:
        out.append(Finding("SYSID_THISMAV", False, f"is {sysid:g} but the companion speaks as "
                           f"system {s.system_id}: set SYSID_THISMAV = {s.system_id} or "
                           f"connection.source_system = {sysid:g}"))
    elif sysid is not None:
        out.append(Finding("SYSID_THISMAV", True, f"{sysid:g}"))
    proto_name, baud_name = f"SERIAL{n}_PROTOCOL", f"SERIAL{n}_BAUD"
    proto = _param(obs, proto_name)
    if proto is None:
        out.append(_missing(proto_name, f"the companion's port; use --serial-port N if it is "
                            f"not SERIAL{n}"))
    elif int(proto) != SERIAL_PROTOCOL_MAVLINK2:
        out.append(Finding(proto_name, False, f"is {proto:g}: set {proto_name} = 2 (MAVLink 2) "
                           "on the port the companion is wired to; the service speaks "
                           "MAVLink 2"))
    else:
        out.append(Finding(proto_name, True, "2 (MAVLink 2)"))
    baud = _param(obs, baud_name)
    if baud is None:
        out.append(_missing(baud_name, "the companion port's rate"))
        return out
    bps = baud_of_code(baud)
    if s.url_baud is not None and bps != s.url_baud:
        out.append(Finding(baud_name, False, f"is {baud:g} ({bps} baud) but the companion "
                           f"opens its port at {s.url_baud}: set {baud_name} = "
                           f"{_code_of(s.url_baud)} or change the URL's baud"))
    elif bps < 115200:
        out.append(Finding(baud_name, False, f"{baud:g} ({bps} baud) is slow for the "
                           f"companion's streams and targets: set {baud_name} = 921 (921600) "
                           "on a wired UART", required=s.url_baud is not None))
    else:
        out.append(Finding(baud_name, True, f"{baud:g} ({bps} baud)"))
    return out


def _code_of(bps: int) -> int:
    for code, rate in BAUD_CODES.items():
        if rate == bps:
            return code
    return bps


def _rates(obs: Observed, s: Settings) -> list[Finding]:
    out = []
    window = obs.window_s
    for name, wanted in s.rates_hz.items():
        if wanted <= 0.0:
            continue
        got = obs.counts.get(name, 0) / window if window > 0 else 0.0
        required = name in ("GLOBAL_POSITION_INT", "ATTITUDE")
        if got >= RATE_MARGIN * wanted:
            out.append(Finding(f"rate {name}", True, f"{got:.1f} Hz (asked {wanted:g} Hz)",
                               required=required))
            continue
        why = ("each report runs a guidance cycle" if name == "GLOBAL_POSITION_INT"
               else "the heading the planner turns from" if name == "ATTITUDE"
               else "a fallback and fix quality")
        out.append(Finding(f"rate {name}", False, f"{got:.1f} Hz over {window:g} s, asked "
                           f"{wanted:g} Hz ({why}): the autopilot refused the message "
                           f"interval or the link is full; check SERIAL{s.serial_port}_BAUD "
                           "and the router", required=required))
    return out


def _navigation(obs: Observed) -> list[Finding]:
    out = []
    if obs.gps_fix_type is None:
        out.append(Finding("GPS", False, "no GPS_RAW_INT received"))
    elif obs.gps_fix_type < MIN_FIX_TYPE:
        out.append(Finding("GPS", False, f"fix type {obs.gps_fix_type}, needs a 3D fix (3+): "
                           "wait for the fix, check the antenna's view of the sky"))
    else:
        sats = "" if obs.gps_satellites is None else f", {obs.gps_satellites} satellites"
        out.append(Finding("GPS", True, f"fix type {obs.gps_fix_type}{sats}"))
    if obs.ekf_flags is None:
        out.append(Finding("EKF", False, "no EKF_STATUS_REPORT received"))
    else:
        problem = ekf_problem(obs.ekf_flags)
        out.append(Finding("EKF", problem is None, problem or
                           f"attitude, velocity and absolute position (flags {obs.ekf_flags})"))
    if obs.prearm_ok is False:
        out.append(Finding("pre-arm", False, "the autopilot's own pre-arm checks fail (see "
                           "its PreArm: messages in the ground station)", required=False))
    elif obs.prearm_ok:
        out.append(Finding("pre-arm", True, "the autopilot's own checks pass", required=False))
    return out


def _ais(obs: Observed, s: Settings) -> list[Finding]:
    ais_type = _param(obs, "AIS_TYPE")
    kind = "" if ais_type is None else f" (AIS_TYPE {ais_type:g})"
    if obs.ais_mmsis:
        return [Finding("AIS", True, f"{len(obs.ais_mmsis)} vessels heard via AIS_VESSEL"
                        f"{kind}", required=False)]
    if s.nmea_source:
        return [Finding("AIS", True, f"no AIS_VESSEL{kind}; contacts come from the NMEA feed "
                        f"{s.nmea_source} (not checked here)", required=False)]
    if not s.ais_wanted:
        return [Finding("AIS", True, "not used (telemetry.ais: false)", required=False)]
    hint = ("AIS_TYPE = 1 and the receiver's SERIALn_PROTOCOL = 40 on the autopilot, or "
            "contacts.nmea for a receiver on the companion")
    return [Finding("AIS", False, f"no AIS_VESSEL in {obs.window_s:g} s{kind}: no traffic in "
                    f"range, or no receiver: {hint}", required=False)]


def run_checks(obs: Observed, settings: Settings) -> list[Finding]:
    """Every finding, in the order a person setting up the boat would work through them."""
    return [*_frame(obs), *_speeds(obs, settings), *_failsafes(obs), *_serial(obs, settings),
            *_rates(obs, settings), *_navigation(obs), *_ais(obs, settings)]


def passed(findings: list[Finding]) -> bool:
    """True when every required finding is OK (advice may still say WARN)."""
    return all(f.ok for f in findings if f.required)
