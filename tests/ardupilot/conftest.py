"""Opt-in: the loops against a real ArduRover SITL (docs/ardupilot.md).

Skipped, with the reason, when ARDUPILOT_SITL does not name an ardurover binary, or when this
process is not in a network namespace with only loopback (ArduPilot's SITL binds every
interface). A value that is set but wrong is an error naming the variable and the fix.
"""

from __future__ import annotations

import pytest
from ardupilot.environment import (
    SITL_ENV,
    ArduPilotSetup,
    SetupError,
    default_param_files,
    loopback_only,
    sitl_binary,
    speedup,
)


@pytest.fixture(scope="session")
def ardupilot() -> ArduPilotSetup:
    try:
        binary = sitl_binary()
        if binary is None:
            pytest.skip(f"{SITL_ENV} is not set to an ardurover binary (opt-in; how to build "
                        "one and run this module: docs/ardupilot.md)")
        defaults = default_param_files(binary)
        pace = speedup()
    except SetupError as exc:
        pytest.fail(str(exc), pytrace=False)
    why_not = loopback_only()
    if why_not is not None:
        pytest.skip(why_not)
    return ArduPilotSetup(binary, defaults, pace)
