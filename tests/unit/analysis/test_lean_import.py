"""pymap3d without dateutil's parser: the same conversions, and dateutil still importable."""

from __future__ import annotations

import subprocess
import sys

_CHECK = """
import sys
from papf_companion.analysis.lean_import import import_without
import_without("pymap3d", "dateutil.parser")
print("dateutil.parser" in sys.modules, "decimal" in sys.modules)
import pymap3d
print(repr(pymap3d.geodetic2enu(50.1, 8.2, 0.0, 50.0, 8.0, 0.0)))
import dateutil.parser
print(dateutil.parser.isoparse("2026-01-02T03:04:05").year)
"""


def test_pymap3d_loads_without_dateutils_parser_and_converts_the_same() -> None:
    done = subprocess.run([sys.executable, "-c", _CHECK], capture_output=True, text=True,
                          check=True, timeout=120)
    loaded, enu, year = done.stdout.splitlines()
    assert loaded == "False False"
    plain = subprocess.run([sys.executable, "-c", "import pymap3d; print(repr(pymap3d."
                            "geodetic2enu(50.1, 8.2, 0.0, 50.0, 8.0, 0.0)))"],
                           capture_output=True, text=True, check=True, timeout=120)
    assert enu == plain.stdout.strip()
    assert year == "2026"  # imported normally again afterwards
