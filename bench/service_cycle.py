"""CPU per guidance cycle of the service, in process, on the demo scenario's own telemetry.

When the simulator runs in lockstep with the service, the service's CPU per simulated second
sets how fast a whole voyage runs, so this measures the service core with no sockets and no
event loop: what it costs to turn the autopilot's bytes into guided targets and logs.

Two phases:

1. Record. The demo scenario (default config/sim/islands_traffic.yaml) runs closed loop in
   this process: sitl_boat's world and autopilot (its `Simulation`, stepped frame by frame
   at 50 Hz, never opened) and a `CompanionService` built from config/service.yaml the way
   `papf-companion demo` builds it (chart and goals from the scenario, engagement takeover,
   tlog and event log on). Each frame's messages are packed as the vehicle's link packs them
   and handed to `on_bytes` in one chunk, as a TCP read would bring them; what the service
   sends goes back to the autopilot. By default the frames end in the simulator's lockstep
   handshake (a TIMESYNC request after every burst), which the service answers and runs its
   timers on, as in `papf-companion demo`; with `--timer` they do not, and the service's
   timer runs every half guidance period instead. The bytes the service received, and when
   its timer would run, are the stream.
2. Replay. A fresh service (same config) is fed that stream on a simulated wall clock, and
   the CPU it spends (`time.process_time` around `on_bytes` and `tick`, over the whole
   voyage) is divided by its guidance cycles. The planner's share is the CPU inside
   `papf_companion.planning.plan` (wrapped here, for the measurement only), and the
   moving-obstacle picture's the CPU inside `moving_obstacles`. A cycle's CPU covers
   everything between two positions: decoding, the vehicle link, the filter, the contact
   tracker, the picture, the planner, the target, the lockstep answers, the tlog and the
   event log. Not covered: the event loop and the socket calls of a real run.

With `--baseline DIR` (a source tree holding another version of `papf_companion`, e.g. one
exported with `git archive`), both versions replay the same stream side by side, each round
in a fresh subprocess of each, in alternating order, and their event logs are compared
record by record (apart from `wall_time_s`). A version that cannot join lockstep replays a
lockstep stream on its timer (its event log is then not comparable).

    .venv/bin/python bench/service_cycle.py                  # table
    .venv/bin/python bench/service_cycle.py --json           # one JSON object
    .venv/bin/python bench/service_cycle.py --timer --baseline /tmp/base --repeats 5
    .venv/bin/python bench/service_cycle.py --profile out/cycle.prof   # plus a cProfile table
"""

from __future__ import annotations

import argparse
import cProfile
import json
import math
import os
import pstats
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SCENARIO = ROOT / "config" / "sim" / "islands_traffic.yaml"
VEHICLE_LINK = 1
MAX_SIM_S = 1500.0
TARGET_SIM_S_PER_WALL_S = 100.0
_RECORD = struct.Struct("<dI")
"""A stream record: vehicle time (s), then the length of the bytes that follow (0: a tick)."""
_LOCKSTEP_MARK = b"stream:lockstep"


# --- the stream ---------------------------------------------------------------------------------
@dataclass
class Stream:
    """What the service received: (vehicle time s, bytes); empty bytes are the moments its
    timer ran (every half guidance period). `lockstep`: recorded with the simulator's
    lockstep handshake (a TIMESYNC request after every burst), which a service that joins
    lockstep answers, and ticks on, instead of running its timer."""

    records: list[tuple[float, bytes]]
    lockstep: bool

    @property
    def sim_s(self) -> float:
        return self.records[-1][0] - self.records[0][0] if self.records else 0.0


def save_stream(stream: Stream, path: Path) -> None:
    with path.open("wb") as fh:
        if stream.lockstep:
            fh.write(_RECORD.pack(math.nan, len(_LOCKSTEP_MARK)) + _LOCKSTEP_MARK)
        for t_s, data in stream.records:
            fh.write(_RECORD.pack(t_s, len(data)) + data)


