"""One suite run in this process: sitl-boat (a subprocess) and the service, in lockstep.

The demo's machinery does the work (`papf_companion.demo.run`: the service config of a run, the
simulator's start and stop, the service loop; `demo.summary`: the truth-based summary), so a
suite run is exactly a demo run on a generated scenario. :func:`run_task` takes and returns
plain picklable data, so a process pool and Ray can both call it.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import yaml

from papf_companion.suite.colregs import ColregsThresholds
from papf_companion.suite.passage import Passage, needs_passage, passage_scenario
from papf_companion.suite.score import error_row, score_run
from papf_companion.suite.spec import RunSpec, deep_merge

STALE = ("truth.jsonl", "vehicle.tlog", "companion.tlog", "events.jsonl", "summary.json",
         "track.png", "service.log")


@dataclass(frozen=True, slots=True)
class RunTask:
    """Everything one run needs (picklable)."""

    spec: RunSpec
    service_config: str
    service_overrides: dict[str, Any]
    max_sim_s: float
    colregs: ColregsThresholds
    out_dir: str
    keep_tlogs: bool = False


def set_dotted(cfg: dict[str, Any], key: str, value: Any) -> dict[str, Any]:
    """`planner.k_rep` = v in a nested config dict (a copy)."""
    parts = key.split(".")
    over: dict[str, Any] = {parts[-1]: value}
    for p in reversed(parts[:-1]):
        over = {p: over}
    return deep_merge(cfg, over)


def base_config(task: RunTask) -> dict[str, Any]:
    """The suite's service config with its overrides and the run's sweep values."""
    base = yaml.safe_load(Path(task.service_config).read_text(encoding="utf-8")) or {}
    cfg = deep_merge(base, task.service_overrides)
    for key, value in task.spec.params:
        cfg = set_dotted(cfg, key, value)
    cfg["logs"] = {**(cfg.get("logs") or {}), "tlog": False}
    return cfg


def params_label(spec: RunSpec) -> str:
    return " ".join(f"{k}={v}" for k, v in spec.params)


def run_task(task: RunTask) -> dict[str, Any]:
    """Run, score and return ``{"row": .., "encounters": [..]}``; never raises for a bad run."""
    spec = task.spec
    out = Path(task.out_dir) / "runs" / spec.name
    wall0 = time.monotonic()
    try:
        return _run(task, out, wall0)
    except Exception as exc:  # a run that breaks is a failed row, the suite goes on
        return {"row": error_row(spec.name, spec.situation, params_label(spec),
                                 f"{type(exc).__name__}: {exc}", time.monotonic() - wall0),
                "encounters": []}


def _run(task: RunTask, out: Path, wall0: float) -> dict[str, Any]:
    from papf_companion.demo.summary import build_summary

    spec = task.spec
    status, states, truth, cfg, args = _voyage(task, spec.scenario, out)
    wall_s = time.monotonic() - wall0
    passage = None
    if needs_passage(spec.scenario, cfg.chart.channels):
        # the same voyage without traffic: what the chart alone makes the boat do
        p_states = _voyage(task, passage_scenario(spec.scenario), out / "passage")[1]
        passage = Passage(p_states) if p_states else None
    summary = build_summary(status, truth, states, args, wall_s, cfg, out)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    row, encounters = score_run(spec.name, spec.situation, params_label(spec), summary, states,
                                cfg.planner.cruise_speed_mps, task.colregs, wall_s,
                                cfg.chart.channels, passage)
    (out / "score.json").write_text(json.dumps({"row": row, "encounters": encounters},
                                               indent=2) + "\n")
    return {"row": row, "encounters": encounters}


def _voyage(task: RunTask, scenario_data: dict[str, Any], out: Path) -> tuple[Any, ...]:
    """Sail one scenario into `out`: (service status, truth states, truth, config, args)."""
    from papf_companion.demo import run as demo
    from papf_companion.service.config import load_service_config

    out.mkdir(parents=True, exist_ok=True)
    for stale in STALE:
        (out / stale).unlink(missing_ok=True)
    scenario = out / "scenario.yaml"
    scenario.write_text(yaml.safe_dump(scenario_data, sort_keys=False), encoding="utf-8")
    base = out / "base_service.yaml"
    base.write_text(yaml.safe_dump(base_config(task), sort_keys=False), encoding="utf-8")
    draft = demo.service_config_for(scenario, base, "tcp:127.0.0.1:5760", None, out)
    proc, port = demo.start_simulator(scenario, None, out)
    try:
        draft["connection"]["url"] = f"tcp:127.0.0.1:{port}"
        (out / "service.yaml").write_text(yaml.safe_dump(draft, sort_keys=False))
        cfg = load_service_config(out / "service.yaml")
        args = SimpleNamespace(quiet=True, max_sim_s=task.max_sim_s, speedup=None,
                               scenario=scenario)
        with (out / "service.log").open("w", encoding="utf-8") as log, \
                contextlib.redirect_stderr(log), contextlib.redirect_stdout(log):
            status = asyncio.run(demo.run_service(cfg, out, args, handle_signals=False))
    finally:
        demo.stop_simulator(proc)
    states, truth = demo.read_truth(out / "truth.jsonl")
    if not task.keep_tlogs:
        (out / "vehicle.tlog").unlink(missing_ok=True)
    return status, states, truth, cfg, args
