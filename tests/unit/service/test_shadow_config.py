"""guidance.mode and `run --shadow`: validated, and never a shadow run that would steer."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

from papf_companion.config.errors import ConfigError
from papf_companion.service.command import shadow_problem
from papf_companion.service.config import load_service_config

BASE = """
origin: {lat_deg: 50.78, lon_deg: -1.2}
goals:
  waypoints:
    - {x_m: 0.0, y_m: 300.0}
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "service.yaml"
    path.write_text(BASE + text)
    return path


def test_mode_defaults_to_steer_and_reads_shadow(tmp_path: Path) -> None:
    assert load_service_config(write(tmp_path, "")).guidance.mode == "steer"
    cfg = load_service_config(write(tmp_path, "guidance: {mode: shadow}\n"))
    assert cfg.guidance.mode == "shadow"


@pytest.mark.parametrize(("extra", "key", "fragment"), [
    ("guidance: {mode: watch}\n", "guidance.mode", "not allowed"),
    ("guidance: {mode: shadow, engagement: takeover}\n", "guidance.engagement",
     "shadow mode never does"),
])
def test_bad_modes_name_the_key(tmp_path: Path, extra: str, key: str, fragment: str) -> None:
    with pytest.raises(ConfigError) as err:
        load_service_config(write(tmp_path, extra))
    assert err.value.key == key and fragment in str(err.value)


def cfg_of(mode: str = "steer", engagement: str = "wait") -> SimpleNamespace:
    return SimpleNamespace(guidance=SimpleNamespace(mode=mode, engagement=engagement),
                           source="s.yaml")


class Honours:
    SUPPORTS_SHADOW = True


class Ignores:
    pass


def test_shadow_starts_only_on_a_service_that_honours_it() -> None:
    assert shadow_problem(cfg_of(), False, Ignores) is None
    assert shadow_problem(cfg_of(), True, Honours) is None
    assert shadow_problem(cfg_of("shadow"), False, Honours) is None
    assert "would steer" in shadow_problem(cfg_of(), True, Ignores)
    assert "would steer" in shadow_problem(cfg_of("shadow"), False, Ignores)
    problem = shadow_problem(cfg_of(engagement="takeover"), True, Honours)
    assert "--shadow" in problem and "guidance.engagement: wait" in problem


def test_the_service_honours_shadow_mode_from_the_config() -> None:
    """The whole voyage is tests/sitl/test_loop_shadow.py; here, the wiring."""
    from papf_companion.service.app import CompanionService

    assert CompanionService.SUPPORTS_SHADOW is True
    assert shadow_problem(cfg_of("shadow"), True, CompanionService) is None


def test_guidance_mode_shadow_reaches_the_commander(tmp_path: Path) -> None:
    from papf_companion.service.app import CompanionService

    cfg = load_service_config(write(tmp_path, "guidance: {mode: shadow}\n"))
    assert CompanionService(cfg).core.shadow is True
    steer = load_service_config(write(tmp_path, ""))
    assert CompanionService(steer).core.shadow is False
