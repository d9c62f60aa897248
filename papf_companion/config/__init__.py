"""YAML configuration: validated once, at load, into frozen dataclasses."""

from papf_companion.config.errors import ConfigError

__all__ = ["ConfigError"]