def load_stream(path: Path) -> Stream:
    raw = path.read_bytes()
    out: list[tuple[float, bytes]] = []
    lockstep = False
    at = 0
    while at < len(raw):
        t_s, n = _RECORD.unpack_from(raw, at)
        at += _RECORD.size
        data = raw[at:at + n]
        at += n
        if math.isnan(t_s):
            lockstep = data == _LOCKSTEP_MARK
            continue
        out.append((t_s, data))
    return Stream(out, lockstep)


def supports_lockstep() -> bool:
    """Whether the imported service can join the simulator's lockstep."""
    from dataclasses import fields

    from papf_companion.service.config import ClockConfig

    return any(f.name == "lockstep" for f in fields(ClockConfig))


def base_config() -> Path:
    """config/service.yaml of the tree `papf_companion` is imported from (each version is
    run with its own defaults)."""
    import papf_companion

    own = Path(papf_companion.__file__).resolve().parents[1] / "config" / "service.yaml"
    return own if own.is_file() else ROOT / "config" / "service.yaml"


def service_config(scenario: Path, log_dir: Path, path: Path, lockstep: bool) -> Path:
    """config/service.yaml on the scenario as the demo runs it; written to `path`."""
    base = yaml.safe_load(base_config().read_text(encoding="utf-8")) or {}
    scen = yaml.safe_load(scenario.read_text(encoding="utf-8")) or {}
    cfg = dict(base)
    cfg["connection"] = {**(base.get("connection") or {}), "url": "tcp:127.0.0.1:5760"}
    cfg["clock"] = {"time_scale": 1.0, "lockstep": True} if lockstep else {"time_scale": 1.0}
    cfg["chart"] = {"margin_m": (base.get("chart") or {}).get("margin_m", 3.0),
                    "file": str(scenario.resolve())}
    cfg.pop("origin", None)
    cfg["goals"] = {"source": "config", "waypoints": scen["task"]["goals"]}
    cfg["guidance"] = {**(base.get("guidance") or {}), "engagement": "takeover"}
    cfg["logs"] = {**(base.get("logs") or {}), "dir": str(log_dir.resolve()), "tlog": True,
                   "events": True}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(cfg, sort_keys=False), encoding="utf-8")
    return path


class SimWall:
    """The wall clock the service reads: the simulated time, set by the harness."""

    def __init__(self) -> None:
        self.t_s = 0.0

    def __call__(self) -> float:
        return self.t_s


@dataclass
class Sink:
    """Stands in for the transport: keeps (or drops) what the service sends."""

    keep: bool = True
    sent: list[bytes] = field(default_factory=list)
    peer: str = "bench"

    def send(self, data: bytes) -> None:
        if self.keep:
            self.sent.append(data)


