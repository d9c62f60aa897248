"""A suite's outputs: results.csv (one row a run), encounters.csv, summary.md."""

from __future__ import annotations

import csv
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from papf_companion.suite.colregs import RULES
from papf_companion.suite.score import ENCOUNTER_FIELDS, ROW_FIELDS, severity

WORST_N = 10


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]], fields: Sequence[str]) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(fields), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in fields})


def _pct(n: int, d: int) -> str:
    return f"{n}/{d} ({100.0 * n / d:.0f} %)" if d else "0/0"


def _num(v: Any, fmt: str = ".1f") -> str:
    return "" if v is None or v == "" else format(float(v), fmt)


def totals(rows: Sequence[Mapping[str, Any]], encounters: Sequence[Mapping[str, Any]]
           ) -> dict[str, Any]:
    """The headline figures of a suite (also what `suite run` prints)."""
    vessel = [r["min_vessel_m"] for r in rows if r.get("min_vessel_m") is not None]
    return {
        "runs": len(rows),
        "ok": sum(bool(r["ok"]) for r in rows),
        "reached": sum(bool(r["reached"]) for r in rows),
        "errors": sum(r["status"] == "error" for r in rows),
        "runs_with_collision": sum((r.get("collisions") or 0) > 0 for r in rows),
        "collisions": sum(r.get("collisions") or 0 for r in rows),
        "runs_with_near_miss": sum((r.get("near_misses") or 0) > 0 for r in rows),
        "near_misses": sum(r.get("near_misses") or 0 for r in rows),
        "encounters": len(encounters),
        "colregs_pass": sum(e["verdict"] == "pass" for e in encounters),
        "min_vessel_m": min(vessel) if vessel else None,
    }


def totals_line(t: Mapping[str, Any]) -> str:
    return (f"{t['ok']}/{t['runs']} runs ok, {t['reached']} reached, "
            f"{t['collisions']} collisions in {t['runs_with_collision']} runs, "
            f"{t['near_misses']} near misses in {t['runs_with_near_miss']} runs, "
            f"COLREGs {t['colregs_pass']}/{t['encounters']} encounters passed, closest vessel "
            f"{_num(t['min_vessel_m'], '.2f') or '-'} m hull to hull")


def summary_markdown(title: str, rows: Sequence[Mapping[str, Any]],
                     encounters: Sequence[Mapping[str, Any]], meta: Mapping[str, Any]) -> str:
    t = totals(rows, encounters)
    lines = [f"# {title}", ""]
    lines += [f"- {k}: {v}" for k, v in meta.items()]
    lines += ["", "## Totals", "",
              f"- runs ok (all goals reached, no collision, no near miss): "
              f"{_pct(t['ok'], t['runs'])}",
              f"- goal reached: {_pct(t['reached'], t['runs'])}",
              f"- collisions: {t['collisions']} (in {t['runs_with_collision']} runs)",
              f"- near misses: {t['near_misses']} (in {t['runs_with_near_miss']} runs)",
              f"- runs that could not be run: {t['errors']}",
              f"- COLREGs encounters passed: {_pct(t['colregs_pass'], t['encounters'])}",
              f"- closest vessel, hull to hull: {_num(t['min_vessel_m'], '.2f') or '-'} m", ""]
    lines += ["## COLREGs by situation", "",
              "| situation | rule | encounters | passed | most common breach |",
              "|---|---|---|---|---|"]
    for situation, rule in RULES.items():
        es = [e for e in encounters if e["situation"] == situation]
        if not es:
            continue
        reasons = Counter(r.partition(":")[0] + ":" + r.partition(":")[2].split(",")[0]
                          for e in es for r in str(e["reasons"]).split("; ") if r)
        common = reasons.most_common(1)[0][0] if reasons else ""
        lines.append(f"| {situation} | {rule} | {len(es)} | "
                     f"{_pct(sum(e['verdict'] == 'pass' for e in es), len(es))} | {common} |")
    worst = sorted(rows, key=severity)[:WORST_N]
    lines += ["", f"## Worst {len(worst)} runs", "",
              "| run | params | status | min vessel m | collisions | near misses | COLREGs "
              "failed | why |", "|---|---|---|---|---|---|---|---|"]
    for r in worst:
        why = r.get("failure") or "; ".join(
            f"{e['name']}: {e['reasons']}" for e in encounters
            if e["run"] == r["run"] and e["verdict"] == "fail")
        lines.append(f"| {r['run']} | {r.get('params') or ''} | {r['status']} | "
                     f"{_num(r.get('min_vessel_m'), '.2f')} | {r.get('collisions') or 0} | "
                     f"{r.get('near_misses') or 0} | {r.get('colregs_fail') or 0} | {why} |")
    lines += ["", "## Every run", "",
              "| run | situation | status | time s (straight) | path m (straight) | min vessel m "
              "| min static m | starboard in channel | first action | COLREGs |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        first = "" if r.get("first_action_t_s") in (None, "") else (
            f"{_num(r['first_action_t_s'], '.0f')} s at {_num(r['first_action_range_m'], '.0f')}"
            " m")
        verdicts = "<br>".join(
            f"{e['name']}: {e['situation']} {e['verdict'].upper()}"
            + (f" ({e['reasons']})" if e["reasons"] else "")
            for e in encounters if e["run"] == r["run"])
        lines.append(
            f"| {r['run']} | {r['situation']} | {r['status']} | {_num(r.get('time_s'), '.0f')} "
            f"({_num(r.get('straight_time_s'), '.0f')}) | {_num(r.get('path_m'), '.0f')} "
            f"({_num(r.get('straight_m'), '.0f')}) | {_num(r.get('min_vessel_m'), '.2f')} | "
            f"{_num(r.get('min_static_m'), '.2f')} | {_num(r.get('channel_starboard'), '.0%')} "
            f"| {first} | {verdicts} |")
    lines += ["", "Distances are hull to hull (own hull rectangle to each vessel's AIS hull "
              "rectangle and each obstacle's outline) from the simulator's truth; ranges at "
              "first action are centre to centre. See docs/suites.md for how each COLREGs "
              "verdict is judged.", ""]
    return "\n".join(lines)


def write_outputs(out: Path, title: str, results: Sequence[Mapping[str, Any]],
                  meta: Mapping[str, Any], row_fields: Sequence[str] = ROW_FIELDS
                  ) -> tuple[list[dict], list[dict]]:
    rows = [dict(r["row"]) for r in results]
    encounters = [dict(e) for r in results for e in r["encounters"]]
    write_csv(out / "results.csv", rows, row_fields)
    write_csv(out / "encounters.csv", encounters, ENCOUNTER_FIELDS)
    (out / "summary.md").write_text(summary_markdown(title, rows, encounters, meta),
                                    encoding="utf-8")
    return rows, encounters
