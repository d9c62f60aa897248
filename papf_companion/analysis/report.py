"""The short human summary `analyze` prints: one line per topic, the details in summary.json."""

from __future__ import annotations

from typing import Any


def _f(value: float | None, fmt: str = ".1f", unit: str = "") -> str:
    return "?" if value is None else f"{value:{fmt}}{unit}"


def _skipped(s: dict[str, Any]) -> str:
    skipped = s["bad_data"]["skipped_bytes"]
    share = s["log"].get("decoded_share")
    decoded = f", {share:.2%} of the bytes decode" if share is not None and share < 0.5 else ""
    return (f", {skipped} bytes skipped" if skipped else "") + decoded


def _vehicle(s: dict[str, Any]) -> str:
    v, fw = s["vehicle"], s["firmware"]
    text = "unknown (no autopilot heartbeat)" if v is None else (
        f"{v['type']} ({v['autopilot']}), system {v['system']}/{v['component']}")
    if fw:
        name = f"{fw['name']} " if fw.get("name") else ""
        release = fw.get("release")
        suffix = f"-{release}" if release and release != "official" else ""
        git = f" ({fw['git_hash']})" if fw.get("git_hash") else ""
        text += f", firmware {name}{fw['version']}{suffix}{git}"
    return f"vehicle: {text}"


def _time(s: dict[str, Any]) -> str:
    log = s["log"]
    rate = log["vehicle_per_wall"]
    speed = f" (vehicle clock x{rate:.3g})" if rate is not None and abs(rate - 1) > 0.1 else ""
    clock = "vehicle time" if log["time_base"].startswith("vehicle") else "tlog time (no " \
        "vehicle clock in the log)"
    return (f"time: from {log['wall_start_utc'] or '?'}, {_f(log['wall_duration_s'])} s of tlog "
            f"time, {_f(log['duration_s'])} s of {clock}{speed}, {log['reboots']} reboot(s)")


def _modes(s: dict[str, Any]) -> str:
    if not s["modes"]:
        return "modes: unknown"
    parts = ", ".join(f"{m} {d:.0f} s" for m, d in s["time_in_mode_s"].items())
    return (f"modes: {len(s['modes'])} span(s); {parts}; armed {s['armed']['total_s']:.0f} s "
            f"in {len(s['armed']['intervals'])} interval(s)")


def _travel(s: dict[str, Any]) -> str:
    t = s["travel"]
    if not t["positions"]:
        return "travel: no position in the log"
    sp, tr = t["speed"] or {}, t["turn_rate"] or {}
    return (f"travel: {_f(t['distance_m'])} m ({t['position_source']}, moves of >= "
            f"{_f(t['distance_noise_floor_m'])} m), speed mean "
            f"{_f(sp.get('mean_mps'), '.2f')} max {_f(sp.get('max_mps'), '.2f')} m/s, max turn "
            f"{_f(tr.get('max_deg_per_s'))} deg/s")


def _gps(s: dict[str, Any]) -> str:
    g = s["gps"]
    if g is None:
        return "gps: no GPS_RAW_INT"
    share = ", ".join(f"{k} {v:.0%}" for k, v in g["time_share_by_fix"].items())
    sats = g["satellites"]
    count = "?" if sats is None else f"{sats['min']:.0f}-{sats['max']:.0f}"
    return (f"gps: {share or 'one sample'}; first 3D fix at t={_f(g['first_3d_fix_t_s'])} s; "
            f"satellites {count}")


def _link(s: dict[str, Any]) -> str:
    link = s["link"]
    every = _f(link["heartbeat_interval_s"], ".2f")
    if not link["gaps"]:
        return f"link: no gaps (heartbeat every {every} s)"
    where = {"start": " before the first heartbeat", "end": " after the last heartbeat"}.get(
        link["longest_gap_where"], "")
    return (f"link: {len(link['gaps'])} gap(s), longest {link['longest_gap_wall_s']:.1f} s"
            f"{where} (heartbeat every {every} s)")


def _guided(s: dict[str, Any]) -> str | None:
    g = s["guided"]
    if g is None:
        return None
    if g["command"] == "waypoint bearing":
        modes = ", ".join(g["commanded_in_modes_s"]) or "?"
        parts = [f"waypoint bearing tracking ({g['source']}, in {modes}):"]
    else:
        parts = [f"guided ({g['source']}):"]
    n = sum(g["targets_by_type"].values())
    if n:
        parts.append(f"{n} targets ({g['targets_outside_guided']} outside GUIDED);")
    for key, unit in (("heading", "deg"), ("speed", "mps")):
        doc = g.get(key)
        if doc and doc["error"]:
            e = doc["error"]
            r = doc["response"]
            how = f" ({r['lag_method']})" if r["lag_method"] else ""
            parts.append(f"{key} error mean |e| {e[f'mean_abs_{unit}']:.2f} p95 "
                         f"{e[f'p95_abs_{unit}']:.2f} {unit.replace('mps', 'm/s')}, lag "
                         f"{_f(r['lag_s'], '.2f')} s{how};")
    return " ".join(parts).rstrip(";")


def _safety(s: dict[str, Any]) -> str:
    sa = s["safety"]
    parts = []
    obs = [o for o in sa["obstacles"] if o["min_clearance_m"] is not None]
    if obs:
        o = min(obs, key=lambda o: o["min_clearance_m"])
        parts.append(f"{len(obs)} obstacle(s), min clearance {o['min_clearance_m']:.1f} m "
                     f"({o['name']})")
    cs = [c for c in sa["contacts"] if c["cpa"]]
    if cs:
        c = min(cs, key=lambda c: c["cpa"]["distance_m"])
        who = c["name"] or c["mmsi"]
        parts.append(f"{len(sa['contacts'])} contact(s), closest CPA "
                     f"{c['cpa']['distance_m']:.1f} m ({who})")
    if not parts:
        return "safety: no obstacles or contacts to compare with"
    return (f"safety: {'; '.join(parts)}; {sa['collisions']} collision(s), {sa['near_misses']} "
            f"near miss(es) under {sa['near_miss_m']:g} m")


def human_summary(s: dict[str, Any]) -> str:
    """A dozen lines for the terminal."""
    log = s["log"]
    lines = [
        f"{log['file']}: {log['messages']} messages, {log['size_bytes'] / 1e6:.2f} MB, "
        f"{s['bad_data']['total']} bad records" + _skipped(s),
        _vehicle(s), _time(s), _modes(s), _travel(s), _gps(s), _link(s),
    ]
    guided = _guided(s)
    if guided:
        lines.append(guided)
    lines.append(_safety(s))
    st = s["statustexts"]
    lines.append(f"statustext: {st['count']} message(s), {len(s['guided_timeouts'])} guided "
                 "timeout(s)")
    if s["problems"]:
        lines.append("problems: " + "; ".join(
            p["kind"] + (f" {p['count']}" if p["count"] is not None else "")
            for p in s["problems"]))
    else:
        lines.append("problems: none")
    return "\n".join(lines)