def record(scenario_path: Path, max_sim_s: float, work: Path, lockstep: bool
           ) -> dict[str, Any]:
    """Run the scenario closed loop in process; the stream and what the simulator cost.

    `lockstep`: every burst the simulator sends ends in a TIMESYNC request (tc1 = 0, ts1 =
    a token from the vehicle's boot time in ns, strictly increasing), as sitl-boat does for a
    client that joined its lockstep, and the service (configured to join) ticks on those
    instead of its timer. The timer's moments are recorded either way, for a service that
    cannot join.
    """
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    from papf_companion.service.app import CompanionService
    from papf_companion.service.config import load_service_config
    from sitl_boat.autopilot import MavCodec
    from sitl_boat.scenario import load_scenario
    from sitl_boat.sim import SimOptions, Simulation, apply_sim_overrides

    scenario, options, settle = apply_sim_overrides(
        load_scenario(scenario_path), SimOptions(listens=[], speedup=None), True)
    sim = Simulation(scenario, options, ekf_settle_s=settle)
    ap, stepper = sim.autopilot, sim.stepper
    ap.add_link(VEHICLE_LINK)
    vehicle_codec = MavCodec()
    cfg = load_service_config(service_config(scenario_path, work / "record_logs",
                                             work / "record.yaml", lockstep))
    wall = SimWall()
    svc = CompanionService(cfg, wall=wall)
    sink = Sink()
    svc.transport = sink  # type: ignore[assignment]
    half_period = 0.5 / cfg.guidance.rate_hz
    next_tick = 0.0
    records: list[tuple[float, bytes]] = []
    sim_cpu = 0.0
    last_token = -1

    def pack(out: list[Any], t_s: float) -> bytes:
        nonlocal last_token
        data = b"".join(vehicle_codec.try_encode(o.msg) or b"" for o in out
                        if o.link in (None, VEHICLE_LINK))
        if data and lockstep:
            last_token = max(round(t_s * 1e9), last_token + 1)
            data += vehicle_codec.encode(mavlink.MAVLink_timesync_message(0, last_token))
        return data

    def deliver(t_s: float, data: bytes) -> None:
        if data:
            records.append((t_s, data))
            svc.on_bytes(data)

    while sim.world.time_s < max_sim_s and not svc.status.finished:
        t = sim.world.time_s
        wall.t_s = t
        c0 = time.process_time()
        data = pack(stepper.frame(), t)
        sim_cpu += time.process_time() - c0
        deliver(t, data)
        if t >= next_tick - 1e-9:
            next_tick += half_period
            records.append((t, b""))
            if not lockstep:
                svc.tick()
        while sink.sent:  # the simulator answers within the frame, as sitl-boat does
            c0 = time.process_time()
            now = sim.world.time_s
            for msg in vehicle_codec.decode(b"".join(sink.sent)):
                ap.receive(VEHICLE_LINK, msg, now)
            sink.sent.clear()
            replies = pack(ap.take_outgoing(), now)
            sim_cpu += time.process_time() - c0
            deliver(t, replies)
    svc.close_logs()
    return {"stream": Stream(records, lockstep), "sim_s": sim.world.time_s,
            "sim_cpu_s": sim_cpu, "finished": svc.status.finished,
            "goals_reached": svc.status.goals_reached, "cycles": svc.status.cycles}


# --- one replay -------------------------------------------------------------------------------
class Stopwatch:
    """Wraps a function in a module's namespace and sums the CPU time spent inside it."""

    def __init__(self, module: Any, name: str) -> None:
        self.module, self.name = module, name
        self.original: Callable[..., Any] = getattr(module, name)
        self.seconds = 0.0
        self.calls = 0
        original = self.original

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.process_time()
            try:
                return original(*args, **kwargs)
            finally:
                self.seconds += time.process_time() - t0
                self.calls += 1

        setattr(module, name, timed)

    def restore(self) -> None:
        setattr(self.module, self.name, self.original)


def close_logs(svc: Any) -> None:
    """Flush and close the service's logs (an older baseline names it `_close_logs`)."""
    (svc.close_logs if hasattr(svc, "close_logs") else svc._close_logs)()


def planning_caller() -> Any:
    """The module that calls `plan` and `moving_obstacles` (the guidance core's planner step;
    in an older baseline tree, the service module itself)."""
    try:
        from papf_companion.guidance import steering
    except ImportError:
        from papf_companion.service import app
        return app
    return steering


