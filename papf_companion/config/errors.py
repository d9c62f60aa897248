"""The one error type for bad configuration: names the file, the key, the line and the fix."""

from __future__ import annotations


class ConfigError(ValueError):
    """A configuration file is unusable; the message says where and how to fix it.

    Callers give up (exit 2) on it: no retry helps until the file is edited.
    """

    def __init__(self, file: str, key: str, problem: str, fix: str = "", line: int | None = None):
        self.file, self.key, self.problem, self.fix, self.line = file, key, problem, fix, line
        where = f"{file}:{line}" if line is not None else file
        text = f"{where}: {key}: {problem}" if key else f"{where}: {problem}"
        if fix:
            text += f" ({fix})"
        super().__init__(text)
