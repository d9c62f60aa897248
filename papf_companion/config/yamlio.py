"""YAML loading that keeps line numbers, and a small typed reader for validated sections.

`load_yaml` returns plain Python data plus a map from key path to line, so every error can name
the file, the key path (`obstacles[2].circle.radius_m`) and its line. `Section` reads one mapping
with typed getters that check ranges and report unknown keys.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, NoReturn

import yaml

from papf_companion.config.errors import ConfigError


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads YAML 1.2 floats such as `1e-9` (YAML 1.1 wants `1.0e-9`)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _walk(node: yaml.Node, path: str, lines: dict[str, int], loader: _Loader) -> Any:
    lines[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            key = str(key_node.value)
            child = f"{path}.{key}" if path else key
            if key in out:
                raise ConfigError(
                    "", child, "duplicate key", "keep one", key_node.start_mark.line + 1
                )
            lines[child] = key_node.start_mark.line + 1
            out[key] = _walk(value_node, child, lines, loader)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_walk(item, f"{path}[{i}]", lines, loader) for i, item in enumerate(node.value)]
    return loader.construct_object(node, deep=True)


def load_yaml(path: str | Path) -> tuple[Any, dict[str, int]]:
    """Parse a YAML file; syntax errors become a ConfigError with the line."""
    file = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise ConfigError(file, "", f"cannot read the file: {reason}", "check the path") from exc
    nul = text.find("\x00")
    if nul >= 0:  # PyYAML's reader would raise an error of its own, with no file or key
        raise ConfigError(file, "", "the file contains a NUL byte (a truncated or corrupted "
                          "copy?)", "restore the file from a good copy",
                          text.count("\n", 0, nul) + 1)
    try:
        loader = _Loader(text)
    except yaml.YAMLError as exc:  # other control characters: the reader checks up front
        raise ConfigError(file, "", f"unreadable YAML: {exc}".replace("\n", " "),
                          "remove the control characters") from None
    try:
        node = loader.get_single_node()
        if node is None:
            raise ConfigError(file, "", "the file is empty", "see config/ for examples")
        lines: dict[str, int] = {}
        try:
            data = _walk(node, "", lines, loader)
        except ConfigError as exc:
            raise ConfigError(file, exc.key, exc.problem, exc.fix, exc.line) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(
            file, "", f"YAML syntax error: {problem}", "fix the syntax", line
        ) from exc
    finally:
        loader.dispose()
    return data, lines


class Section:
    """Typed, range-checked reads from one YAML mapping; call `done()` to reject unknown keys."""

    def __init__(self, data: Any, path: str, file: str, lines: Mapping[str, int]):
        self.file, self.path, self.lines = file, path, lines
        if not isinstance(data, dict):
            self.fail("", f"must be a mapping of keys to values, got {_kind(data)}")
        self.data: dict[str, Any] = data
        self._read: set[str] = set()

    def key_path(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path and key else (key or self.path)

    def fail(self, key: str, problem: str, fix: str = "") -> NoReturn:
        path = self.key_path(key)
        raise ConfigError(self.file, path, problem, fix, self.lines.get(path))

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = None) -> Any:
        self._read.add(key)
        return self.data.get(key, default)

    def number(
        self,
        key: str,
        default: float | None = None,
        *,
        min_value: float = -math.inf,
        max_value: float = math.inf,
        min_exclusive: bool = False,
    ) -> float:
        self._read.add(key)
        if key not in self.data:
            if default is None:
                self.fail(key, "is required", f"add `{key}:` with a number")
            return float(default)
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(key, f"must be a number, got {_kind(value)} {value!r}")
        value = float(value)
        low_ok = value > min_value if min_exclusive else value >= min_value
        if not math.isfinite(value) or not low_ok or value > max_value:
            low = "(" if min_exclusive else "["
            self.fail(
                key,
                f"{value!r} is out of range",
                f"allowed range {low}{_fmt(min_value)}, {_fmt(max_value)}]",
            )
        return value

    def integer(
        self,
        key: str,
        default: int | None = None,
        *,
        min_value: int = 0,
        max_value: int = 2**31 - 1,
    ) -> int:
        self._read.add(key)
        if key not in self.data:
            if default is None:
                self.fail(key, "is required", f"add `{key}:` with a whole number")
            return int(default)  # type: ignore[arg-type]
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be a whole number, got {_kind(value)} {value!r}")
        if not min_value <= value <= max_value:
            self.fail(key, f"{value} is out of range", f"allowed range [{min_value}, {max_value}]")
        return int(value)

    def boolean(self, key: str, default: bool | None = None) -> bool:
        self._read.add(key)
        if key not in self.data:
            if default is None:
                self.fail(key, "is required", "add true or false")
            return bool(default)
        value = self.data[key]
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false, got {value!r}")
        return value

    def text(
        self, key: str, default: str | None = None, choices: Iterable[str] | None = None
    ) -> str:
        self._read.add(key)
        if key not in self.data:
            if default is None:
                self.fail(key, "is required", "add a text value")
            return str(default)
        value = self.data[key]
        if not isinstance(value, str):
            self.fail(key, f"must be text, got {_kind(value)} {value!r}")
        if choices is not None:
            allowed = list(choices)
            if value not in allowed:
                self.fail(key, f"{value!r} is not allowed", "use one of " + ", ".join(allowed))
        return value

    def section(self, key: str, required: bool = True) -> Section | None:
        self._read.add(key)
        if key not in self.data:
            if required:
                self.fail(key, "is required", f"add a `{key}:` mapping")
            return None
        return Section(self.data[key], self.key_path(key), self.file, self.lines)

    def items(self, key: str, required: bool = True) -> list[tuple[str, Any]]:
        """A list value, as (key path, item) pairs for the caller to read further."""
        self._read.add(key)
        if key not in self.data:
            if required:
                self.fail(key, "is required", f"add a `{key}:` list")
            return []
        value = self.data[key]
        if not isinstance(value, list):
            self.fail(key, f"must be a list, got {_kind(value)}")
        base = self.key_path(key)
        return [(f"{base}[{i}]", item) for i, item in enumerate(value)]

    def done(self, known: Iterable[str] = ()) -> None:
        """Reject keys nobody read (nor listed in `known`): a typo must not pass silently."""
        allowed = self._read | set(known)
        unknown = sorted(set(self.data) - allowed)
        if unknown:
            known = ", ".join(sorted(allowed))
            self.fail(unknown[0], "unknown key", f"known keys here: {known}")


def _kind(value: Any) -> str:
    return {dict: "a mapping", list: "a list", str: "text", type(None): "nothing"}.get(
        type(value), type(value).__name__
    )


def _fmt(value: float) -> str:
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return f"{value:g}"