def replay(stream: Stream, scenario: Path, work: Path, profile: Path | None = None
           ) -> dict[str, Any]:
    """Feed the stream to a fresh service; its CPU, its cycles and where the time went.

    A lockstep stream is answered in lockstep when the service can join it; otherwise the
    service's timer runs at the recorded moments (the TIMESYNC requests are then messages it
    has no use for, as from a simulator it has not joined).
    """
    from papf_companion.service import app
    from papf_companion.service.config import load_service_config

    logs = work / "replay_logs"
    lockstep = stream.lockstep and supports_lockstep()
    cfg = load_service_config(service_config(scenario, logs, work / "replay.yaml", lockstep))
    wall = SimWall()
    svc = app.CompanionService(cfg, wall=wall)
    svc.transport = Sink(keep=False)  # type: ignore[assignment]
    on_bytes, tick = svc.on_bytes, svc.tick
    steps = planning_caller()
    planner = Stopwatch(steps, "plan")
    picture = Stopwatch(steps, "moving_obstacles")
    profiler = cProfile.Profile() if profile is not None else None
    received = 0
    try:
        if profiler is not None:
            profiler.enable()
        w0, c0 = time.perf_counter(), time.process_time()
        for t_s, data in stream.records:
            wall.t_s = t_s
            if data:
                received += len(data)
                on_bytes(data)
            elif not lockstep:
                tick()
        cpu_s, wall_s = time.process_time() - c0, time.perf_counter() - w0
        if profiler is not None:
            profiler.disable()
    finally:
        planner.restore()
        picture.restore()
        close_logs(svc)
    if profiler is not None and profile is not None:
        profiler.dump_stats(str(profile))
    cycles = svc.status.cycles
    sim_s = stream.sim_s
    events = logs / "events.jsonl"
    tlog = logs / "companion.tlog"
    return {
        "cycles": cycles,
        "sim_s": sim_s,
        "cpu_s": cpu_s,
        "wall_s": wall_s,
        "planner_s": planner.seconds,
        "planner_calls": planner.calls,
        "moving_s": picture.seconds,
        "bytes_received": received,
        "events_bytes": events.stat().st_size if events.exists() else 0,
        "tlog_bytes": tlog.stat().st_size if tlog.exists() else 0,
        "events_path": str(events),
        "goals_reached": svc.status.goals_reached,
        "codec_received": int(svc.codec.counters["received"]),
        "codec_sent": int(svc.codec.counters["sent"]),
        "lockstep": lockstep,
    }


def _replay_main(stream_path: Path, scenario: Path, work: Path) -> int:
    """One replay in this process (a subprocess of the side-by-side run): one JSON line."""
    result = replay(load_stream(stream_path), scenario, work)
    print(json.dumps(result))
    return 0


