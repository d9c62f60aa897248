"""The BlueOS extension: the LABELs BlueOS reads parse, and the entry point refuses a bad
config with exit 2. (The image itself is not built here: that needs a Docker daemon.)"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
DOCKERFILE = ROOT / "deploy" / "blueos" / "Dockerfile"
ENTRYPOINT = ROOT / "deploy" / "blueos" / "entrypoint.sh"


def _labels() -> dict[str, str]:
    text = DOCKERFILE.read_text().replace("\\\n", "")
    out = {}
    for m in re.finditer(r"^LABEL (\w+)=(?:'(.*)'|\"(.*)\")\s*$", text, re.M):
        out[m.group(1)] = m.group(2) if m.group(2) is not None else m.group(3)
    return out


def test_the_labels_blueos_reads_are_there_and_their_json_parses():
    labels = _labels()
    for key in ("version", "permissions", "authors", "company", "type", "tags", "readme",
                "links", "requirements", "docs"):
        assert key in labels, key
    permissions = json.loads(labels["permissions"])
    host = permissions["HostConfig"]
    assert host["NetworkMode"] == "host"  # mavlink-router's TCP server on the host's loopback
    assert any(b.endswith(":/config") for b in host["Binds"])
    assert isinstance(json.loads(labels["authors"]), list)
    assert isinstance(json.loads(labels["tags"]), list)
    json.loads(labels["company"])
    json.loads(labels["links"])
    assert labels["type"] in ("tool", "device-integration", "example", "theme", "other")
    assert re.fullmatch(r"core >= \d+\.\d+", labels["requirements"])
    assert "tcp:127.0.0.1:5777" in DOCKERFILE.read_text()


def test_the_entry_point_exits_2_on_a_bad_config(tmp_path: Path):
    config = tmp_path / "boat.yaml"
    config.write_text("guidance: {engagement: grab}\n")
    env = dict(os.environ, PAPF_CONFIG=str(config), PAPF_LOG_DIR=str(tmp_path / "logs"),
               MAVLINK_URL="tcp:127.0.0.1:5777",
               PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}")
    proc = subprocess.run(["sh", str(ENTRYPOINT)], env=env, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert "guidance.engagement" in proc.stderr
