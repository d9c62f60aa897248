"""The layer's shape: pure cores, one I/O package (transport/), nothing from the simulator or
mavutil."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[3] / "papf_companion" / "mavlink"
IO_MODULES = {"asyncio", "socket", "serial", "selectors", "os"}
CLOCKS = {"time", "datetime"}


def _imports(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names |= {f"{node.module}.{alias.name}" for alias in node.names}
    return names


MODULES = sorted(PACKAGE.glob("*.py"))
TRANSPORT = sorted((PACKAGE / "transport").glob("*.py"))
"""The link I/O: a package of its own (one module per kind of link)."""


@pytest.mark.parametrize("path", MODULES + TRANSPORT,
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_simulator_no_mavutil(path: Path) -> None:
    imports = _imports(path)
    assert not any(name.split(".")[0] == "sitl_boat" for name in imports)
    assert not any("mavutil" in name for name in imports)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: p.name)
def test_only_transport_does_link_io_and_nothing_reads_a_clock(path: Path) -> None:
    roots = {name.split(".")[0] for name in _imports(path)}
    assert not roots & IO_MODULES
    assert not roots & CLOCKS


def test_the_package_has_the_expected_modules() -> None:
    parts = {p.stem for p in MODULES} | ({"transport"} if TRANSPORT else set())
    assert parts >= {"urls", "codec", "messages", "events", "vehicle", "mission", "transport",
                     "tlog"}