# --- the side-by-side run -----------------------------------------------------------------------
def _subprocess_replay(src: Path | None, stream_path: Path, scenario: Path, work: Path
                       ) -> dict[str, Any]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(src), env.get("PYTHONPATH", "")]).rstrip(
            os.pathsep)
    cmd = [sys.executable, str(Path(__file__).resolve()), "--replay-stream", str(stream_path),
           "--scenario", str(scenario), "--work", str(work)]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"replay failed ({src or 'this tree'}): {proc.stderr.strip()}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def compare_events(a: Path, b: Path) -> dict[str, Any]:
    """Record-by-record comparison of two event logs, `wall_time_s` left out."""
    def load(p: Path) -> list[dict[str, Any]]:
        out = []
        for line in p.read_text(encoding="utf-8").splitlines():
            rec = json.loads(line)
            rec.pop("wall_time_s", None)
            out.append(rec)
        return out
    ra, rb = load(a), load(b)
    differing = sum(1 for x, y in zip(ra, rb, strict=False) if x != y)
    first = next((i for i, (x, y) in enumerate(zip(ra, rb, strict=False)) if x != y), None)
    return {"records": [len(ra), len(rb)], "differing": differing + abs(len(ra) - len(rb)),
            "first_difference_line": None if first is None else first + 1,
            "kinds_a": dict(Counter(r.get("event") for r in ra)),
            "kinds_b": dict(Counter(r.get("event") for r in rb))}


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Per-cycle figures from repeated replays: the median run by CPU."""
    cpu_ms = [1e3 * r["cpu_s"] / r["cycles"] for r in runs]
    best = sorted(runs, key=lambda r: r["cpu_s"])[len(runs) // 2]
    cycles = best["cycles"]
    service_ms = statistics.median(cpu_ms)
    planner_ms = 1e3 * best["planner_s"] / cycles
    moving_ms = 1e3 * best["moving_s"] / cycles
    wall_ms = 1e3 * best["wall_s"] / cycles
    per_sim_s = statistics.median(r["cpu_s"] / r["sim_s"] for r in runs)
    return {
        "service_cpu_ms_per_cycle": round(service_ms, 4),
        "service_cpu_ms_per_cycle_min": round(min(cpu_ms), 4),
        "service_cpu_ms_per_cycle_max": round(max(cpu_ms), 4),
        "planner_cpu_ms_per_cycle": round(planner_ms, 4),
        "planner_share": round(planner_ms / service_ms, 4) if service_ms else None,
        "moving_obstacles_ms_per_cycle": round(moving_ms, 4),
        "service_wall_ms_per_cycle": round(wall_ms, 4),
        "service_cpu_ms_per_sim_s": round(1e3 * per_sim_s, 3),
        "service_sim_s_per_cpu_s": round(1.0 / per_sim_s, 1) if per_sim_s else None,
        "cycles": cycles,
        "sim_s": round(best["sim_s"], 2),
        "events_bytes_per_cycle": round(best["events_bytes"] / cycles, 1),
        "tlog_bytes_per_cycle": round(best["tlog_bytes"] / cycles, 1),
        "received_bytes_per_cycle": round(best["bytes_received"] / cycles, 1),
        "messages_received": best["codec_received"],
        "messages_sent": best["codec_sent"],
        "goals_reached": best["goals_reached"],
        "repeats": len(runs),
    }


def print_profile(path: Path, top: int) -> None:
    stats = pstats.Stats(str(path))
    stats.strip_dirs().sort_stats("tottime").print_stats(top)
    stats.sort_stats("cumulative").print_stats(top)


def print_table(doc: dict[str, Any]) -> None:
    rec = doc["recording"]
    print(f"service cycle, in process: {doc['scenario']}, {rec['sim_s']:.0f} s simulated "
          f"({'goal reached' if rec['finished'] else 'goal not reached'}), "
          f"{doc['this']['cycles']} cycles, median of {doc['this']['repeats']} replays")
    cases = [("this tree", doc["this"])]
    if doc.get("baseline") is not None:
        cases.insert(0, ("baseline", doc["baseline"]))
    rows = [
        ("service CPU per cycle (ms)", "service_cpu_ms_per_cycle", "{:.3f}"),
        ("  min..max over replays (ms)", None, ""),
        ("planner per cycle (ms)", "planner_cpu_ms_per_cycle", "{:.3f}"),
        ("planner share of the cycle", "planner_share", "{:.1%}"),
        ("moving obstacles per cycle (ms)", "moving_obstacles_ms_per_cycle", "{:.3f}"),
        ("service CPU per simulated s (ms)", "service_cpu_ms_per_sim_s", "{:.2f}"),
        ("simulated s per service CPU s", "service_sim_s_per_cpu_s", "{:.0f}"),
        ("event log bytes per cycle", "events_bytes_per_cycle", "{:.0f}"),
        ("tlog bytes per cycle", "tlog_bytes_per_cycle", "{:.0f}"),
    ]
    print(f"{'':<36}" + "".join(f"{name:>14}" for name, _ in cases))
    print("-" * (36 + 14 * len(cases)))
    for label, key, fmt in rows:
        if key is None:
            cells = [f"{c['service_cpu_ms_per_cycle_min']:.3f}.."
                     f"{c['service_cpu_ms_per_cycle_max']:.3f}" for _, c in cases]
        else:
            cells = ["-" if c.get(key) is None else fmt.format(c[key]) for _, c in cases]
        print(f"{label:<36}" + "".join(f"{cell:>14}" for cell in cells))
    if doc.get("baseline") is not None:
        cmp = doc["events_compared"]
        same = "not compared (one ran in lockstep, the other on its timer)" if cmp is None \
            else f"{cmp['differing']} of {cmp['records'][1]} records differ (wall_time_s aside)"
        print(f"speed-up of the service cycle: {doc['speedup']:.2f}x; event logs: {same}")
    mode = "lockstep handshake" if doc["stream_lockstep"] else "service timer"
    if doc["sim_cpu_ms_per_sim_s"] is None:
        print(f"stream: {mode} (replayed from a file: the simulator's cost is not known)")
        return
    print(f"stream: {mode}; simulator in process (no sockets): "
          f"{doc['sim_cpu_ms_per_sim_s']:.2f} ms CPU per simulated s; both in one process: "
          f"{doc['in_process_sim_s_per_cpu_s']:.0f} simulated s per CPU s, the bound on a "
          f"lockstep run (target >= {TARGET_SIM_S_PER_WALL_S:g} per wall s)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO,
                        help="simulator scenario with a task (default: islands_traffic)")
    parser.add_argument("--max-sim-s", type=float, default=MAX_SIM_S,
                        help="stop recording after this much simulated time (default 1500)")
    parser.add_argument("--repeats", type=int, default=3, help="replays per tree (default 3)")
    parser.add_argument("--baseline", type=Path,
                        help="a source tree with another papf_companion, replayed side by side")
    parser.add_argument("--timer", action="store_true",
                        help="record without the lockstep handshake: the service's timer "
                             "runs it (as with a paced simulator, or a service that cannot "
                             "join lockstep)")
    parser.add_argument("--stream", type=Path, help="replay this saved stream, no recording")
    parser.add_argument("--save-stream", type=Path, help="keep the recorded stream here")
    parser.add_argument("--profile", type=Path,
                        help="profile one more replay with cProfile; stats to this file")
    parser.add_argument("--profile-top", type=int, default=30, help="rows per profile table")
    parser.add_argument("--replay-stream", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--work", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.replay_stream is not None:
        return _replay_main(args.replay_stream, args.scenario, args.work)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")
    with tempfile.TemporaryDirectory(prefix="service_cycle_") as tmp:
        work = Path(tmp)
        if args.stream is not None:
            stream = load_stream(args.stream)
            rec = {"sim_s": stream.sim_s, "sim_cpu_s": None, "finished": True}
        else:
            lockstep = not args.timer and supports_lockstep()
            rec = record(args.scenario, args.max_sim_s, work, lockstep)
            stream = rec.pop("stream")
        stream_path = args.save_stream or work / "stream.bin"
        save_stream(stream, stream_path)
        this: list[dict[str, Any]] = []
        base: list[dict[str, Any]] = []
        for k in range(args.repeats):
            if args.baseline is None:
                this.append(replay(stream, args.scenario, work / f"this_{k}"))
                continue
            order = [(None, this, "this"), (args.baseline, base, "base")]
            for src, into, name in (order if k % 2 == 0 else order[::-1]):
                into.append(_subprocess_replay(src, stream_path, args.scenario,
                                               work / f"{name}_{k}"))
        doc: dict[str, Any] = {"scenario": args.scenario.name,
                               "recording": {k: rec[k] for k in ("sim_s", "finished")},
                               "stream_lockstep": stream.lockstep}
        doc["this"] = summarise(this)
        doc["baseline"] = summarise(base) if base else None
        if base:
            doc["speedup"] = round(doc["baseline"]["service_cpu_ms_per_cycle"]
                                   / doc["this"]["service_cpu_ms_per_cycle"], 3)
            doc["lockstep"] = {"this": this[0]["lockstep"], "baseline": base[0]["lockstep"]}
            doc["events_compared"] = compare_events(
                Path(base[0]["events_path"]), Path(this[0]["events_path"])) \
                if this[0]["lockstep"] == base[0]["lockstep"] else None
        # the simulator's own cost is known only when this run recorded the stream
        sim_ms = 1e3 * rec["sim_cpu_s"] / rec["sim_s"] \
            if rec["sim_cpu_s"] is not None and rec["sim_s"] else None
        doc["sim_cpu_ms_per_sim_s"] = None if sim_ms is None else round(sim_ms, 3)
        doc["in_process_sim_s_per_cpu_s"] = None if sim_ms is None else round(
            1e3 / (sim_ms + doc["this"]["service_cpu_ms_per_sim_s"]), 1)
        doc["target_sim_s_per_wall_s"] = TARGET_SIM_S_PER_WALL_S
        doc["cpu_count"] = os.cpu_count()
        doc["load_average_1min"] = round(os.getloadavg()[0], 2) if hasattr(
            os, "getloadavg") else None
        if args.profile is not None:
            replay(stream, args.scenario, work / "profile", profile=args.profile)
        if args.json:
            print(json.dumps(doc))
        else:
            print_table(doc)
        if args.profile is not None and not args.json:
            print_profile(args.profile, args.profile_top)
    return 0


if __name__ == "__main__":
    sys.exit(main())
