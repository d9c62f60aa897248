"""The suite file: its scenarios and generators, validated once into frozen run specifications.

Every run is a complete sitl-boat scenario (a dict, validated here by the simulator's own
loader) with a `task:` goal, so a bad suite stops before anything is started, with a
:class:`ConfigError` naming the file, the key path and the fix (exit 2).
"""

from __future__ import annotations

import copy
import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from papf_companion.config.errors import ConfigError
from papf_companion.suite.colregs import ColregsThresholds

TOP_KEYS = ("name", "description", "source", "service_config", "service", "max_sim_s",
            "defaults", "scoring", "scenarios", "generators")
SCENARIO_KEYS = ("name", "situation", "scenario")
SCORING_KEYS = ("near_miss_m", "colregs")


@dataclass(frozen=True, slots=True)
class RunSpec:
    """One run of a suite: a complete simulator scenario and what it is meant to test."""

    name: str
    situation: str
    scenario: dict[str, Any]
    """A sitl-boat scenario (its YAML as a dict), with `task.goals`."""
    params: tuple[tuple[str, Any], ...] = ()
    """Sweep parameter values (dotted service-config key, value) this run uses."""


@dataclass(frozen=True, slots=True)
class Scoring:
    near_miss_m: float = 5.0
    """Hull-to-hull distance at or below which a pass is a near miss (0 = touching = collision)."""
    colregs: ColregsThresholds = field(default_factory=ColregsThresholds)


@dataclass(frozen=True, slots=True)
class Suite:
    name: str
    source: Path
    service_config: Path
    service_overrides: dict[str, Any]
    max_sim_s: float
    scoring: Scoring
    runs: tuple[RunSpec, ...]
    description: str = ""


def deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """`over` on top of `base`, mappings merged key by key, everything else replaced."""
    out = copy.deepcopy(dict(base))
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


