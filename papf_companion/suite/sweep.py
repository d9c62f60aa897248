"""Parameter sweeps: a suite over the cross product (or a seeded sample) of parameter values.

A parameter is a dotted service-config key (`planner.k_rep`, `planner.d_prd_m`,
`contacts.safety_margin_m`); each combination's runs get those values on top of the suite's
service config, and are named `pNNN-RUN`.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import yaml

from papf_companion.config.errors import ConfigError
from papf_companion.suite.spec import RunSpec


def parse_param(text: str) -> tuple[str, list[Any]]:
    """`planner.k_rep=100,200,400` -> ("planner.k_rep", [100, 200, 400])."""
    key, sep, values = text.partition("=")
    key = key.strip()
    if not sep or not key or not values.strip() or any(not p for p in key.split(".")):
        raise ConfigError("--param", text, "expected SECTION.KEY=V1,V2,...",
                          "e.g. --param planner.k_rep=100,200,400")
    out = []
    for raw in values.split(","):
        v = yaml.safe_load(raw.strip())
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ConfigError("--param", key, f"value {raw.strip()!r} is not a number",
                              "give numbers separated by commas")
        out.append(v)
    return key, out


def combinations(params: Sequence[tuple[str, list[Any]]], sample: int | None = None,
                 seed: int = 0) -> list[dict[str, Any]]:
    """The cross product of the values, in order, or `sample` of them drawn with `seed`."""
    names = [k for k, _ in params]
    if len(set(names)) != len(names):
        raise ConfigError("--param", names[0], "a parameter is given twice",
                          "give each parameter once, with all its values")
    grid = [dict(zip(names, vals, strict=True))
            for vals in itertools.product(*(v for _, v in params))]
    if sample is not None and sample < len(grid):
        picked = sorted(random.Random(seed).sample(range(len(grid)), sample))
        grid = [grid[i] for i in picked]
    return grid


def sweep_runs(runs: Sequence[RunSpec], combos: Sequence[Mapping[str, Any]]) -> list[RunSpec]:
    return [replace(r, name=f"p{i:03d}-{r.name}", params=tuple(c.items()))
            for i, c in enumerate(combos) for r in runs]


def combo_scores(rows: Sequence[Mapping[str, Any]], encounters: Sequence[Mapping[str, Any]],
                 combos: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per combination: the rates and figures the sweep plot shows."""
    out = []
    for i, c in enumerate(combos):
        tag = f"p{i:03d}-"
        rs = [r for r in rows if r["run"].startswith(tag)]
        es = [e for e in encounters if e["run"].startswith(tag)]
        mins = [r["min_vessel_m"] for r in rs if r.get("min_vessel_m") is not None]
        ratios = [r["path_ratio"] for r in rs if r.get("path_ratio") is not None]
        out.append({
            "combo": f"p{i:03d}", "values": dict(c), "runs": len(rs),
            "ok_rate": sum(bool(r["ok"]) for r in rs) / len(rs) if rs else None,
            "collisions": sum(r.get("collisions") or 0 for r in rs),
            "near_misses": sum(r.get("near_misses") or 0 for r in rs),
            "colregs_pass_rate": (sum(e["verdict"] == "pass" for e in es) / len(es)
                                  if es else None),
            "min_vessel_m": min(mins) if mins else None,
            "mean_min_vessel_m": sum(mins) / len(mins) if mins else None,
            "mean_path_ratio": sum(ratios) / len(ratios) if ratios else None,
        })
    return out


def combos_markdown(scores: Sequence[Mapping[str, Any]], names: Sequence[str]) -> str:
    head = ("| combo | " + " | ".join(names) + " | runs | ok | collisions | near misses | "
            "COLREGs pass | min vessel m | mean min vessel m | mean path ratio |")
    lines = ["## Per parameter combination", "", head,
             "|" + "---|" * (len(names) + 9)]

    def f(v: Any, fmt: str) -> str:
        return "" if v is None else format(v, fmt)

    for s in scores:
        lines.append(f"| {s['combo']} | " + " | ".join(str(s["values"][n]) for n in names)
                     + f" | {s['runs']} | {f(s['ok_rate'], '.0%')} | {s['collisions']} | "
                     f"{s['near_misses']} | {f(s['colregs_pass_rate'], '.0%')} | "
                     f"{f(s['min_vessel_m'], '.2f')} | {f(s['mean_min_vessel_m'], '.2f')} | "
                     f"{f(s['mean_path_ratio'], '.3f')} |")
    return "\n".join(lines) + "\n"
