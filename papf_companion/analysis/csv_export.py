"""Chosen message types as one CSV, in the layout of pymavlink's `mavlogdump.py --format csv`.

A `timestamp` column (tlog seconds, 8 decimals) then `TYPE.field` columns for every field of
every chosen type, one row per message in log order with only its own type's columns filled.
Unlike mavlogdump the file is written with the csv module, so array values (written as Python
lists, e.g. a quaternion) are quoted and the columns stay aligned.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from papf_companion.analysis.errors import LogError
from papf_companion.analysis.tlog import TlogScan, message_id


def parse_types(text: str) -> list[str]:
    """'gps_raw_int, ATTITUDE' -> ['GPS_RAW_INT', 'ATTITUDE']; LogError naming an unknown type."""
    names = [t.strip().upper() for t in text.split(",") if t.strip()]
    if not names:
        raise LogError("--csv: no message types given "
                       "(write e.g. --csv GLOBAL_POSITION_INT,VFR_HUD)")
    unknown = [n for n in names if message_id(n) is None]
    if unknown:
        raise LogError(f"--csv: unknown message type {unknown[0]!r} (use ardupilotmega names such "
                       f"as GLOBAL_POSITION_INT, ATTITUDE, VFR_HUD)")
    return list(dict.fromkeys(names))


def fields_of(type_name: str) -> list[str]:
    """The message's fields in definition order (mavlogdump's column order)."""
    mid = message_id(type_name)
    assert mid is not None
    return list(mavlink.mavlink_map[mid].fieldnames)


def write_csv(scan: TlogScan, types: Sequence[str], path: str | Path) -> int:
    """Write the CSV; returns the number of rows."""
    columns = ["timestamp"]
    offsets: dict[str, int] = {}
    for name in types:
        offsets[name] = len(columns)
        columns += [f"{name}.{f}" for f in fields_of(name)]
    msgs = sorted((m for name in types for m in scan.of(name)), key=lambda m: m._index)
    with Path(path).open("w", newline="", encoding="utf-8") as fh:
        out = csv.writer(fh)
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
