"""The IH2's sensors as 002 reads them: sliders in 0...255 counts, the FSR chain (bridge,
amplifier, static calibration) against the plant's FSR reading, and the controller's copy of
the IH2 kinematics against the MuJoCo model."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from controllers import ih2_force_slip as fs
from sim.hands import get_hand
from sim.hands.ih2 import (
    FSR_GAIN,
    R_MCP,
    R_PIP,
    SLIDER_COUNTS,
    SLIDER_RADIUS,
    fsr_force,
    fsr_voltage,
    slider_counts,
)
from sim.plant import Plant
from sim.scene import SceneConfig
from sim.sensors import fsr_model


def test_slider_counts_span_0_open_to_255_closed() -> None:
    travel = get_hand("ih2").motors[1].angle_range[1]
    assert slider_counts(0.0, travel) == 0
    assert slider_counts(travel, travel) == SLIDER_COUNTS == 255
    assert slider_counts(travel / 2, travel) in (127, 128)
    assert slider_counts(-0.1, travel) == 0 and slider_counts(2 * travel, travel) == 255


@pytest.mark.parametrize("force", [0.25, 0.45, 0.7, 1.05, 3.33, 10.05, 19.75])
def test_fsr_calibration_inverts_the_chain_to_the_plant_reading(force: float) -> None:
    v = fsr_voltage(force)
    assert -FSR_GAIN * 2.5 < v < FSR_GAIN * 2.5  # inside the amplifier's swing
    f = fsr_force(v)
    assert f == pytest.approx(force, rel=1e-9)
    # calibrated force through the plant's 0-20 N, 0.2 N device model = its direct reading
    assert fsr_model(f, 20.0, 0.2, 0.2) == pytest.approx(fsr_model(force, 20.0, 0.2, 0.2))


def test_fsr_unloaded_reads_zero_and_voltage_rises_with_force() -> None:
    assert fsr_force(fsr_voltage(0.0)) == 0.0
    vs = [fsr_voltage(f) for f in np.linspace(0.05, 20.0, 50)]
    assert np.all(np.diff(vs) > 0.0)
    # a wrong amplifier gain in the calibration scales the error (why 002 calibrates it)
    assert fsr_force(fsr_voltage(5.0), gain=1.1 * FSR_GAIN) != pytest.approx(5.0, rel=0.05)


def test_controller_geometry_mirrors_the_hand_module() -> None:
    assert (fs.R_MCP, fs.R_PIP, fs.R_SLIDER) == (R_MCP, R_PIP, SLIDER_RADIUS)
    h = get_hand("ih2")
    assert h.motor_names == fs.MOTORS
    tm = next(j for j in h.spec.joints if j.name == "thumb_tm")
    assert fs.TM_MAX == pytest.approx(tm.range[1], abs=1e-6)
    assert fs.THUMB.stiffness[0] == pytest.approx(tm.stiffness)
    joints = {j.name: j for j in h.spec.joints}
    names = ("index_mcp", "index_pip")
    for name, k, qm in zip(names, fs.INDEX.stiffness, fs.INDEX.q_max, strict=True):
        assert k == pytest.approx(joints[name].stiffness) and qm == joints[name].range[1]


@pytest.mark.parametrize("q", [(0.0, 0.0, 0.0, 0.0, 0.0), (1.2, 0.4, 0.7, 0.9, 1.1)])
def test_controller_kinematics_match_the_model(q: tuple[float, ...]) -> None:
    """Pad positions [m] and normals of the controller's chains vs the MuJoCo sites."""
    plant = Plant(SceneConfig(object_name=None, hand=get_hand("ih2").spec))
    m, d = plant.model, plant.data
    names = ("thumb_tm", "thumb_mcp", "thumb_ip", "index_mcp", "index_pip")
    for n, v in zip(names, q, strict=True):
        d.qpos[m.jnt_qposadr[m.joint(n).id]] = v
    mujoco.mj_kinematics(m, d)
    hb = m.body("hand_base").id
    R, p = d.xmat[hb].reshape(3, 3), d.xpos[hb]
    for finger, chain, qq in (("thumb", fs.THUMB, q[:3]), ("index", fs.INDEX, q[3:])):
        pad, normal, _, _ = fs.forward(chain, np.array(qq))
        s = m.site(f"{finger}_pad").id
        assert pad == pytest.approx(R.T @ (d.site_xpos[s] - p), abs=1e-5)
        assert normal == pytest.approx(R.T @ d.site_xmat[s].reshape(3, 3)[:, 2], abs=1e-5)
