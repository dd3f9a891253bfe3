"""The one closed-loop step (sim/control_loop.py) on the real plant: per-motor clipping to
each motor's own limit, faults never applied, and the same numbers as the loop it replaced."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from controllers.interfaces import ActuatorCommand, ControlFrame
from controllers.position import PositionController, PositionParams
from controllers.teleimpedance import TeleimpedanceController
from sim.adapters import actuator_limits, control_frame
from sim.control_loop import apply_currents, control_step
from sim.hands import get_hand
from sim.plant import Plant
from sim.scene import SceneConfig


@pytest.fixture(scope="module")
def ih2() -> Plant:
    return Plant(SceneConfig(object_name=None, hand=get_hand("ih2").spec))


class _Faulty:
    """A broken third-party controller: NaN on motor 1 (stands for a bug, not for one of
    our components)."""

    name = "faulty"

    def reset(self, frame: ControlFrame) -> None:
        pass

    def tick(self, frame: ControlFrame) -> ActuatorCommand:
        return ActuatorCommand(np.array([0.3, np.nan, -0.3, 0.0, 0.0]))

    def telemetry(self) -> dict[str, float]:
        return {}


def test_each_motor_is_clipped_to_its_own_limit(ih2: Plant) -> None:
    ih2.reset()
    lim = actuator_limits(ih2)
    # a controller that believes in 10x the current: the plant side must still clip
    loose = dataclasses.replace(lim, current_limit=10.0 * lim.current_limit)
    ctl = PositionController(loose, PositionParams(stiffness=20.0))
    ctl.reset(control_frame(ih2, ih2.read_sensors()))
    for m in range(lim.n_motors):
        ctl.set_reference(float(lim.angle_range[m, 1]), m)
    res = control_step(ih2, ctl)
    assert np.all(np.abs(res.command) > lim.current_limit)  # asks for more than allowed
    np.testing.assert_allclose(res.applied, lim.current_limit)
    np.testing.assert_allclose(ih2.data.ctrl[[mo.act for mo in ih2.motors]], lim.current_limit)
    assert res.fault is None


def test_a_non_finite_command_sends_zero_on_that_motor_and_reports(ih2: Plant) -> None:
    ih2.reset()
    res = control_step(ih2, _Faulty())
    assert res.fault == "non-finite current command"
    np.testing.assert_allclose(res.applied, [0.3, 0.0, -0.3, 0.0, 0.0])


def test_a_wrong_motor_count_sends_zero_everywhere(ih2: Plant) -> None:
    applied, fault = apply_currents(ih2, np.array([1.0, 1.0]))
    assert fault == "controller returned 2 currents for 5 motors"
    np.testing.assert_array_equal(applied, np.zeros(5))


def test_step_equals_the_hand_written_loop_on_the_softhand() -> None:
    """The loop the experiments used to write themselves (read, frame, tick, apply) and
    control_step give bit-identical trajectories."""
    out = []
    for use_step in (False, True):
        plant = Plant(SceneConfig(object_name=None, seed=5))
        ctl = TeleimpedanceController(actuator_limits(plant))
        ctl.reset(control_frame(plant, plant.read_sensors()))
        ctl.set_mode("stiff")
        for k in range(300):
            ctl.set_reference(1.0 + 0.5 * np.sin(k * 0.01))
            if use_step:
                control_step(plant, ctl, {"fds": 0.0, "edc": 0.0})
            else:
                cmd = ctl.tick(control_frame(plant, plant.read_sensors(), {"fds": 0, "edc": 0}))
                plant.set_motor_current(float(cmd.motor_current[0]))
            plant.step(plant.substeps)
        out.append(plant.data.qpos.copy())
    np.testing.assert_array_equal(out[0], out[1])
