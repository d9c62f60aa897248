"""`papf-companion preflight --connect URL [--config FILE]`: check the autopilot before the
boat moves. One line per finding; exit 0 only when every required finding is OK, 1 when one is
not (or the autopilot could not be reached), 2 on a bad config or option."""

from __future__ import annotations

import argparse
import asyncio
import math
from pathlib import Path
from typing import Any

from papf_companion.config.errors import ConfigError


def register(sub: Any) -> None:
    p = sub.add_parser("preflight", help="check the autopilot's setup for guided operation",
                       description=__doc__)
    p.add_argument("--connect", metavar="URL",
                   help="the autopilot, as for `run` (default: the config's connection.url)")
    p.add_argument("--config", type=Path, help="the service YAML whose rates, speeds, ids and "
                                               "AIS source are checked against")
    p.add_argument("--serial-port", type=int, default=2, metavar="N",
                   help="the autopilot's SERIALn the companion is wired to (default 2: TELEM2)")
    p.add_argument("--window-s", type=float, default=5.0, metavar="S",
                   help="vehicle seconds to measure message rates over (default 5)")
    p.add_argument("--timeout-s", type=float, default=60.0, metavar="S",
                   help="wall seconds before giving up (default 60)")
    p.add_argument("--lockstep", action="store_true",
                   help="join sitl-boat's lockstep (simulator only; also clock.lockstep)")
    p.set_defaults(func=preflight_command)


def _settings(args: argparse.Namespace) -> tuple[str, Any, bool, int]:
    from papf_companion.mavlink.urls import parse_url
    from papf_companion.preflight.checks import Settings
    from papf_companion.service.config import ServiceConfig, load_service_config

    if not 0 <= args.serial_port <= 9:
        raise ConfigError("--serial-port", "", f"{args.serial_port} is not a serial port "
                          "number", "give 0..9 (TELEM1 = 1, TELEM2 = 2)")
    for name in ("window_s", "timeout_s"):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(f"--{name.replace('_', '-')}", "", f"{value} is not a number of "
                              "seconds > 0", "e.g. 5")
    if args.config is not None:
        cfg = load_service_config(args.config, url=args.connect)
    elif args.connect is not None:
        cfg = ServiceConfig()
        try:
            parse_url(args.connect)
        except ValueError as exc:
            raise ConfigError("--connect", "", str(exc)) from None
        url = args.connect
    else:
        raise ConfigError("--connect", "", "no autopilot to check",
                          "give --connect URL or --config FILE")
    url = cfg.connection.url if args.config is not None else url
    endpoint = parse_url(url)
    t = cfg.telemetry
    settings = Settings(
        serial_port=args.serial_port,
        url_baud=endpoint.baud if endpoint.kind == "serial" else None,
        system_id=cfg.connection.source_system,
        guidance_rate_hz=cfg.guidance.rate_hz,
        planner_max_speed_mps=cfg.planner.max_speed_mps,
        rates_hz={"GLOBAL_POSITION_INT": t.position_rate_hz, "ATTITUDE": t.attitude_rate_hz,
                  "VFR_HUD": t.vfr_hud_rate_hz, "GPS_RAW_INT": t.gps_raw_rate_hz},
        ais_wanted=t.ais,
        nmea_source=cfg.nmea.url,
    )
    return url, settings, args.lockstep or cfg.clock.lockstep, cfg.connection.source_component


def preflight_command(args: argparse.Namespace) -> int:
    from papf_companion.preflight.checks import passed, run_checks
    from papf_companion.preflight.session import gather

    url, settings, lockstep, component = _settings(args)
    print(f"preflight: {url} (SERIAL{settings.serial_port}, rates over {args.window_s:g} s "
          "of vehicle time)", flush=True)
    result = asyncio.run(gather(url, settings, window_s=args.window_s,
                                timeout_s=args.timeout_s, lockstep=lockstep,
                                system_id=settings.system_id, component_id=component))
    if not result.connected:
        print(f"FAIL connection: {result.problem}")
        return 1
    findings = run_checks(result.observed, settings)
    for finding in findings:
        print(finding.line())
    if result.problem:
        print(f"FAIL connection: {result.problem}")
    ok = passed(findings) and not result.problem
    failed = sum(1 for f in findings if f.required and not f.ok)
    warned = sum(1 for f in findings if not f.required and not f.ok)
    print(f"preflight: {'PASS' if ok else 'FAIL'} ({failed} required check(s) failing, "
          f"{warned} warning(s))")
    return 0 if ok else 1
