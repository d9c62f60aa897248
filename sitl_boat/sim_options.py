"""A run's options (the CLI's flags) and the simulator's own SIM_ parameters.

Kept apart from the main loop (sitl_boat.sim) because the CLI, the scenario's ``params`` and
the autopilot's parameter table all meet here: what a SIM_ value changes is decided before
the run starts.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from sitl_boat.autopilot.estimate import DEFAULT_EKF_SETTLE_S
from sitl_boat.autopilot.params import ParamSpec, ParamType
from sitl_boat.link import Endpoint
from sitl_boat.lockstep import DEFAULT_TIMEOUT_S
from sitl_boat.scenario import Scenario

DEFAULT_PHYSICS_HZ = 50.0
BOOT_TIME_MAX_S = 3600.0


@dataclass
class SimOptions:
    """Run-time options (the CLI's flags)."""

    listens: list[Endpoint] = field(default_factory=lambda: [Endpoint("tcp", "127.0.0.1",
                                                                      5760)])
    outs: list[Endpoint] = field(default_factory=list)
    speedup: float | None = 1.0
    """Simulated seconds per wall second; None = lockstep."""
    duration_s: float | None = None
    seed: int | None = None
    truth_path: Path | None = None
    tlog_path: Path | None = None
    physics_hz: float = DEFAULT_PHYSICS_HZ
    epoch_unix_s: float | None = None
    lockstep_timeout_s: float = DEFAULT_TIMEOUT_S
    """Lockstep: wall seconds a joined client may take to answer before the sim goes on."""
    nmea_out: Endpoint | None = None
    """Also send the AIS receiver's traffic as NMEA AIVDM to this UDP address."""
    state_path: Path | None = None
    """What survives a restart (the MAVLink signing key and timestamp), as JSON."""


def sim_param_specs(scenario: Scenario, options: SimOptions, settle_s: float,
                    seed: int) -> list[ParamSpec]:
    """The simulator's own SIM_ parameters.

    SIM_SPEEDUP, SIM_GPS_LOCK_S and SIM_EKF_SETTLE_S may be changed with PARAM_SET; the two
    boot times only matter until the GPS has its first fix / the estimate is good.
    """
    speedup = options.speedup if options.speedup is not None else 0.0
    return [
        ParamSpec("SIM_SPEEDUP", ParamType.REAL32, speedup, minimum=0.0, maximum=10000.0,
                  read_only=options.speedup is None,
                  doc="simulated s per wall s; 0 = lockstep (read-only then)"),
        ParamSpec("SIM_RATE_HZ", ParamType.REAL32, options.physics_hz, read_only=True,
                  doc="physics frames per simulated second"),
        ParamSpec("SIM_GPS_LOCK_S", ParamType.REAL32, scenario.sensors.gps_lock_time_s,
                  minimum=0.0, maximum=BOOT_TIME_MAX_S,
                  doc="simulated s from boot to a 3-D GPS fix"),
        ParamSpec("SIM_GPS_RATE_HZ", ParamType.REAL32, scenario.sensors.gps_rate_hz,
                  read_only=True),
        ParamSpec("SIM_EKF_SETTLE_S", ParamType.REAL32, settle_s, minimum=0.0,
                  maximum=BOOT_TIME_MAX_S,
                  doc="s of 3-D fix before the position estimate is good"),
        ParamSpec("SIM_SEED", ParamType.INT32, float(seed), read_only=True),
        ParamSpec("SIM_TRAFFIC_N", ParamType.INT16, float(len(scenario.traffic)),
                  read_only=True, doc="number of traffic vessels"),
    ]


_SCENARIO_SIM_KEYS = {"SIM_SPEEDUP", "SIM_RATE_HZ", "SIM_GPS_LOCK_S", "SIM_GPS_RATE_HZ",
                      "SIM_EKF_SETTLE_S"}


def apply_sim_overrides(scenario: Scenario, options: SimOptions,
                        speedup_from_cli: bool) -> tuple[Scenario, SimOptions, float]:
    """Scenario ``params`` may set SIM_ values that shape the world; fold them in first."""
    params = dict(scenario.params)
    sensors = scenario.sensors
    settle = DEFAULT_EKF_SETTLE_S
    if "SIM_GPS_LOCK_S" in params:
        sensors = dataclasses.replace(sensors, gps_lock_time_s=float(params["SIM_GPS_LOCK_S"]))
    if "SIM_GPS_RATE_HZ" in params:
        sensors = dataclasses.replace(sensors, gps_rate_hz=float(params["SIM_GPS_RATE_HZ"]))
    if "SIM_EKF_SETTLE_S" in params:
        settle = float(params["SIM_EKF_SETTLE_S"])
    if "SIM_RATE_HZ" in params:
        options = dataclasses.replace(options, physics_hz=float(params["SIM_RATE_HZ"]))
    if "SIM_SPEEDUP" in params and not speedup_from_cli:
        value = float(params["SIM_SPEEDUP"])
        options = dataclasses.replace(options, speedup=value if value > 0 else None)
    rest = {k: v for k, v in params.items() if k not in _SCENARIO_SIM_KEYS}
    scenario = dataclasses.replace(scenario, sensors=sensors, params=rest)
    return scenario, options, settle
