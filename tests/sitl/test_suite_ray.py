"""The same suite on a local Ray (2 workers) and on the process pool gives the same rows."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
import ray  # in the `cluster` and `dev` extras

from papf_companion.cli import main

pytestmark = pytest.mark.sitl

IMAZU = Path(__file__).resolve().parents[2] / "config" / "suites" / "imazu.yaml"
WALL_COLUMNS = ("wall_s",)


def table(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8") as fh:
        return [{k: v for k, v in r.items() if k not in WALL_COLUMNS}
                for r in csv.DictReader(fh)]


def test_ray_local_matches_the_process_pool_row_for_row(tmp_path: Path):
    args = ["suite", "run", str(IMAZU), "--only", "imazu-01,imazu-04", "--workers", "2",
            "--plots", "0"]
    rc_pool = main([*args, "--out", str(tmp_path / "pool")])
    rc_ray = main([*args, "--ray", "auto", "--out", str(tmp_path / "ray")])
    assert rc_pool == rc_ray
    pool, on_ray = table(tmp_path / "pool" / "results.csv"), table(tmp_path / "ray" /
                                                                    "results.csv")
    assert [r["run"] for r in pool] == ["imazu-01", "imazu-04"]
    assert all(r["status"] != "error" for r in pool), pool
    assert on_ray == pool
    assert table(tmp_path / "ray" / "encounters.csv") == \
        table(tmp_path / "pool" / "encounters.csv")
    assert (tmp_path / "ray" / "runs" / "imazu-04" / "truth.jsonl").read_bytes() == \
        (tmp_path / "pool" / "runs" / "imazu-04" / "truth.jsonl").read_bytes()
    assert not ray.is_initialized()
