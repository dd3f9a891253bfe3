"""Pure numpy/scipy controllers of the papers (no mujoco, zenoh, fastapi or viser)."""
