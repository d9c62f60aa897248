"""The service config: the shipped file loads; every bad file names the key, line and fix."""

from __future__ import annotations

from pathlib import Path

import pytest

from papf_companion.cli import main
from papf_companion.config.errors import ConfigError
from papf_companion.service.config import (
    GuidanceConfig,
    chart_obstacles,
    load_service_config,
)

ROOT = Path(__file__).resolve().parents[3]
SERVICE_YAML = ROOT / "config" / "service.yaml"


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "service.yaml"
    path.write_text(text)
    return path


BASE = """
origin: {lat_deg: 50.78, lon_deg: -1.2}
goals:
  waypoints:
    - {x_m: 0.0, y_m: 300.0}
"""


def test_the_shipped_config_loads_with_its_chart() -> None:
    cfg = load_service_config(SERVICE_YAML)
    assert cfg.connection.url == "tcp:127.0.0.1:5760"
    assert cfg.connection.source_component == 191
    assert cfg.guidance.rate_hz == 5.0 and cfg.planner.dt_s == pytest.approx(0.2)
    assert cfg.chart.names == ("round_island", "crescent_reef")
    assert cfg.origin == (50.78, -1.2)  # from the chart file's home
    grown = chart_obstacles(cfg)
    assert grown.polygons[0].area > cfg.chart.polygons[0].area  # grown by margin_m


def test_the_arm_retry_keys_load_from_the_shipped_file_and_the_defaults() -> None:
    shipped = load_service_config(SERVICE_YAML).guidance
    assert (shipped.arm_attempts, shipped.arm_retry_s, shipped.arm_retry_max_s) == (5, 2.0, 30.0)
    defaults = GuidanceConfig()
    assert (defaults.arm_attempts, defaults.arm_retry_s, defaults.arm_retry_max_s) == \
        (shipped.arm_attempts, shipped.arm_retry_s, shipped.arm_retry_max_s)


def test_the_arm_retry_keys_are_read(tmp_path: Path) -> None:
    path = write(tmp_path, BASE + "guidance: {engagement: takeover, arm_attempts: 8, "
                                  "arm_retry_s: 1.5, arm_retry_max_s: 12}\n")
    g = load_service_config(path).guidance
    assert (g.arm_attempts, g.arm_retry_s, g.arm_retry_max_s) == (8, 1.5, 12.0)


def test_connect_overrides_the_url_and_is_checked() -> None:
    cfg = load_service_config(SERVICE_YAML, url="udpin:127.0.0.1:14550")
    assert cfg.connection.url == "udpin:127.0.0.1:14550"
    with pytest.raises(ConfigError, match="--connect"):
        load_service_config(SERVICE_YAML, url="bogus:1:2:3")


@pytest.mark.parametrize(
    ("extra", "key", "fragment"),
    [
        ("guidance: {rate_hz: 0.1}\n", "guidance.rate_hz", "out of range"),
        ("guidance: {engagement: grab}\n", "guidance.engagement", "not allowed"),
        ("guidance: {command: thrust}\n", "guidance.command", "not allowed"),
        ("connection: {url: 'serial'}\n", "connection.url", "serial"),
        ("clock: {time_scale: -2}\n", "clock.time_scale", "out of range"),
        ("telemetry: {position_hz: 5}\n", "telemetry.position_hz", "unknown key"),
        ("contacts: {safety_margin_m: -1.0}\n", "contacts", "safety_margin_m"),
        ("contacts: {safety_radius_m: 10}\n", "contacts.safety_radius_m", "unknown key"),
        ("filter: {gate_chi2: -3}\n", "filter", "gate_chi2"),
        ("planner: {k_rep: -1}\n", "planner.k_rep", "out of range"),
        ("colour: blue\n", "colour", "unknown key"),
        ("guidance: {arm_attempts: 0}\n", "guidance.arm_attempts", "out of range"),
        ("guidance: {arm_retry_s: 0.1}\n", "guidance.arm_retry_s", "out of range"),
        ("guidance: {arm_retry_s: 10, arm_retry_max_s: 5}\n", "guidance.arm_retry_max_s",
         "shorter than arm_retry_s"),
        ("guidance: {last_goal_keep_clear_max_s: -5}\n", "guidance.last_goal_keep_clear_max_s",
         "allowed range [0, 3600]"),
        ("guidance: {last_goal_keep_clear_max_s: 7200}\n",
         "guidance.last_goal_keep_clear_max_s", "out of range"),
        ("guidance: {last_goal_keep_clear_max_s: soon}\n",
         "guidance.last_goal_keep_clear_max_s", "must be a number"),
    ],
)
def test_bad_values_name_the_key(tmp_path: Path, extra: str, key: str, fragment: str) -> None:
    path = write(tmp_path, BASE + extra)
    with pytest.raises(ConfigError) as err:
        load_service_config(path)
    assert err.value.key == key
    assert fragment in str(err.value)
    assert err.value.line is not None


