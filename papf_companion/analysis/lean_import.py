"""Importing a library without an optional dependency of its that `analyze` never uses.

pymap3d imports dateutil's date parser, and with it the decimal module, for `str2dt` (date
strings to datetimes): a tenth of everything `analyze` imports, for a function it never
calls. pymap3d imports it in a `try` and carries on without it, so it is imported here with
that one import failing; afterwards the dependency imports normally again for anyone else.
"""

from __future__ import annotations

import importlib
import sys


def import_without(name: str, unused: str) -> None:
    """Import module `name` (if not yet imported) while module `unused` cannot be imported."""
    if name in sys.modules or unused in sys.modules:
        return
    sys.modules[unused] = None  # type: ignore[assignment]  # import fails: ImportError
    try:
        importlib.import_module(name)
    finally:
        if sys.modules.get(unused, 0) is None:
            del sys.modules[unused]
