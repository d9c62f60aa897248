"""Where the ArduRover SITL binary and its motorboat defaults are, and whether it may run here.

The module runs only when ``ARDUPILOT_SITL`` names an ``ardurover`` binary built from
ArduPilot's source (docs/ardupilot.md). The defaults are ArduPilot's own parameter files,
``Tools/autotest/default_params/rover.parm`` and ``motorboat.parm``: taken from
``ARDUPILOT_DEFAULTS`` (comma-separated paths) when it is set, otherwise from the source tree
the binary was built in (``build/sitl/bin/ardurover`` -> ``../../../Tools/...``).

ArduPilot's SITL binds every interface for its serial ports, so the module refuses to start it
unless the test process sits in a network namespace whose only interface is a working
loopback (``unshare -rn`` with ``lo`` up, or ``ip netns exec``): everything it starts inherits
that namespace, so the SITL, the service and the test's own ground station all meet there and
nothing is reachable from outside.
"""

from __future__ import annotations

import os
import socket
from dataclasses import dataclass
from pathlib import Path

SITL_ENV = "ARDUPILOT_SITL"
DEFAULTS_ENV = "ARDUPILOT_DEFAULTS"
SPEEDUP_ENV = "ARDUPILOT_SPEEDUP"
DEFAULT_PARAM_FILES = ("rover.parm", "motorboat.parm")
RUN_HINT = ("unshare -rn sh -c 'ip link set lo up && ARDUPILOT_SITL=.../build/sitl/bin/ardurover "
            ".venv/bin/python -m pytest tests/ardupilot -v'")


class SetupError(ValueError):
    """ARDUPILOT_SITL or ARDUPILOT_DEFAULTS is set but wrong; the message says how to fix it."""


@dataclass(frozen=True)
class ArduPilotSetup:
    binary: Path
    defaults: tuple[Path, ...]
    speedup: float


def sitl_binary(environ: dict[str, str] | None = None) -> Path | None:
    """The binary ARDUPILOT_SITL names, None when it is unset; SetupError when it is no
    ardurover executable."""
    env = os.environ if environ is None else environ
    value = env.get(SITL_ENV, "").strip()
    if not value:
        return None
    path = Path(value).expanduser()
    if path.name != "ardurover":
        raise SetupError(f"{SITL_ENV}={value}: must name an `ardurover` binary "
                         "(ArduPilot's build/sitl/bin/ardurover)")
    if not path.is_file() or not os.access(path, os.X_OK):
        raise SetupError(f"{SITL_ENV}={value}: no executable file there; build it with "
                         "`./waf configure --board sitl && ./waf rover` (docs/ardupilot.md)")
    return path.resolve()


def default_param_files(binary: Path, environ: dict[str, str] | None = None
                        ) -> tuple[Path, ...]:
    """rover.parm and motorboat.parm: from ARDUPILOT_DEFAULTS, else beside the source tree."""
    env = os.environ if environ is None else environ
    value = env.get(DEFAULTS_ENV, "").strip()
    if value:
        files = tuple(Path(p.strip()).expanduser() for p in value.split(",") if p.strip())
        where = f"{DEFAULTS_ENV}={value}"
    else:
        tree = binary.parents[3] / "Tools" / "autotest" / "default_params"
        files = tuple(tree / name for name in DEFAULT_PARAM_FILES)
        where = f"the source tree of {binary} ({tree})"
    missing = [str(f) for f in files if not f.is_file()]
    if missing or not files:
        raise SetupError(f"motorboat defaults not found in {where}: {', '.join(missing)}; set "
                         f"{DEFAULTS_ENV} to the comma-separated paths of ArduPilot's "
                         "Tools/autotest/default_params/rover.parm and motorboat.parm")
    return tuple(f.resolve() for f in files)


def speedup(environ: dict[str, str] | None = None) -> float:
    env = os.environ if environ is None else environ
    value = env.get(SPEEDUP_ENV, "2").strip()
    try:
        s = float(value)
    except ValueError:
        s = float("nan")
    if not 1.0 <= s <= 20.0:
        raise SetupError(f"{SPEEDUP_ENV}={value}: must be a number in [1, 20] (default 2)")
    return s


def loopback_only() -> str | None:
    """None when this process's network namespace has only a working loopback, else why not."""
    names = sorted(name for _, name in socket.if_nameindex())
    if names != ["lo"]:
        return (f"network interfaces {', '.join(names)} besides lo: ArduPilot's SITL binds "
                f"every interface, so run this module in a namespace with only loopback, e.g. "
                f"{RUN_HINT}")
    try:
        with socket.socket() as server:
            server.bind(("127.0.0.1", 0))
            server.listen(1)
            socket.create_connection(server.getsockname(), timeout=2.0).close()
    except OSError as exc:
        return (f"loopback does not work in this namespace ({exc}): bring it up first "
                f"(`ip link set lo up`), e.g. {RUN_HINT}")
    return None
