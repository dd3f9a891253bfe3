"""Headless, deterministic experiments on the simulated plant (001 §4, §8)."""
