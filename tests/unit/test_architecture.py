"""The import rules docs/architecture.md states, checked on the source (ast, no imports run).

* The guidance core and its pieces hold no socket, clock or file: no asyncio, socket, time,
  transport, tlog or event-log imports there.
* The layers below the service never import it.
* sitl_boat's autopilot has no import circle: no module of it imports `core` (the handlers
  see the autopilot as a Protocol, the mixins it is made of are imported by it).
* No module is over the line limit but those listed, which are to shrink.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PKG = ROOT / "papf_companion"
SANS_IO = [*sorted((PKG / "guidance").glob("*.py")),
           *(PKG / "service" / f"{name}.py" for name in
             ("core", "cycle", "goal_setup", "sensing", "telemetry", "vehicle_params",
              "status", "keepup", "records", "dispatch", "link_events", "mission_follow",
              "failsafe", "keep_clear_episode", "reporting", "vehicle_time"))]
FORBIDDEN_IN_CORE = ("asyncio", "socket", "time", "papf_companion.mavlink.transport",
                     "papf_companion.mavlink.tlog", "papf_companion.service.eventlog",
                     "papf_companion.service.app", "papf_companion.service.clock")


def imports(path: Path) -> set[str]:
    """Every module a file imports, TYPE_CHECKING blocks and function bodies included."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)
    return found


def test_the_guidance_core_does_no_io_and_reads_no_clock() -> None:
    assert (PKG / "service" / "core.py") in SANS_IO
    for path in SANS_IO:
        bad = sorted(m for m in imports(path)
                     if any(m == f or m.startswith(f + ".") for f in FORBIDDEN_IN_CORE))
        assert not bad, f"{path.relative_to(ROOT)} imports {bad}"


def test_the_lower_layers_never_import_the_service_or_guidance() -> None:
    for layer in ("planning", "mavlink", "estimation"):
        for path in (PKG / layer).rglob("*.py"):
            bad = sorted(m for m in imports(path)
                         if m.startswith(("papf_companion.service", "papf_companion.guidance")))
            assert not bad, f"{path.relative_to(ROOT)} imports {bad}"
    for path in (PKG / "guidance").glob("*.py"):
        assert not [m for m in imports(path) if m.startswith("papf_companion.service")], path


def test_sitl_boat_autopilot_has_no_import_circle() -> None:
    pkg = ROOT / "sitl_boat" / "autopilot"
    modules = {p.stem: p for p in pkg.glob("*.py") if p.stem != "__init__"}
    graph = {}
    for name, path in modules.items():
        deps = set()
        for m in imports(path):
            for other in modules:
                if other != name and (m == f"sitl_boat.autopilot.{other}"
                                      or m.startswith(f"sitl_boat.autopilot.{other}.")):
                    deps.add(other)
        graph[name] = deps
    state: dict[str, str] = {}

    def visit(node: str, path: list[str]) -> None:
        state[node] = "open"
        for dep in sorted(graph[node]):
            assert state.get(dep) != "open", f"import circle: {' -> '.join([*path, dep])}"
            if dep not in state:
                visit(dep, [*path, dep])
        state[node] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])
    importers = sorted(name for name, deps in graph.items() if "core" in deps)
    assert not importers, f"{importers} import core.py: take what they need from state.py"


MAX_MODULE_LINES = 400
"""Small modules with one job each: a module over this is split unless it is one thing."""
OVER_THE_LIMIT: dict[str, int] = {}
"""The modules still over the limit, with their line counts when they were listed: each is
to be split (then taken off this list), not to grow."""


def test_no_module_is_over_the_line_limit_unless_listed() -> None:
    counts = {str(p.relative_to(ROOT)): len(p.read_text().splitlines())
              for pkg in ("papf_companion", "sitl_boat") for p in (ROOT / pkg).rglob("*.py")}
    over = sorted(f"{path} ({n} lines)" for path, n in counts.items()
                  if n > MAX_MODULE_LINES and path not in OVER_THE_LIMIT)
    assert not over, f"over {MAX_MODULE_LINES} lines; split them: {over}"
    stale = sorted(path for path in OVER_THE_LIMIT
                   if counts.get(path, 0) <= MAX_MODULE_LINES)
    assert not stale, f"within the limit now (or gone): take them off OVER_THE_LIMIT: {stale}"