class Fields:
    """Reads values from parsed YAML, failing with the file, key path and fix."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, key: str, problem: str, fix: str) -> ConfigError:
        return ConfigError(self.file, key, problem, fix)

    def mapping(self, value: Any, key: str, allowed: tuple[str, ...]) -> dict[str, Any]:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a mapping, got {value!r}",
                            "write indented `key: value` lines")
        for k in value:
            if k not in allowed:
                close = difflib.get_close_matches(str(k), allowed, n=1)
                hint = f"did you mean `{close[0]}`? " if close else ""
                raise self.fail(f"{key}.{k}" if key else str(k), "unknown key",
                                f"{hint}allowed here: {', '.join(allowed)}")
        return value

    def number(self, d: Mapping[str, Any], key: str, path: str, default: float | None, *,
               lo: float, hi: float, unit: str) -> float:
        p = f"{path}.{key}" if path else key
        if key not in d:
            if default is None:
                raise self.fail(p, "is missing", f"add `{key}: <{unit}>`")
            return default
        v = d[key]
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise self.fail(p, f"expected a number, got {v!r}", f"use {lo:g}..{hi:g} {unit}")
        if not lo <= v <= hi:
            raise self.fail(p, f"{v!r} is out of range", f"use {lo:g}..{hi:g} {unit}")
        return float(v)

    def integer(self, d: Mapping[str, Any], key: str, path: str, default: int | None, *,
                lo: int, hi: int) -> int:
        p = f"{path}.{key}" if path else key
        if key not in d:
            if default is None:
                raise self.fail(p, "is missing", f"add `{key}: <whole number>`")
            return default
        v = d[key]
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise self.fail(p, f"expected a whole number {lo}..{hi}, got {v!r}",
                            f"use a whole number {lo}..{hi}")
        return v

    def text(self, d: Mapping[str, Any], key: str, path: str, default: str | None) -> str:
        p = f"{path}.{key}" if path else key
        if key not in d:
            if default is None:
                raise self.fail(p, "is missing", f"add `{key}: <text>`")
            return default
        v = d[key]
        if not isinstance(v, str) or not v.strip():
            raise self.fail(p, f"expected text, got {v!r}", "write a non-empty text")
        return v

    def range_pair(self, d: Mapping[str, Any], key: str, path: str,
                   default: tuple[float, float], *, lo: float, hi: float,
                   unit: str) -> tuple[float, float]:
        """`[min, max]` (or one number for both)."""
        p = f"{path}.{key}"
        if key not in d:
            return default
        v = d[key]
        if isinstance(v, int | float) and not isinstance(v, bool):
            v = [v, v]
        if (not isinstance(v, list) or len(v) != 2
                or any(isinstance(x, bool) or not isinstance(x, int | float) for x in v)):
            raise self.fail(p, f"expected [min, max], got {v!r}", f"write [min, max] in {unit}")
        a, b = float(v[0]), float(v[1])
        if not (lo <= a <= b <= hi):
            raise self.fail(p, f"{v!r} is not a range within {lo:g}..{hi:g}",
                            f"write [min, max] with {lo:g} <= min <= max <= {hi:g} {unit}")
        return a, b


def load_suite(path: str | Path) -> Suite:
    """Read a suite file, expand its generators and validate every scenario."""
    from papf_companion.suite.generators import expand_generator

    path = Path(path)
    file = str(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(file, "", f"cannot read the suite file ({exc.strerror})",
                          "check the path, e.g. config/suites/imazu.yaml") from None
    except yaml.YAMLError as exc:
        raise ConfigError(file, "", f"YAML syntax error: {exc}", "correct the YAML") from None
    f = Fields(file)
    d = f.mapping(data, "", TOP_KEYS)
    name = f.text(d, "name", "", path.stem)
    service_config = _service_path(f, d, path)
    overrides = d.get("service") or {}
    if not isinstance(overrides, dict):
        raise f.fail("service", f"expected a mapping, got {overrides!r}",
                     "write service-config sections, e.g. `service: {planner: {k_rep: 200}}`")
    defaults = d.get("defaults") or {}
    if not isinstance(defaults, dict):
        raise f.fail("defaults", f"expected a mapping, got {defaults!r}",
                     "write sitl-boat scenario sections (home, sensors, params, truth, ...)")
    scoring = _scoring(f, d.get("scoring"))
    defaults = deep_merge(defaults, {"truth": {"near_miss_m": scoring.near_miss_m}})
    runs: list[RunSpec] = []
    raw = d.get("scenarios") or []
    if not isinstance(raw, list):
        raise f.fail("scenarios", f"expected a list, got {raw!r}", "write `- name: ..` items")
    for i, item in enumerate(raw):
        p = f"scenarios[{i}]"
        s = f.mapping(item, p, SCENARIO_KEYS)
        scen = s.get("scenario")
        if not isinstance(scen, dict):
            raise f.fail(f"{p}.scenario", "is missing or not a mapping",
                         "give the sitl-boat scenario keys (start, obstacles, traffic, task)")
        runs.append(RunSpec(f.text(s, "name", p, None), f.text(s, "situation", p, "scenario"),
                            scen))
    gens = d.get("generators") or []
    if not isinstance(gens, list):
        raise f.fail("generators", f"expected a list, got {gens!r}",
                     "write `- encounters: {..}` or `- random_traffic: {..}` items")
    for i, g in enumerate(gens):
        runs.extend(expand_generator(f, g, f"generators[{i}]"))
    if not runs:
        raise f.fail("scenarios", "the suite has no runs",
                     "add `scenarios:` items or `generators:`")
    final = []
    seen: set[str] = set()
    for r in runs:
        if r.name in seen:
            raise f.fail("scenarios", f"two runs are named {r.name!r}",
                         "give every scenario its own name")
        seen.add(r.name)
        scen = deep_merge(defaults, r.scenario)
        scen.setdefault("name", r.name)
        _check_scenario(f, r.name, scen)
        final.append(RunSpec(r.name, r.situation, scen, r.params))
    return Suite(name=name, source=path, service_config=service_config,
                 service_overrides=overrides,
                 max_sim_s=f.number(d, "max_sim_s", "", 1200.0, lo=10.0, hi=1e6, unit="s"),
                 scoring=scoring, runs=tuple(final),
                 description=str(d.get("description") or "").strip())


def _service_path(f: Fields, d: Mapping[str, Any], suite_path: Path) -> Path:
    root = Path(__file__).resolve().parents[2]
    raw = f.text(d, "service_config", "", "") or str(root / "config" / "service.yaml")
    p = Path(raw)
    if not p.is_absolute():
        p = (suite_path.parent / p).resolve()
    if not p.is_file():
        raise f.fail("service_config", f"{p} is not a file",
                     "give the service config to start from, relative to the suite file")
    return p


def _scoring(f: Fields, raw: Any) -> Scoring:
    d = f.mapping(raw, "scoring", SCORING_KEYS)
    near = f.number(d, "near_miss_m", "scoring", 5.0, lo=0.0, hi=1000.0, unit="m")
    return Scoring(near_miss_m=near, colregs=ColregsThresholds.from_mapping(
        f, d.get("colregs"), "scoring.colregs"))


def _check_scenario(f: Fields, name: str, scen: dict[str, Any]) -> None:
    from sitl_boat.scenario import ScenarioError, scenario_from_dict

    source = f"{f.file}: run {name}"
    try:
        scenario_from_dict(scen, source=source)
    except ScenarioError as exc:
        raise ConfigError(f.file, f"run {name}", str(exc).removeprefix(source + ": ")) from None
    if scen.get("channels") is not None:  # the companion's, which the simulator ignores
        from papf_companion.chart.yamlchart import parse_channels
        from papf_companion.geodesy import LocalFrame

        home = scen["home"]
        parse_channels(scen["channels"], f"run {name}.channels", f.file, {},
                       LocalFrame(home["lat_deg"], home["lon_deg"]))
    task = scen.get("task") or {}
    goals = task.get("goals") if isinstance(task, dict) else None
    if not goals:
        raise f.fail(f"run {name}.task.goals", "is missing",
                     "add `task: {goals: [{x_m: .., y_m: .., acceptance_radius_m: ..}]}`")
