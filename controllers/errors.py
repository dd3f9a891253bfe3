"""Exceptions of the controller package."""

from __future__ import annotations

import math


class ParameterError(ValueError):
    """A controller parameter or input is invalid. The message names the field and its range."""


def check_range(name: str, value: float, lo: float, hi: float, unit: str = "") -> None:
    """Raise ParameterError unless `value` is a finite real number in [lo, hi].

    The message names the field, the allowed range and its unit: ``"k_stiff must be finite and
    in [5.0, 50.0] Nm/rad, got 60.0"``.
    """
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not (ok and lo <= value <= hi):
        u = f" {unit}" if unit else ""
        raise ParameterError(f"{name} must be finite and in [{lo}, {hi}]{u}, got {value!r}")
