"""Set-up-free entry point: creates ./.venv, installs the project into it, runs a job.

Needs only Python 3.11+ and pip, so a fresh machine can run the demo and the tests with one
command each (see README.md). Usage: python3 dev.py demo|test|bench [extra args].
"""

from __future__ import annotations

import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
STAMP = VENV / ".installed-pyproject"


def _run(*cmd: str | os.PathLike[str]) -> None:
    print("+", " ".join(str(c) for c in cmd), flush=True)
    subprocess.run([str(c) for c in cmd], cwd=ROOT, check=True)


def ensure_venv() -> None:
    """Create the venv and (re)install the project when pyproject.toml changed."""
    if not (BIN / "python").exists():
        venv.EnvBuilder(with_pip=True).create(VENV)
    pyproject = (ROOT / "pyproject.toml").read_text()
    if STAMP.exists() and STAMP.read_text() == pyproject:
        return
    _run(BIN / "python", "-m", "pip", "install", "--quiet", "--upgrade", "pip")
    _run(BIN / "python", "-m", "pip", "install", "--quiet", "-e", ".[dev]")
    STAMP.write_text(pyproject)


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in {"demo", "test", "bench"}:
        print(__doc__, file=sys.stderr)
        return 2
    job, extra = argv[0], argv[1:]
    ensure_venv()
    try:
        if job == "demo":
            _run(BIN / "papf-companion", "demo", "--out", "out/demo", *extra)
        elif job == "test":
            _run(BIN / "ruff", "check", ".")
            _run(BIN / "python", "-m", "pytest", *extra)
        else:
            for script in sorted((ROOT / "bench").glob("*.py")):
                _run(BIN / "python", script, *extra)
    except subprocess.CalledProcessError as exc:
        return exc.returncode or 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
