"""Shared plants for the simulation tests (building one costs ~50 ms; settling costs more)."""

from __future__ import annotations

import pytest

from sim.plant import Plant
from sim.scene import SceneConfig


@pytest.fixture(scope="module")
def free_plant() -> Plant:
    """Hand on the arm at home, no object."""
    return Plant(SceneConfig(object_name=None))
