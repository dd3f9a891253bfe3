"""Exceptions of the simulation package."""

from __future__ import annotations


class ConfigError(ValueError):
    """A configuration value is invalid. The message names the field and what is allowed."""
