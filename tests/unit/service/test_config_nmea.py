"""`contacts.nmea` and `contacts.own_mmsi`: read beside the MovingParams keys, checked at load."""

from __future__ import annotations

from pathlib import Path

import pytest

from papf_companion.config.errors import ConfigError
from papf_companion.service.config import load_service_config

BASE = "origin: {lat_deg: 50.78, lon_deg: -1.2}\ngoals: {source: mission}\n"


def _load(tmp_path: Path, text: str):
    path = tmp_path / "service.yaml"
    path.write_text(BASE + text)
    return load_service_config(path)


def test_nmea_source_and_own_mmsi_sit_beside_the_contact_parameters(tmp_path: Path) -> None:
    cfg = _load(tmp_path, "contacts:\n  nmea: udp:0.0.0.0:10110\n  own_mmsi: 235012345\n"
                          "  safety_margin_m: 20\n")
    assert cfg.nmea.url == "udp:0.0.0.0:10110" and cfg.nmea.own_mmsi == 235012345
    assert cfg.contacts == {"safety_margin_m": 20.0}


def test_no_nmea_by_default(tmp_path: Path) -> None:
    cfg = _load(tmp_path, "contacts: {safety_margin_m: 20}\n")
    assert cfg.nmea.url is None and cfg.nmea.own_mmsi is None


@pytest.mark.parametrize(
    ("text", "key", "fragment"),
    [
        ("contacts: {nmea: 'tcp:1.2.3.4:10110'}\n", "contacts.nmea", "accepted forms"),
        ("contacts: {nmea: 'udp:0.0.0.0:70000'}\n", "contacts.nmea", "0..65535"),
        ("contacts: {own_mmsi: 0}\n", "contacts.own_mmsi", "not an MMSI"),
        ("contacts: {own_mmsi: 1234567890}\n", "contacts.own_mmsi", "out of range"),
        ("contacts: {nmea_port: 10110}\n", "contacts.nmea_port", "unknown key"),
    ],
)
def test_bad_nmea_keys_name_the_key(tmp_path: Path, text: str, key: str, fragment: str) -> None:
    with pytest.raises(ConfigError) as err:
        _load(tmp_path, text)
    assert err.value.key == key
    assert fragment in str(err.value)
