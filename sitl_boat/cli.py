"""``sitl-boat``: run the boat simulator as a MAVLink vehicle on loopback sockets.

Errors in the arguments or the scenario file end the program with one line on stderr that
names the offending option or key and how to fix it, and exit status 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path
from typing import NoReturn

from sitl_boat.autopilot import ParamError
from sitl_boat.link import EndpointError, parse_endpoint
from sitl_boat.lockstep import DEFAULT_TIMEOUT_S
from sitl_boat.scenario import Home, ScenarioError, default_scenario, load_scenario
from sitl_boat.sim import SimOptions, Simulation, apply_sim_overrides

PROG = "sitl-boat"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        _fail(f"{message} (see {PROG} --help)")


def _fail(message: str) -> NoReturn:
    print(f"{PROG}: error: {message}", file=sys.stderr, flush=True)
    raise SystemExit(2)


def _build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="A boat simulator that speaks MAVLink like ArduRover.")
    p.add_argument("--scenario", type=Path, help="scenario YAML (default: open water)")
    p.add_argument("--listen", action="append", default=None, metavar="tcp|udp:HOST:PORT",
                   help="serve MAVLink here (repeatable; default tcp:127.0.0.1:5760; port 0 "
                        "picks a free port)")
    p.add_argument("--out", action="append", default=[], metavar="udp:HOST:PORT",
                   help="also send MAVLink to this fixed UDP address (repeatable)")
    pace = p.add_mutually_exclusive_group()
    pace.add_argument("--speedup", type=float, default=None, metavar="N",
                      help="simulated seconds per wall second (default 1); in every mode the "
                           "clock starts when the first client connects (at once with --out)")
    pace.add_argument("--lockstep", action="store_true",
                      help="no wall-clock pacing: each frame waits until every client that "
                           "joined with a TIMESYNC request has answered the TIMESYNC request "
                           "that ends what it was sent; with none joined, frames run back to "
                           "back")
    p.add_argument("--lockstep-timeout-s", type=float, default=DEFAULT_TIMEOUT_S, metavar="S",
                   help="lockstep: wall seconds a joined client may take to answer before "
                        f"the simulation goes on without it (default {DEFAULT_TIMEOUT_S:g})")
    p.add_argument("--nmea-out", metavar="udp:HOST:PORT",
                   help="also send the traffic's AIS reports here as NMEA AIVDM (overrides the "
                        "scenario's nmea_out)")
    p.add_argument("--home", metavar="LAT,LON,ALT,HDG", help="override the scenario home")
    p.add_argument("--seed", type=int, help="override the scenario's random seed")
    p.add_argument("--duration-s", type=float, metavar="T",
                   help="stop after T simulated seconds")
    p.add_argument("--truth", type=Path, metavar="FILE", help="write the truth log (JSONL)")
    p.add_argument("--tlog", type=Path, metavar="FILE", help="write a MAVLink .tlog")
    p.add_argument("--state", type=Path, metavar="FILE",
                   help="keep what survives a restart here (the MAVLink signing key)")
    return p


def _parse_home(text: str) -> Home:
    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        _fail(f"--home '{text}': expected four numbers LAT,LON,ALT,HDG, e.g. "
              "--home 50.78,-1.2,0,90")
    if len(values) != 4 or not all(math.isfinite(v) for v in values):
        _fail(f"--home '{text}': expected four numbers LAT,LON,ALT,HDG, e.g. "
              "--home 50.78,-1.2,0,90")
    lat, lon, alt, hdg = values
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0 and 0.0 <= hdg < 360.0):
        _fail(f"--home '{text}': need -90<=LAT<=90, -180<=LON<=180 and 0<=HDG<360")
    return Home(lat_deg=lat, lon_deg=lon, alt_m=alt, heading_deg=hdg)


def make_simulation(argv: list[str] | None = None) -> Simulation:
    """Parse arguments and build the Simulation (exits with status 2 on bad input)."""
    args = _build_parser().parse_args(argv)
    if args.speedup is not None and not (math.isfinite(args.speedup) and args.speedup > 0):
        _fail(f"--speedup {args.speedup}: must be a number > 0 (or use --lockstep)")
    if args.duration_s is not None and not (math.isfinite(args.duration_s) and
                                            args.duration_s > 0):
        _fail(f"--duration-s {args.duration_s}: must be a number of seconds > 0")
    if not (math.isfinite(args.lockstep_timeout_s) and args.lockstep_timeout_s > 0):
        _fail(f"--lockstep-timeout-s {args.lockstep_timeout_s}: must be a number of seconds "
              "> 0, e.g. 3")
    try:
        listens = [parse_endpoint(t) for t in (args.listen or ["tcp:127.0.0.1:5760"])]
        outs = [parse_endpoint(t) for t in args.out]
    except EndpointError as exc:
        _fail(f"--listen/--out {exc}")
    for ep in outs:
        if ep.kind != "udp":
            _fail(f"--out {ep}: only udp:HOST:PORT outputs are supported")
    try:
        scenario = load_scenario(args.scenario) if args.scenario else default_scenario()
    except ScenarioError as exc:
        _fail(str(exc))
    except OSError as exc:
        _fail(f"--scenario {args.scenario}: {exc.strerror or exc}")
    nmea_text = args.nmea_out or scenario.nmea_out
    nmea_out = None
    if nmea_text:
        try:
            nmea_out = parse_endpoint(nmea_text)
        except EndpointError as exc:
            _fail(f"--nmea-out {exc}")
        if nmea_out.kind != "udp":
            _fail(f"--nmea-out {nmea_out}: only udp:HOST:PORT is supported, e.g. "
                  "--nmea-out udp:127.0.0.1:10110")
    if args.home:
        home = _parse_home(args.home)
        start = dataclasses.replace(scenario.start, heading_rad=math.radians(home.heading_deg))
        scenario = dataclasses.replace(scenario, home=home, start=start)
    speedup = None if args.lockstep else (args.speedup if args.speedup is not None else 1.0)
    options = SimOptions(listens=listens, outs=outs, speedup=speedup,
                         duration_s=args.duration_s, seed=args.seed, truth_path=args.truth,
                         tlog_path=args.tlog, lockstep_timeout_s=args.lockstep_timeout_s,
                         nmea_out=nmea_out, state_path=args.state)
    scenario, options, settle = apply_sim_overrides(
        scenario, options, speedup_from_cli=args.speedup is not None or args.lockstep)
    try:
        return Simulation(scenario, options, ekf_settle_s=settle)
    except ParamError as exc:
        _fail(str(exc))
    except (OSError, ValueError) as exc:
        _fail(str(exc))


def main(argv: list[str] | None = None) -> int:
    sim = make_simulation(argv)
    try:
        return sim.run(on_ready=lambda line: print(line, flush=True))
    except OSError as exc:
        if exc.filename is not None:
            _fail(f"--tlog {exc.filename}: {exc.strerror or exc}")
        _fail(f"cannot open sockets: {exc.strerror or exc}")


if __name__ == "__main__":
    raise SystemExit(main())
