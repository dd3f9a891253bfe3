"""The IH2's closing order (``ActuationGroupSpec.close_delay`` on the four F/E motors): declared
in the spec, refused out of range naming the motor, carried to the controllers by
``sim.adapters.actuator_limits``, and honoured by the real ``position`` controller on the real
plant (free hand, no object): the thumb A/A closes at once, the F/E motors FE_CLOSE_DELAY later,
and all open together."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from controllers.interfaces import Intent
from controllers.position import PositionController
from sim.adapters import actuator_limits
from sim.control_loop import control_step
from sim.errors import ConfigError
from sim.hand_spec import CLOSE_DELAY_MAX
from sim.hands import get_hand
from sim.hands.ih2 import FE_CLOSE_DELAY
from sim.plant import Plant
from sim.scene import SceneConfig

#: Motion [rad] at a motor's output that counts as "started closing" (above the encoder's
#: 2 pi / 256 rad step and the PD's settling at rest).
MOVED = 0.05


def test_the_ih2_declares_its_fe_motors_after_the_thumb_aa() -> None:
    spec = get_hand("ih2").spec
    delays = {g.name: g.close_delay for g in spec.actuation}
    assert FE_CLOSE_DELAY > 0.0
    assert delays == {
        "thumb_fe": FE_CLOSE_DELAY,
        "index_fe": FE_CLOSE_DELAY,
        "middle_fe": FE_CLOSE_DELAY,
        "ring_little_fe": FE_CLOSE_DELAY,
        "thumb_aa": 0.0,
    }
    for other in ("softhand", "kit_soft"):  # today's behaviour: all at once
        assert all(g.close_delay == 0.0 for g in get_hand(other).spec.actuation)


@pytest.mark.parametrize("bad", [-0.1, CLOSE_DELAY_MAX + 0.1, float("nan"), float("inf")])
def test_a_closing_delay_out_of_range_is_refused_naming_the_motor(bad: float) -> None:
    spec = get_hand("ih2").spec
    groups = (*spec.actuation[:-1], replace(spec.actuation[-1], close_delay=bad))
    with pytest.raises(ConfigError, match=rf"thumb_aa: close_delay .*\[0, {CLOSE_DELAY_MAX:g}\] s"):
        replace(spec, actuation=groups).validate()


def test_the_position_controller_closes_the_fe_motors_later_on_the_plant() -> None:
    plant = Plant(SceneConfig(object_name=None, hand=get_hand("ih2").spec, seed=0))
    limits = actuator_limits(plant)
    assert limits.close_delay is not None
    np.testing.assert_array_equal(limits.close_delay, [FE_CLOSE_DELAY] * 4 + [0.0])
    dt = plant.substeps * plant.dt
    ctl = PositionController(limits, dt=dt)
    ctl.reset(control_step(plant, ctl).frame)
    q0 = np.array(plant.read_sensors().motor_angle)
    close, opening = Intent("close", "power", t=plant.time), None
    t_close = plant.time
    first: dict[int, float] = {}
    rows = []
    for k in range(int(1.6 / dt)):
        if k == int(1.0 / dt):
            opening = Intent("open", t=plant.time)
        r = control_step(plant, ctl, intent=opening or close)
        plant.step(plant.substeps)
        q = np.asarray(r.frame.motor_angle) - q0
        rows.append(q)
        for i in np.flatnonzero(q > MOVED):
            first.setdefault(int(i), plant.time - t_close)
    # the thumb A/A starts within the first 0.1 s; every F/E motor not before its delay
    assert first[4] < 0.1, first
    assert all(FE_CLOSE_DELAY <= first[i] < FE_CLOSE_DELAY + 0.15 for i in range(4)), first
    a = np.array(rows)
    k_open = int(1.0 / dt)
    assert all(a[k_open - 1, i] > 0.5 for i in range(5))  # closed by then
    # opening: the delayed references fall with the A/A's at once (they open without a delay)
    refs = ctl.telemetry()["motor_ref"]
    assert isinstance(refs, list)
    for i in range(5):
        assert refs[i] == pytest.approx(limits.angle_range[i][0], abs=1e-9)
        assert a[-1, i] < a[k_open - 1, i] - 0.3
