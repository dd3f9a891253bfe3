"""Grasp and lift on the real plant: approach, close with a constant current, lift 15 cm.

Tolerances come from the model: the arm's translational stiffness is 1500 N/m, so a load
of W newtons sags the TCP by W / 1500 m (2.3 mm for the mug); we allow a further 1 cm of
slip in the hand and 2 cm of rise (objects pressed onto the table during the closure spring
up when the lift releases them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from sim_helpers import settle

from sim.errors import ConfigError
from sim.plant import Plant
from sim.scene import SceneConfig

G = 9.81
LIFT = 0.15  # [m], the lift segment's default height
K_TRANS = 1500.0  # [N/m], arm translational stiffness


@dataclass
class Trace:
    plant: Plant
    load: np.ndarray  # hand load during the lift, every 10 ms [N]
    grip: np.ndarray  # total grip force during the lift [N]
    current: np.ndarray  # actual motor current during the lift [A] (ground truth)


def pick(name: str, amps: float, hold: float = 0.5) -> Trace:
    """Approach, close with a constant `amps`, lift 15 cm and hold."""
    plant = Plant(SceneConfig(object_name=name))
    plant.start_segment("approach")
    settle(plant, 3.2)
    plant.set_motor_current(amps)
    settle(plant, 1.5)
    plant.start_segment("lift")
    load, grip, current = [], [], []
    for _ in range(int((2.0 + hold) / 0.01)):
        settle(plant, 0.01)
        t = plant.truth()
        load.append(t.object_load)
        grip.append(t.object_grip_force)
        current.append(float(t.motor_current[0]))  # the motor's actual current
    return Trace(plant, np.array(load), np.array(grip), np.array(current))


@pytest.mark.parametrize("name", ["mug", "glass"])
def test_rigid_object_held_through_lift(name: str) -> None:
    tr = pick(name, 1.5)
    st = tr.plant.object_status()
    weight = tr.plant.monitor.spec.mass * G
    assert st.lifted and not st.dropped and not st.damaged
    assert LIFT - weight / K_TRANS - 0.01 < st.height < LIFT + 0.02
    # the current loop holds the commanded 1.5 A against the grasp (its actual current)
    assert np.mean(tr.current) == pytest.approx(1.5, rel=0.01) and np.ptp(tr.current) < 0.1
    assert np.all(tr.grip[-50:] > weight)  # still squeezing while held
    # in the hold phase the hand carries the object's weight
    assert np.mean(tr.load[-30:]) == pytest.approx(weight, rel=0.1)


def test_tied_blocks_load_grows_as_blocks_leave_the_table() -> None:
    tr = pick("tied_blocks", 1.5)
    block = tr.plant.monitor.spec.mass * G
    assert tr.plant.object_status().lifted
    early = tr.load[40:70]  # 0.4–0.7 s into the lift: the first block hangs alone
    late = tr.load[-30:]
    assert np.mean(early) == pytest.approx(block, rel=0.25)
    assert np.mean(late) > np.mean(early) + 0.8 * block  # at least one more block carried


def test_egg_breaks_under_full_current_not_under_a_gentle_one() -> None:
    for amps, broken in ((0.25, False), (2.165, True)):
        plant = Plant(SceneConfig(object_name="egg"))
        plant.start_segment("approach")
        settle(plant, 3.2)
        plant.set_motor_current(amps)
        settle(plant, 1.5)
        st = plant.object_status()
        assert st.damaged is broken, (amps, st)
        assert (st.peak_grip_force > plant.monitor.spec.fragility) is broken


def test_paper_cup_slips_when_rice_is_added_to_a_weak_grasp() -> None:
    tr = pick("paper_cup", 0.4, hold=0.2)
    plant = tr.plant
    assert plant.object_status().lifted and not plant.object_status().damaged
    # 800 g of rice: the 0.4 A grasp holds 400 g (measured once add_object_mass kept the
    # running state; before, mj_setConst put the scene back at qpos0 and any mass "dropped" it)
    plant.add_object_mass(0.8)
    settle(plant, 1.0)
    st = plant.object_status()
    assert st.dropped and st.height < 0.05
    with pytest.raises(ConfigError, match=r"added total in \[0, 2.0\] kg"):
        plant.add_object_mass(5.0)
    with pytest.raises(ConfigError, match="added total"):
        plant.add_object_mass(float("nan"))
    assert plant.added_mass == pytest.approx(0.8)
    plant.reset()
    assert plant.added_mass == 0.0
    assert plant.model.body_mass[plant.monitor.object_bodies[0]] == pytest.approx(0.0048)