def test_a_goal_inside_an_obstacle_is_refused(tmp_path: Path) -> None:
    path = write(tmp_path, BASE + """
chart:
  margin_m: 3.0
  obstacles:
    - {name: rock, circle: {x_m: 0.0, y_m: 301.0, radius_m: 4.0}}
""")
    with pytest.raises(ConfigError) as err:
        load_service_config(path)
    assert err.value.key == "goals.waypoints[0]"
    assert "rock" in str(err.value) and "open water" in str(err.value)


def test_local_waypoints_need_an_origin(tmp_path: Path) -> None:
    path = write(tmp_path, "goals:\n  waypoints:\n    - {x_m: 0.0, y_m: 10.0}\n")
    with pytest.raises(ConfigError, match="origin"):
        load_service_config(path)


def test_mission_goals_take_no_waypoints(tmp_path: Path) -> None:
    cfg = load_service_config(write(tmp_path, "goals: {source: mission}\n"))
    assert cfg.goals.source == "mission" and cfg.goals.waypoints == ()
    path = write(tmp_path, "goals:\n  source: mission\n  waypoints: [{lat_deg: 1, lon_deg: 2}]\n")
    with pytest.raises(ConfigError, match="source: mission"):
        load_service_config(path)


def test_broken_yaml_gives_the_line(tmp_path: Path) -> None:
    path = write(tmp_path, "guidance:\n  rate_hz: 5\n   bad: [\n")
    with pytest.raises(ConfigError) as err:
        load_service_config(path)
    assert err.value.line is not None


