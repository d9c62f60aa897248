"""Set-up-free entry point: creates ./.venv, installs the project into it, runs a job.

Needs only Python 3.11+ and pip, so a fresh machine can run the demo and the tests with one
command each (see README.md). Usage: python3 dev.py demo|test|bench|lock [extra args].

The venv gets ``pip install -c constraints.txt -e .[dev]``: constraints.txt pins every
dependency to the versions the tests last passed with, because new releases of numpy, shapely
or pymavlink change rounding and parsing under the tests. It is reinstalled when
pyproject.toml or constraints.txt changes.

* ``test``: ruff, then pytest with one worker per core (pytest-xdist ``-n auto --dist
  loadfile``); extra arguments go to pytest (``python3 dev.py test tests/unit -x``, or
  ``-n 0`` for one process).
* ``lock``: resolves pyproject.toml's version ranges afresh in a temporary venv, runs the tests
  there (extra arguments go to pytest), checks that every frozen version has a CPython 3.11
  wheel for Linux x86_64 and aarch64, and only then rewrites constraints.txt from that venv's
  ``pip freeze --exclude-editable``. Review the diff and commit it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
CONSTRAINTS = ROOT / "constraints.txt"
STAMP = VENV / ".installed-pyproject"
JOBS = ("demo", "test", "bench", "lock")
LOCK_PLATFORMS = {
    arch: [f"manylinux_{glibc}_{arch}" for glibc in ("2_17", "2_24", "2_27", "2_28")]
    for arch in ("x86_64", "aarch64")
}
"""Where a fresh clone must install: every pin needs a CPython 3.11 wheel for both (glibc
2.28 or older), checked by ``lock`` before it writes the file."""
LOCK_HEADER = """\
# Versions the tests passed with (CPython 3.11; every pin has a wheel for Linux x86_64 and
# aarch64). Installed by dev.py with `pip install -c constraints.txt -e .[dev]`; regenerate
# with `python3 dev.py lock` (pyproject.toml's ranges resolved afresh, the tests run, then
# `pip freeze --exclude-editable`). Do not edit by hand.
"""


def _bin(env: Path) -> Path:
    return env / ("Scripts" if os.name == "nt" else "bin")


def _run(*cmd: str | os.PathLike[str]) -> None:
    print("+", " ".join(str(c) for c in cmd), flush=True)
    subprocess.run([str(c) for c in cmd], cwd=ROOT, check=True)


def _install(env: Path, *pip_args: str) -> None:
    """A venv at ``env`` (created if missing) with the project and its dev extras."""
    if not (_bin(env) / "python").exists():
        venv.EnvBuilder(with_pip=True).create(env)
    python = _bin(env) / "python"
    _run(python, "-m", "pip", "install", "--quiet", "--upgrade", "pip")
    _run(python, "-m", "pip", "install", "--quiet", *pip_args, "-e", ".[dev]")


def _install_inputs() -> str:
    """What the installed venv depends on: a change to either file means reinstall."""
    return (ROOT / "pyproject.toml").read_text() + "\0" + CONSTRAINTS.read_text()


def ensure_venv() -> None:
    """Create the venv and (re)install the project when pyproject.toml or the pins changed."""
    inputs = _install_inputs()
    if (_bin(VENV) / "python").exists() and STAMP.exists() and STAMP.read_text() == inputs:
        return
    _install(VENV, "-c", CONSTRAINTS.name)
    STAMP.write_text(inputs)


def _test(env: Path, pytest_args: list[str]) -> None:
    """ruff, then pytest on every core; each test file stays on one worker, so a module's
    fixtures (the reproduced experiments, a replayed log, a simulator run) are built once."""
    _run(_bin(env) / "ruff", "check", ".")
    _run(_bin(env) / "python", "-m", "pytest", "-n", "auto", "--dist", "loadfile", *pytest_args)


def lock(pytest_args: list[str]) -> None:
    """Rewrite constraints.txt from a fresh resolution that passed the tests."""
    with tempfile.TemporaryDirectory(prefix="papf-lock-") as tmp:
        env = Path(tmp) / "venv"
        _install(env)
        _test(env, pytest_args)
        python = _bin(env) / "python"
        frozen = subprocess.run([str(python), "-m", "pip", "freeze", "--exclude-editable"],
                                cwd=ROOT, check=True, capture_output=True, text=True).stdout
        pins = Path(tmp) / "pins.txt"
        pins.write_text(frozen)
        for arch, tags in LOCK_PLATFORMS.items():
            print(f"checking that every pin has a wheel for {arch}", flush=True)
            platforms = [arg for tag in tags for arg in ("--platform", tag)]
            _run(python, "-m", "pip", "install", "--quiet", "--dry-run", "--ignore-installed",
                 "--target", Path(tmp) / arch, *platforms, "--python-version", "3.11",
                 "--implementation", "cp", "--abi", "cp311", "--only-binary=:all:", "--no-deps",
                 "-r", pins)
    CONSTRAINTS.write_text(LOCK_HEADER + frozen)
    print(f"wrote {CONSTRAINTS.name}: {len(frozen.splitlines())} pins", flush=True)


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in JOBS:
        print(__doc__, file=sys.stderr)
        return 2
    job, extra = argv[0], argv[1:]
    try:
        if job == "lock":
            lock(extra)
            return 0
        ensure_venv()
        if job == "demo":
            _run(_bin(VENV) / "papf-companion", "demo", "--out", "out/demo", *extra)
        elif job == "test":
            _test(VENV, extra)
        else:
            for script in sorted((ROOT / "bench").glob("*.py")):
                _run(_bin(VENV) / "python", script, *extra)
    except subprocess.CalledProcessError as exc:
        return exc.returncode or 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
