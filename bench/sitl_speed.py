"""How fast sitl-boat runs: simulated seconds per wall second, in lockstep, with a client.

Each case starts ``sitl-boat --lockstep --duration-s T`` as a subprocess and attaches one
client over TCP that decodes every frame with pymavlink's MAVLink 2 parser at the default
telemetry rates. The client does not join the lockstep handshake, so frames run back to back:
this is the simulator's own speed (bench/loop_speed.py measures it with the service in the
loop). A client that never joins starts the clock after the lockstep budget, here 0.1 s; the
run is timed from the first byte received to the simulator's exit.
Cases: open water; five traffic vessels; five vessels with the ADSB stream
(AIS_VESSEL) at 5 Hz.

    python bench/sitl_speed.py [--duration-s 600] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

BIN = Path(sys.executable).parent


def _scenario(vessels: int, adsb_hz: int) -> str:
    lines = ["name: bench", "home: {lat_deg: 50.78, lon_deg: -1.2, alt_m: 0.0, heading_deg: 0.0}"]
    if vessels:
        lines.append("traffic:")
        for i in range(vessels):
            lines += [f"  - mmsi: {235100001 + i}", f"    name: BENCH {i}",
                      "    length_m: 15.0", "    beam_m: 5.0", "    speed_mps: 3.0",
                      f"    start_xy_m: [{300.0 * (i + 1)}, {200.0 * (i - 2)}]",
                      f"    course_deg: {(72 * i) % 360}.0"]
    if adsb_hz:
        lines.append(f"params: {{SR0_ADSB: {adsb_hz}}}")
    return "\n".join(lines) + "\n"


def run_case(vessels: int, adsb_hz: int, duration_s: float) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        scenario = Path(tmp) / "bench.yaml"
        scenario.write_text(_scenario(vessels, adsb_hz))
        proc = subprocess.Popen(
            [str(BIN / "sitl-boat"), "--listen", "tcp:127.0.0.1:0", "--lockstep",
             "--lockstep-timeout-s", "0.1", "--duration-s", str(duration_s),
             "--scenario", str(scenario)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            assert proc.stdout is not None
            line = proc.stdout.readline()
            port = int(line.split("tcp:127.0.0.1:")[1].split()[0])
            start: float | None = None
            # a pymavlink MAVLink 2 parser on a plain TCP socket: decodes every frame, and
            # the simulator's exit shows up as end-of-file
            sock = socket.create_connection(("127.0.0.1", port))
            parser = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
            parser.robust_parsing = True
            sock.sendall(parser.heartbeat_encode(6, 8, 0, 0, 4).pack(parser))
            messages = 0
            ais = 0
            while data := sock.recv(65536):
                if start is None:
                    start = time.perf_counter()
                for msg in parser.parse_buffer(data) or ():
                    messages += 1
                    ais += msg.get_type() == "AIS_VESSEL"
            assert start is not None, "the simulator sent nothing"
            wall = time.perf_counter() - start
            sock.close()
        finally:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
    return {"sim_s": duration_s, "wall_s": wall, "ratio": duration_s / wall,
            "messages": messages, "ais": ais}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=600.0,
                        help="simulated seconds per case (default 600)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    cases = [("open water", 0, 0), ("5 vessels", 5, 0), ("5 vessels, AIS 5 Hz", 5, 5)]
    results = [(name, run_case(v, a, args.duration_s)) for name, v, a in cases]
    if args.json:
        base, five, five_ais = (r for _, r in results)
        print(json.dumps({
            "sim_seconds_per_wall_second": round(base["ratio"], 1),
            "sim_seconds_per_wall_second_5_vessels": round(five["ratio"], 1),
            "sim_seconds_per_wall_second_5_vessels_ais_5hz": round(five_ais["ratio"], 1),
            "sim_duration_s": args.duration_s,
            "physics_rate_hz": 50.0,
            "cpu_count": os.cpu_count(),
        }))
        return 0
    print(f"sitl-boat speed, lockstep, one MAVLink client over TCP, "
          f"{args.duration_s:g} simulated s per case")
    print(f"{'case':<22}{'wall s':>9}{'sim s / wall s':>16}{'msgs recv':>11}{'AIS':>7}")
    for name, r in results:
        print(f"{name:<22}{r['wall_s']:>9.2f}{r['ratio']:>16.1f}{r['messages']:>11d}"
              f"{r['ais']:>7d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
