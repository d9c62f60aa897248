"""Chosen message types as one CSV, in the layout of pymavlink's `mavlogdump.py --format csv`.

A `timestamp` column (tlog seconds, 8 decimals) then `TYPE.field` columns for every field of
every chosen type, one row per message in log order with only its own type's columns filled,
lines ended by "\\n" as mavlogdump prints them. Types are given as mavlogdump's `--types` are:
comma-separated, with shell wildcards (`NAV_*`, `GPS*`). Unlike mavlogdump the file is
written with the csv module, so array values (written as Python lists, e.g. a quaternion) are
quoted and the columns stay aligned.
"""

from __future__ import annotations

import csv
import fnmatch
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis.errors import LogError
from papf_companion.analysis.tlog_frames import message_id
from papf_companion.analysis.tlog_scan import TlogScan

_ALL_TYPES = sorted(str(cls.msgname) for cls in mavlink.mavlink_map.values())
WILDCARDS = frozenset("*?[")


@dataclass(frozen=True)
class CsvTypes:
    """The types to write: every one to decode, and those named outright."""

    names: tuple[str, ...]
    """In column order: as given, a wildcard's matches in alphabetical order."""
    named: frozenset[str]
    """Named without a wildcard: they get columns even when the log has none of them (as
    mavlogdump's); a wildcard's matches only when the log has some."""


def parse_types(text: str) -> CsvTypes:
    """'gps_raw_int, NAV_*' -> the dialect's names; LogError naming what matches no type."""
    given = [t.strip().upper() for t in text.split(",") if t.strip()]
    if not given:
        raise LogError("--csv: no message types given "
                       "(write e.g. --csv GLOBAL_POSITION_INT,VFR_HUD or --csv 'NAV_*')")
    names: list[str] = []
    named: set[str] = set()
    for item in given:
        if WILDCARDS & set(item):
            matches = fnmatch.filter(_ALL_TYPES, item)
            if not matches:
                raise LogError(f"--csv: {item!r} matches no message type (use ardupilotmega "
                               "names such as GLOBAL_POSITION_INT, or patterns such as GPS*)")
            names += matches
        elif message_id(item) is None:
            raise LogError(f"--csv: unknown message type {item!r} (use ardupilotmega names such "
                           f"as GLOBAL_POSITION_INT, ATTITUDE, VFR_HUD)")
        else:
            names.append(item)
            named.add(item)
    return CsvTypes(tuple(dict.fromkeys(names)), frozenset(named))


def fields_of(type_name: str) -> list[str]:
    """The message's fields in definition order (mavlogdump's column order)."""
    mid = message_id(type_name)
    assert mid is not None
    return list(mavlink.mavlink_map[mid].fieldnames)


def write_csv(scan: TlogScan, types: CsvTypes | Sequence[str], path: str | Path) -> int:
    """Write the CSV; returns the number of rows."""
    if not isinstance(types, CsvTypes):
        types = CsvTypes(tuple(types), frozenset(types))
    chosen = [name for name in types.names if name in types.named or scan.of(name)]
    columns = ["timestamp"]
    offsets: dict[str, int] = {}
    for name in chosen:
        offsets[name] = len(columns)
        columns += [f"{name}.{f}" for f in fields_of(name)]
    msgs = sorted((m for name in chosen for m in scan.of(name)), key=lambda m: m._index)
    with Path(path).open("w", newline="", encoding="utf-8") as fh:
        out = csv.writer(fh, lineterminator="\n")
        out.writerow(columns)
        for m in msgs:
            row = [""] * len(columns)
            ts = m._timestamp
            row[0] = f"{ts:.8f}" if ts is not None else ""
            start = offsets[m.get_type()]
            data = m.to_dict()
            for i, f in enumerate(fields_of(m.get_type())):
                row[start + i] = str(data.get(f, ""))
            out.writerow(row)
    return len(msgs)
