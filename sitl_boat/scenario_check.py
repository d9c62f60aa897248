"""Reading a scenario file with line numbers, and checking its values with messages that
name the file, the line, the key path, what is allowed and how to fix it.

Kept apart from the sections (sitl_boat.scenario, sitl_boat.scenario_objects) so each of them
is only what its keys mean; every mistake ends as a ScenarioError from here.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Mapping
from typing import Any

import yaml


class ScenarioError(ValueError):
    """A scenario file (or dict) that cannot be used; the message says what to change."""


def load_yaml(text: str, source: str) -> tuple[Any, dict[str, int]]:
    """Parse YAML, returning the data and the 1-based line of every key path."""
    loader = yaml.SafeLoader(text)
    lines: dict[str, int] = {}
    try:
        node = loader.get_single_node()
        if node is None:
            return {}, lines

        def build(n: yaml.Node, path: str) -> Any:
            lines[path] = n.start_mark.line + 1
            if isinstance(n, yaml.MappingNode):
                out: dict[Any, Any] = {}
                for k_node, v_node in n.value:
                    key = loader.construct_object(k_node, deep=True)
                    child = f"{path}.{key}" if path else str(key)
                    if key in out:
                        raise ScenarioError(
                            f"{source}:{k_node.start_mark.line + 1}: {child}: duplicate key. "
                            f"Fix: keep one '{key}' entry.")
                    lines[child] = k_node.start_mark.line + 1
                    out[key] = build(v_node, child)
                return out
            if isinstance(n, yaml.SequenceNode):
                return [build(item, f"{path}[{i}]") for i, item in enumerate(n.value)]
            return loader.construct_object(n, deep=True)

        return build(node, ""), lines
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark else source
        raise ScenarioError(f"{where}: YAML syntax error: {exc.problem or exc}. "
                            f"Fix: correct the YAML at that line (indentation, a missing ':' "
                            f"or an unclosed bracket are the usual causes).") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{source}: YAML error: {exc}") from None
    finally:
        loader.dispose()


class Checker:
    """Reads values out of the parsed YAML, failing with a precise message."""

    def __init__(self, source: str, lines: Mapping[str, int]) -> None:
        self.source = source
        self.lines = lines

    def fail(self, path: str, problem: str, fix: str) -> ScenarioError:
        line = self.lines.get(path)
        probe = path
        while line is None and probe:
            parent = re.sub(r"(\.[^.\[\]]+|\[\d+\])$", "", probe)
            if parent == probe:  # a top-level key with no line: nothing left to strip
                break
            probe = parent
            line = self.lines.get(probe)
        where = f"{self.source}:{line}" if line is not None else self.source
        return ScenarioError(f"{where}: {path}: {problem}. Fix: {fix}")

    def mapping(self, value: Any, path: str, allowed: Mapping[str, str]) -> dict[str, Any]:
        """A mapping whose keys are all in ``allowed`` (key -> description for the fix)."""
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail(path, f"expected a mapping of keys, got {value!r}",
                            f"write '{path}:' followed by indented 'key: value' lines")
        for key in value:
            if not isinstance(key, str) or key not in allowed:
                child = f"{path}.{key}" if path else str(key)
                close = difflib.get_close_matches(str(key), list(allowed), n=1)
                hint = f"did you mean '{close[0]}'? " if close else ""
                raise self.fail(child, f"unknown key {key!r}",
                                f"{hint}allowed keys here: {', '.join(allowed)}")
        return value

    def number(self, data: Mapping[str, Any], key: str, path: str, *, lo: float, hi: float,
               unit: str, default: float | None = None, lo_open: bool = False,
               hi_open: bool = False) -> float:
        p = join(path, key)
        if key not in data:
            if default is None:
                parent = path or "the top level"
                raise self.fail(p, "required key is missing",
                                f"add '{key}: <number in {unit}>' under '{parent}'")
            return default
        value = data[key]
        allowed = (f"{lo} {'<' if lo_open else '<='} {key} {'<' if hi_open else '<='} {hi} "
                   f"({unit})")
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(p, f"expected a number, got {value!r}", f"use a number: {allowed}")
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(p, f"got {value!r}, which is not a finite number",
                            f"use a finite number: {allowed}")
        bad_lo = value <= lo if lo_open else value < lo
        bad_hi = value >= hi if hi_open else value > hi
        if bad_lo or bad_hi:
            raise self.fail(p, f"{value!r} is out of range; allowed {allowed}",
                            "set a value within that range")
        return value

    def integer(self, data: Mapping[str, Any], key: str, path: str, *, lo: int, hi: int,
                default: int | None = None, what: str = "an integer") -> int:
        p = join(path, key)
        if key not in data:
            if default is None:
                raise self.fail(p, "required key is missing", f"add '{key}: <{what}>'")
            return default
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(p, f"expected {what}, got {value!r}",
                            f"use a whole number {lo} <= {key} <= {hi}")
        if not lo <= value <= hi:
            raise self.fail(p, f"{value!r} is out of range; allowed {lo} <= {key} <= {hi}",
                            "set a value within that range")
        return value

    def boolean(self, data: Mapping[str, Any], key: str, path: str, default: bool) -> bool:
        if key not in data:
            return default
        value = data[key]
        if not isinstance(value, bool):
            raise self.fail(join(path, key), f"expected true or false, got {value!r}",
                            "write true or false")
        return value

    def string(self, data: Mapping[str, Any], key: str, path: str, *, max_len: int,
               default: str | None = None) -> str:
        p = join(path, key)
        if key not in data:
            if default is None:
                raise self.fail(p, "required key is missing", f"add '{key}: <text>'")
            return default
        value = data[key]
        if not isinstance(value, str) or not value.strip():
            raise self.fail(p, f"expected non-empty text, got {value!r}",
                            "write the text, quoted if it looks like a number")
        if len(value) > max_len:
            raise self.fail(p, f"{value!r} is {len(value)} characters; at most {max_len} allowed",
                            f"shorten it to {max_len} characters")
        return value

    def points(self, value: Any, path: str, *, min_points: int, lat_lon: bool
               ) -> list[tuple[float, float]]:
        """A list of [a, b] pairs (x_m, y_m or lat_deg, lon_deg)."""
        shape = "[[lat_deg, lon_deg], ...]" if lat_lon else "[[x_m, y_m], ...]"
        if not isinstance(value, list) or len(value) < min_points:
            raise self.fail(path, f"expected a list of at least {min_points} points, got "
                            f"{value!r}", f"write {shape}")
        out = []
        for i, pt in enumerate(value):
            p = f"{path}[{i}]"
            out.append(self.pair(pt, p, lat_lon=lat_lon))
        return out

    def pair(self, pt: Any, p: str, *, lat_lon: bool) -> tuple[float, float]:
        shape = "[lat_deg, lon_deg]" if lat_lon else "[x_m, y_m]"
        if not isinstance(pt, list) or len(pt) != 2:
            raise self.fail(p, f"expected a point {shape}, got {pt!r}", f"write {shape}")
        names = ("lat_deg", "lon_deg") if lat_lon else ("x_m", "y_m")
        limits = ((-90.0, 90.0), (-180.0, 180.0)) if lat_lon else ((-1e6, 1e6), (-1e6, 1e6))
        vals = []
        for j in range(2):
            vals.append(self.number({names[j]: pt[j]}, names[j], f"{p}", lo=limits[j][0],
                                    hi=limits[j][1], unit="degrees" if lat_lon else "m"))
        return vals[0], vals[1]


def join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def exactly_one(chk: Checker, data: Mapping[str, Any], path: str, keys: tuple[str, ...]) -> str:
    present = [k for k in keys if k in data]
    if len(present) != 1:
        got = "none of them" if not present else " and ".join(present)
        raise chk.fail(path, f"needs exactly one of {', '.join(keys)}, got {got}",
                       f"give one of {', '.join(keys)}")
    return present[0]
