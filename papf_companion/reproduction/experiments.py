"""The paper's three experiments, run on our scenario files; see docs/reproduction.md."""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from papf_companion.config.scenario import PlannerScenario, load_planner_scenario
from papf_companion.planning import Variant
from papf_companion.reproduction.figures import plot_runs
from papf_companion.reproduction.kinematic import Run, run_kinematic

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "config" / "scenarios"

# The paper's Table 1 (pixels and steps; its angles are per step).
PAPER_TABLE1 = {
    "tapf": {"max_turn_deg_per_step": 134.5e-3, "steps": 4182},
    "al": {"max_turn_deg_per_step": 3.5e-3, "steps": 4191},
    "al_va": {"max_turn_deg_per_step": 5.2e-3, "steps": 2314},
    "papf": {"max_turn_deg_per_step": 3.5e-3, "steps": 2226},
}
ROW_NAMES = {
    "tapf": "Traditional APF",
    "al": "Only AL APF",
    "al_va": "Both AL and VA APF",
    "papf": "Predictive APF",
}


@dataclass(frozen=True)
class Experiments:
    table1: PlannerScenario
    crescent: PlannerScenario
    reachability: PlannerScenario


def load_experiments(directory: Path = SCENARIO_DIR) -> Experiments:
    return Experiments(
        load_planner_scenario(directory / "table1.yaml"),
        load_planner_scenario(directory / "crescent.yaml"),
        load_planner_scenario(directory / "reachability.yaml"),
    )


def run_variant(scenario: PlannerScenario, variant: str, goal_index: int = 0) -> Run:
    return run_kinematic(
        scenario.start,
        scenario.goals[goal_index],
        scenario.obstacles,
        scenario.params.with_variant(variant),
        scenario.max_steps,
    )


def run_all(experiments: Experiments) -> tuple[dict[str, Any], dict[str, dict[str, Run]]]:
    """All runs; returns the results.json document and the runs for the figures."""
    runs: dict[str, dict[str, Run]] = {"table1": {}, "crescent": {}}
    results: dict[str, Any] = {"table1": {}, "crescent": {}, "reachability": {}}
    for v in Variant:
        runs["table1"][v.value] = run_variant(experiments.table1, v.value)
        results["table1"][v.value] = runs["table1"][v.value].metrics.as_dict()
    for v in (Variant.TAPF, Variant.PAPF):
        runs["crescent"][v.value] = run_variant(experiments.crescent, v.value)
        results["crescent"][v.value] = runs["crescent"][v.value].metrics.as_dict()
        reach_runs = [
            run_variant(experiments.reachability, v.value, i)
            for i in range(len(experiments.reachability.goals))
        ]
        runs[f"reachability_{v.value}"] = {str(i): r for i, r in enumerate(reach_runs)}
        results["reachability"][v.value] = {
            "reached": sum(r.metrics.reached for r in reach_runs),
            "total": len(reach_runs),
            "runs": [
                {"goal": {"x_m": g.x_m, "y_m": g.y_m}, **r.metrics.as_dict()}
                for g, r in zip(experiments.reachability.goals, reach_runs, strict=True)
            ],
        }
    return results, runs


def table1_markdown(results: dict[str, Any]) -> str:
    """Our Table 1 beside the paper's, with the ratios to TAPF that make them comparable."""
    ours = results["table1"]
    base_steps = ours["tapf"]["steps"]
    lines = [
        "| Method | paper: max turn per step (deg) | paper: steps | paper: steps vs TAPF "
        "| ours: max turn per step (deg) | ours: after the first 10 s | ours: steps "
        "| ours: steps vs TAPF | ours: reached |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for key, row in ROW_NAMES.items():
        paper = PAPER_TABLE1[key]
        m = ours[key]
        lines.append(
            f"| {row} | {paper['max_turn_deg_per_step']:.4g} | {paper['steps']} | "
            f"{paper['steps'] / PAPER_TABLE1['tapf']['steps']:.2f} | "
            f"{m['max_turn_deg_per_step']:.2f} | {m['max_turn_deg_per_step_after_10s']:.2f} | "
            f"{m['steps']} | {m['steps'] / base_steps:.2f} | "
            f"{'yes' if m['reached'] else 'no (' + m['status'] + ')'} |"
        )
    return "\n".join(lines) + "\n"


def reproduce(out_dir: Path, experiments: Experiments | None = None) -> dict[str, Any]:
    """Run everything and write results.json, table1.md and the figures into out_dir."""
    experiments = experiments or load_experiments()
    out_dir.mkdir(parents=True, exist_ok=True)
    results, runs = run_all(experiments)
    (out_dir / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    (out_dir / "table1.md").write_text(table1_markdown(results))
    titles = {
        "table1": "Table 1: one island, four variants",
        "crescent": "Crescent (concave) island",
    }
    for name, title in titles.items():
        scenario: PlannerScenario = getattr(experiments, name)
        plot_runs(
            list(runs[name].values()),
            list(runs[name]),
            scenario.obstacles,
            scenario.goals,
            scenario.params,
            title,
            out_dir / f"{name}.png",
        )
    re = experiments.reachability
    for v in ("tapf", "papf"):
        reach = results["reachability"][v]
        plot_runs(
            list(runs[f"reachability_{v}"].values()),
            [f"goal {i}" for i in range(len(re.goals))],
            re.obstacles,
            re.goals,
            re.params,
            f"Reachability, {v.upper()}: {reach['reached']} of {reach['total']} goals",
            out_dir / f"reachability_{v}.png",
            profiles=False,
        )
    return results


SENSITIVITY_D_PRD_M = (30.0, 40.0, 50.0, 60.0, 80.0, 100.0)


def sensitivity(experiments: Experiments | None = None) -> list[dict[str, Any]]:
    """PAPF outcomes as d_prd varies (K_prd fixed): how much the results hang on that choice."""
    experiments = experiments or load_experiments()
    rows = []
    for d_prd in SENSITIVITY_D_PRD_M:

        def papf(s: PlannerScenario, goal_index: int = 0, d: float = d_prd) -> Run:
            params = replace(s.params.with_variant("papf"), d_prd_m=d)
            return run_kinematic(s.start, s.goals[goal_index], s.obstacles, params, s.max_steps)

        t1 = papf(experiments.table1).metrics
        cr = papf(experiments.crescent).metrics
        reach = [
            papf(experiments.reachability, i).metrics.reached
            for i in range(len(experiments.reachability.goals))
        ]
        rows.append(
            {
                "d_prd_m": d_prd,
                "table1_steps": t1.steps,
                "table1_reached": t1.reached,
                "table1_min_clearance_m": round(t1.min_clearance_m, 2),
                "crescent_reached": cr.reached,
                "crescent_status": cr.status,
                "reachability_reached": sum(reach),
                "reachability_total": len(reach),
            }
        )
    return rows


def sensitivity_markdown(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| d_prd (m) | Table 1 steps | Table 1 min clearance (m) | crescent | reachability |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        crescent = "reached" if r["crescent_reached"] else r["crescent_status"]
        lines.append(
            f"| {r['d_prd_m']:g} | {r['table1_steps']} | {r['table1_min_clearance_m']} | "
            f"{crescent} | {r['reachability_reached']} of {r['reachability_total']} |"
        )
    return "\n".join(lines) + "\n"
