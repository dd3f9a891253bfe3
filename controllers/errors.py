"""Exceptions of the controller package."""

from __future__ import annotations


class ParameterError(ValueError):
    """A controller parameter or input is invalid. The message names the field and its range."""
