"""000 §III-B1 friction estimation on the real plant (sim/friction_slide.py, sim/slip_adapter.py).

The middle ThimbleSense tip is dragged at 5 cm/s with 5 N over the tape, wood and sandpaper
blocks. MuJoCo's elliptic cone holds ||F_t|| <= mu ||F_n|| exactly while sliding, and the
plant's F/T carries no noise, so the peak ratio in the first 600 ms is mu itself up to the
intrinsic-contact-sensing error (±0.03 N + 2 % on forces of ~5 N: ±0.02 on the ratio);
measured errors are within ±0.003. The drag only translates, so the torsion stays ~0: the
mu_R it gives is a lower bound, flagged ``rotational`` False.

The twist (hand yawed about the vertical through the pressed tip end) measures mu_R: the
elliptic cone couples the loads, the torsion limit being mu_R F_n sqrt(1 - (F_t / mu_T F_n)^2),
and the twist carries some tangential load (its pivot is not exactly the contact centroid), so
the peak sits a little below the model's 5 mm: measured 4.75-4.92 mm; tolerance 8 %.
"""

from __future__ import annotations

import numpy as np
import pytest

from controllers.slip_reflex import SlipFrame
from sim.adapters import control_frame
from sim.errors import ConfigError
from sim.friction_slide import SURFACE_BLOCKS, SlideConfig, slide_trial
from sim.plant import Plant
from sim.scene import SceneConfig
from sim.slip_adapter import slip_frame, tip_contacts, true_friction


@pytest.fixture(scope="module")
def slides():
    return {s: slide_trial(obj) for s, obj in SURFACE_BLOCKS.items()}


@pytest.fixture(scope="module")
def twists():
    return {s: slide_trial(obj, SlideConfig(motion="twist")) for s, obj in SURFACE_BLOCKS.items()}


def test_estimated_mu_t_matches_the_model_on_every_surface(slides) -> None:
    rows = []
    for surface, r in slides.items():
        e = r.estimate
        rows.append(f"{surface}: true {r.true_mu_t:.3f} est {e.mu_t:.3f} err {r.error_mu_t:+.4f}")
        assert e.valid and e.complete, surface
        assert e.mu_t == pytest.approx(r.true_mu_t, abs=0.02), surface
    print("\n".join(rows))
    # the ordering the reflex experiments rely on
    assert slides["tape"].estimate.mu_t < slides["wood"].estimate.mu_t
    assert slides["wood"].estimate.mu_t < slides["sandpaper"].estimate.mu_t


def test_the_drag_is_a_real_5_n_slide(slides) -> None:
    for surface, r in slides.items():
        window = r.t < 0.6
        assert np.mean(r.fn[window]) == pytest.approx(5.0, rel=0.15), surface
        assert np.median(r.ft[window] / np.maximum(r.fn[window], 1e-9)) == pytest.approx(
            r.true_mu_t, abs=0.03
        ), surface


def test_translation_only_slide_gives_a_lower_bound_on_mu_r(slides) -> None:
    for r in slides.values():
        assert not r.estimate.rotational
        assert 0.0 <= r.estimate.mu_r < r.true_mu_r


def test_twist_measures_mu_r_on_every_surface(twists) -> None:
    rows = []
    for surface, r in twists.items():
        e = r.estimate
        rows.append(f"{surface}: true {r.true_mu_r * 1e3:.2f} mm est {e.mu_r * 1e3:.2f} mm")
        assert e.valid and e.complete and e.rotational, surface
        assert e.mu_r == pytest.approx(r.true_mu_r, rel=0.08), surface
        assert e.mu_r <= r.true_mu_r * 1.01, surface  # the cone is never exceeded
    print("\n".join(rows))


def test_bad_motion_is_rejected() -> None:
    with pytest.raises(ConfigError, match="motion must be one of"):
        slide_trial("block_wood", SlideConfig(motion="roll"))


def test_slip_frame_carries_the_control_frame_and_the_contacts() -> None:
    plant = Plant(SceneConfig(object_name="block_wood"))
    plant.step(20)
    sensors = plant.read_sensors()
    sf = slip_frame(plant, sensors, {"fds": 0.3, "edc": 0.1})
    cf = control_frame(plant, sensors, {"fds": 0.3, "edc": 0.1})
    assert isinstance(sf, SlipFrame)
    assert sf.t == cf.t and sf.dt == cf.dt and sf.emg == cf.emg
    assert np.array_equal(sf.motor_angle, cf.motor_angle)
    assert set(sf.tip_contact) == set(sensors.ft) == {"thumb", "middle"}
    for f, c in tip_contacts(sensors).items():
        r = sensors.ft[f]
        assert (c.fn, c.ft, c.tau) == (r.fn, r.ft, r.tau)
    assert true_friction(plant) == pytest.approx((0.55, 0.005))