def test_check_config_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-config", str(SERVICE_YAML)]) == 0
    assert "ok" in capsys.readouterr().out
    bad = write(tmp_path, BASE + "guidance: {on_exit: maybe}\n")
    assert main(["check-config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "guidance.on_exit" in err and "use one of hold, none" in err
    assert main(["check-config", str(tmp_path / "missing.yaml")]) == 2


def test_clock_and_keepup_keys_parse(tmp_path: Path) -> None:
    cfg = load_service_config(write(tmp_path, BASE))
    assert cfg.clock.lockstep is False
    assert cfg.keepup.max_target_interval_s > 1.0 / cfg.guidance.rate_hz
    path = write(tmp_path, BASE + """
clock: {time_scale: 1.0, lockstep: true, silence_grace_s: 3.5}
keepup: {max_telemetry_age_s: 0.3, max_target_interval_s: 0.9, failsafe_gap_fraction: 0.4}
""")
    cfg = load_service_config(path)
    assert cfg.clock.lockstep is True and cfg.clock.silence_grace_s == 3.5
    assert cfg.keepup.max_telemetry_age_s == 0.3
    assert cfg.keepup.max_target_interval_s == 0.9
    assert cfg.keepup.failsafe_gap_fraction == 0.4


@pytest.mark.parametrize(
    ("extra", "key", "fragment"),
    [
        ("clock: {lockstep: 1}\n", "clock.lockstep", "true or false"),
        ("clock: {lockstep: 'yes'}\n", "clock.lockstep", "true or false"),
        ("clock: {silence_grace_s: 0}\n", "clock.silence_grace_s", "out of range"),
        ("clock: {silence_grace_s: 1000}\n", "clock.silence_grace_s", "out of range"),
        ("clock: {lock_step: true}\n", "clock.lock_step", "unknown key"),
        ("keepup: {max_telemetry_age_s: -1}\n", "keepup.max_telemetry_age_s", "out of range"),
        ("keepup: {max_target_interval_s: 0}\n", "keepup.max_target_interval_s",
         "out of range"),
        ("keepup: {failsafe_gap_fraction: 1.5}\n", "keepup.failsafe_gap_fraction",
         "out of range"),
        ("keepup: {failsafe_gap_fraction: 0}\n", "keepup.failsafe_gap_fraction",
         "out of range"),
        ("keepup: {max_gap_s: 1}\n", "keepup.max_gap_s", "unknown key"),
        ("keepup: 3\n", "keepup", "mapping"),
    ],
)
def test_bad_clock_and_keepup_values_name_the_key(tmp_path: Path, extra: str, key: str,
                                                  fragment: str) -> None:
    with pytest.raises(ConfigError) as err:
        load_service_config(write(tmp_path, BASE + extra))
    assert err.value.key == key
    assert fragment in str(err.value)
    assert err.value.line is not None


@pytest.mark.parametrize("interval_s", [0.2, 0.1])
def test_a_target_interval_limit_not_above_the_guidance_period_is_refused(
        tmp_path: Path, interval_s: float) -> None:
    path = write(tmp_path, BASE + f"guidance: {{rate_hz: 5}}\n"
                                  f"keepup: {{max_target_interval_s: {interval_s}}}\n")
    with pytest.raises(ConfigError) as err:
        load_service_config(path)
    assert err.value.key == "keepup.max_target_interval_s"
    assert "period" in str(err.value)
    assert err.value.line is not None
    ok = write(tmp_path, BASE + "guidance: {rate_hz: 5}\nkeepup: {max_target_interval_s: 0.25}\n")
    assert load_service_config(ok).keepup.max_target_interval_s == 0.25


def test_the_lowest_allowed_guidance_rate_loads_with_the_keepup_defaults(
        tmp_path: Path) -> None:
    """guidance.rate_hz may be 1 (its documented range is 1..20); a file that sets nothing
    under keepup must still load, since the user wrote no keepup value to fix."""
    cfg = load_service_config(write(tmp_path, BASE + "guidance: {rate_hz: 1}\n"))
    assert cfg.keepup.max_target_interval_s > 1.0 / cfg.guidance.rate_hz


def test_log_rotation_and_plan_rate_are_configurable(tmp_path: Path) -> None:
    cfg = load_service_config(write(tmp_path, BASE + "logs: {plan_every_s: 1.0, max_mb: 8, "
                                               "keep: 3}\n"))
    assert (cfg.logs.plan_every_s, cfg.logs.max_bytes, cfg.logs.keep) == (1.0, 8 << 20, 3)
    with pytest.raises(ConfigError, match=r"logs\.keep"):
        load_service_config(write(tmp_path, BASE + "logs: {keep: -1}\n"))


def test_signing_key_file_is_read_and_checked(tmp_path: Path) -> None:
    import os

    from papf_companion.mavlink.signing import passphrase_key

    key = tmp_path / "signing.key"
    key.write_text("sea-trial-7\n")
    os.chmod(key, 0o600)
    text = BASE + "connection: {signing_key_file: signing.key, require_signed: true}\n"
    cfg = load_service_config(write(tmp_path, text))
    assert cfg.connection.signing is not None
    assert cfg.connection.signing.key == passphrase_key("sea-trial-7")
    assert cfg.connection.signing.require_signed and cfg.connection.signing.initial_timestamp > 0
    os.chmod(key, 0o644)
    with pytest.raises(ConfigError, match="chmod 600"):
        load_service_config(write(tmp_path, text))
    with pytest.raises(ConfigError, match="signing_key_file"):
        load_service_config(write(tmp_path, BASE + "connection: {require_signed: true}\n"))


def test_the_autopilot_pick_can_be_overridden(tmp_path: Path) -> None:
    cfg = load_service_config(write(tmp_path, BASE))
    assert cfg.connection.autopilot_component == 1 and cfg.connection.autopilot_ids
    cfg = load_service_config(write(tmp_path, BASE + "connection: {autopilot_component: 0, "
                                               "autopilot_any_firmware: true}\n"))
    assert cfg.connection.autopilot_component is None and cfg.connection.autopilot_ids is None
