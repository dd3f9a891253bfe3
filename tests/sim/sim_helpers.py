"""Helpers shared by the simulation tests (a unique module name: `conftest` is ambiguous
when several test folders are collected together)."""

from __future__ import annotations

from sim.plant import Plant


def settle(plant: Plant, seconds: float) -> None:
    """Advance the plant by `seconds` of simulated time."""
    plant.step(int(round(seconds / plant.dt)))
