"""002 force/slip controller: the slip detector on synthetic forces, the PI force loop's
analytic response, the slip term, the elastic tension, bounded outputs and rejected params."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.declaration import DeclarationError
from controllers.errors import ParameterError
from controllers.ih2_force_slip import (
    COUNTS,
    INDEX,
    K_TENDON,
    MOTORS,
    SPEC,
    TABLE_II,
    ForceSlipController,
    ForceSlipParams,
)
from controllers.interfaces import ActuatorLimits, ControlFrame, Intent
from controllers.registry import get_controller
from sim.hands import get_hand

DT = 0.001


def ih2_limits() -> ActuatorLimits:
    ms = get_hand("ih2").motors
    return ActuatorLimits(
        current_limit=np.array([m.current_limit for m in ms]),
        torque_per_amp=np.array([m.gear_ratio * m.torque_constant for m in ms]),
        angle_range=np.array([m.angle_range for m in ms]),
        gear_ratio=np.array([m.gear_ratio for m in ms]),
        inertia=np.array([m.inertia for m in ms]),
        names=tuple(m.name for m in ms),
    )


def frame(t: float, thumb: float, index: float, q=None, intent=None) -> ControlFrame:
    q = np.zeros(5) if q is None else np.asarray(q, dtype=float)
    return ControlFrame(
        t=t,
        dt=DT,
        motor_angle=q,
        motor_current=np.zeros(5),
        fsr={"thumb": thumb, "index": index},
        intent=intent,
    )


def run(c: ForceSlipController, forces, q=None) -> list[dict]:
    out = []
    for k, (ft, fi) in enumerate(forces):
        c.tick(frame(k * DT, ft, fi, q))
        out.append(dict(c.telemetry()))
    return out


def grasping(**params: float) -> ForceSlipController:
    c = ForceSlipController(ih2_limits(), ForceSlipParams(**params), DT)
    c.reset(frame(0.0, 0.0, 0.0))
    c.set_mode("force_slip")
    return c


def test_defaults_are_the_papers_gains_with_units() -> None:
    spec = get_controller("ih2_force_slip")
    d = {p.name: (p.default, p.unit) for p in spec.params}
    assert d["kp1"] == (0.1, "count/(N ms)") and d["kp2"] == (1.0, "count/N")
    assert d["kp3"] == (4.0, "count/ms") and d["kp4"] == (80.0, "mN/count")
    assert d["kd"] == (0.004, "N s/count") and d["kp9"] == (1.0, "-")
    assert d["ki"] == (10.0, "1/s") and d["slip_threshold"] == (0.15, "sqrt(N)/ms")
    assert d["aa_preset"] == (86.0, "deg")
    # ours, not 002's (docs/ih2.md, *Why the slip term changed no outcome*): the pinch latch
    assert d["pinch_latch"] == (50.0, "ms") and d["slip_min_force"] == (0.3, "N")
    assert (d["f_ref_index"][0], d["f_ref_thumb"][0]) == TABLE_II["ball_60"] == (0.70, 0.71)
    assert TABLE_II["ball_35"] == (0.63, 0.62) and TABLE_II["glass"] == (0.59, 0.57)


def test_slip_detector_on_synthetic_force() -> None:
    """Constant force: no slip. A ramp whose d sqrt(F)/dt is analytically below / above the
    threshold: no slip / slip on every sample of it, from its first sample (latency 1 tick).
    A step drop of a loaded digit: one slip sample."""
    c = grasping(kp3=0.0, pinch_latch=0.0)
    assert not any(r["alpha"] for r in run(c, [(2.0, 2.0)] * 50))
    # sqrt(F) falling linearly at 0.10 and at 0.20 sqrt(N)/ms from sqrt(4 N)
    for rate, expect in ((0.10, 0.0), (0.20, 1.0)):
        c = grasping(kp3=0.0, pinch_latch=0.0)
        run(c, [(4.0, 4.0)] * 5)
        ramp = [((2.0 - rate * k) ** 2, 4.0) for k in range(1, 6)]
        rows = run(c, ramp)
        assert [r["alpha"] for r in rows] == [expect] * 5
        assert rows[0]["slip_rate"] == pytest.approx(rate, rel=1e-9)
    c = grasping(kp3=0.0, pinch_latch=0.0)
    rows = run(c, [(2.0, 2.0)] * 5 + [(1.0, 2.0)] + [(1.0, 2.0)] * 5)
    assert [r["alpha"] for r in rows] == [0.0] * 5 + [1.0] + [0.0] * 5
    assert rows[5]["slip_rate"] == pytest.approx(math.sqrt(2.0) - 1.0)


def test_contact_onset_below_slip_min_force_is_no_slip() -> None:
    c = grasping(kp3=0.0, pinch_latch=0.0)
    rows = run(c, [(0.0, 0.0), (0.2, 0.2), (0.4, 0.4), (0.6, 0.6), (0.8, 0.8)])
    assert not any(r["alpha"] for r in rows)  # 0.2 -> 0.4: 0.185 sqrt(N) but unloaded
    # the FSR's 0.2 N step at the references (0.6 <-> 0.8 N) stays under the threshold
    assert math.sqrt(0.8) - math.sqrt(0.6) < 0.15


def test_grasp_chatter_is_no_slip_a_pinched_slip_is() -> None:
    """Grasp chatter (docs/ih2.md): the FSR toggling one 0.2 N step near its rounding
    boundary (0.2 <-> 0.4 N: sqrt(0.4) - sqrt(0.2) = 0.18 > 0.15) and a digit bouncing on
    the object while the other reads nothing (0.4 -> 0.8 -> 0.4 N) give no alpha: slip is
    detected only while both digits read >= ``slip_min_force`` in both samples. A two-step
    drop of a pinched digit (0.8 -> 0.4 N, 0.26 sqrt(N)) is a slip; with
    ``slip_min_force`` 0 the bounce is one too (the detector without the pinch rule)."""
    toggling = [(0.4, 0.4)] * 3 + [(0.2, 0.4), (0.4, 0.4)] * 10
    bounce = [(0.0, 0.0), (0.0, 0.4), (0.0, 0.8), (0.0, 0.4)] * 5
    for forces, rate in ((toggling, math.sqrt(0.4) - math.sqrt(0.2)), (bounce, math.sqrt(0.4))):
        c = grasping(kp3=4.0, pinch_latch=0.0)
        rows = run(c, forces)
        assert max(r["slip_rate"] for r in rows) == pytest.approx(rate)
        assert rate > 0.15 and not any(r["alpha"] for r in rows)
        assert rows[-1]["slip_term"] == 0.0
    c = grasping(kp3=4.0, pinch_latch=0.0)
    rows = run(c, [(0.8, 0.8)] * 3 + [(0.4, 0.8)])
    assert rows[-1]["alpha"] == 1.0 and rows[-1]["slip_term"] == 4.0
    c = grasping(kp3=4.0, slip_min_force=0.0, pinch_latch=0.0)
    rows = run(c, bounce)
    assert sum(r["alpha"] for r in rows) == 19  # every step between 0, 0.4 and 0.8 N


def test_pinch_latch_counts_a_pad_bouncing_off_once_the_pinch_is_established() -> None:
    """With ``pinch_latch`` 50 ms: a pad bouncing to 0 before the pinch has lasted 50 ms is
    no slip; after it, the bounce (0.8 -> 0 -> 0.8 N: two samples of sqrt(0.8)) is, though
    the pad reads 0; the latch holds through 49 loose samples and is released by the 50th.
    Without the latch the same bounce is no slip."""
    early = [(0.8, 0.8)] * 30 + [(0.0, 0.8), (0.8, 0.8)]
    c = grasping(kp3=4.0, pinch_latch=50.0)
    assert not any(r["alpha"] for r in run(c, early))
    bounce = [(0.8, 0.8)] * 60 + [(0.0, 0.8), (0.8, 0.8)]
    rows = run(grasping(kp3=4.0, pinch_latch=50.0), bounce)
    assert [r["alpha"] for r in rows[-3:]] == [0.0, 1.0, 1.0]
    assert rows[-1]["slip_term"] == 8.0 and rows[-1]["slip_rate"] == pytest.approx(0.8**0.5)
    assert not any(r["alpha"] for r in run(grasping(kp3=4.0, pinch_latch=0.0), bounce))
    c = grasping(kp3=4.0, pinch_latch=50.0)
    run(c, [(0.8, 0.8)] * 60 + [(0.0, 0.0)] * 49)
    assert run(c, [(0.8, 0.8)])[-1]["alpha"] == 1.0  # still latched after 49 loose samples
    run(c, [(0.0, 0.0)] * 50)
    assert run(c, [(0.8, 0.8)])[-1]["alpha"] == 0.0  # released


def test_default_detector_counts_a_slide_with_a_pad_bouncing_and_reset_clears_e_s() -> None:
    """The default (``pinch_latch`` 50 ms): a pinch held 60 ms, then a slide whose pad
    readings drop to 0 in some samples (0.8 -> 0 -> 0.8 -> 0.4 N): every sample over the
    threshold is a slip (3 of 3, e_s = 3 K_p3); the per-sample rule (``pinch_latch`` 0)
    counts only the one between two loaded samples. ``reset_slip_term`` clears e_s and keeps
    the latch (the next drop is a slip again)."""
    slide = [(0.8, 0.8)] * 60 + [(0.0, 0.8), (0.8, 0.8), (0.4, 0.8)]
    c = grasping(kp3=4.0)
    rows = run(c, slide)
    assert [r["alpha"] for r in rows[-3:]] == [1.0, 1.0, 1.0]
    assert rows[-1]["slip_term"] == pytest.approx(12.0)
    per_sample = run(grasping(kp3=4.0, pinch_latch=0.0), slide)
    assert [r["alpha"] for r in per_sample[-3:]] == [0.0, 0.0, 1.0]
    c.reset_slip_term()
    assert c.telemetry()["slip_term"] == 0.0
    rows = run(c, [(0.4, 0.8), (0.8, 0.8)])  # still, then one step back up: one slip
    assert [r["alpha"] for r in rows] == [0.0, 1.0]
    assert rows[-1]["slip_term"] == pytest.approx(4.0)


def test_pi_force_loop_response_is_the_analytic_ramp() -> None:
    """Force held at F below F_d, fingers still: x_d(n) = K_p1 n e + K_p2 e [count]."""
    c = grasping(kp1=0.1, kp2=1.0, kp3=0.0)
    n = 200
    rows = run(c, [(0.31, 0.5)] * n)
    e_t, e_i = 0.71 - 0.31, 0.70 - 0.5
    assert rows[-1]["slider_ref"][0] == pytest.approx(0.1 * n * e_t + 1.0 * e_t, rel=1e-9)
    assert rows[-1]["slider_ref"][1] == pytest.approx(0.1 * n * e_i + 1.0 * e_i, rel=1e-9)
    # pinch: the virtual finger is the index alone; middle and ring+little stay open
    assert rows[-1]["slider_ref"][2] == rows[-1]["slider_ref"][3] == 0.0
    # at the reference the integral stops
    c = grasping(kp3=0.0)
    rows = run(c, [(0.71, 0.70)] * 50)
    assert rows[-1]["slider_ref"][0] == rows[0]["slider_ref"][0] == 0.0


def test_slip_term_adds_kp3_per_slip_sample_and_closes() -> None:
    forces = [(2.0, 2.0)] * 3 + [(1.0, 2.0)] + [(1.0, 2.0)] * 3
    with_slip = run(grasping(kp3=4.0, pinch_latch=0.0), forces)
    without = run(grasping(kp3=0.0, pinch_latch=0.0), forces)
    assert with_slip[-1]["slip_term"] == pytest.approx(4.0)  # one slip sample of 1 ms
    assert without[-1]["slip_term"] == 0.0
    d = np.subtract(with_slip[-1]["slider_ref"], without[-1]["slider_ref"])
    assert d[0] == pytest.approx(4.0) and d[1] == pytest.approx(4.0)  # both digits close


def test_power_grasp_drives_every_long_finger_alike() -> None:
    """A power grasp closes every long finger alike at ``f_ref_power`` for both digits (the
    first tick's PI output at zero force: (K_p1 + K_p2) F_d); a pinch at Table II's."""
    c = ForceSlipController(ih2_limits(), dt=DT)
    c.reset(frame(0.0, 0.0, 0.0))
    c.tick(frame(0.001, 0.0, 0.0, intent=Intent("close", "power", t=0.001)))
    tel = c.telemetry()
    ref = tel["slider_ref"]
    f_pow = c.params.f_ref_power
    assert c.mode == "force_slip" and ref[1] == ref[2] == ref[3] > 0.0
    assert ref[0] == ref[1] == pytest.approx((c.params.kp1 + c.params.kp2) * f_pow)
    assert tel["f_ref_thumb"] == tel["f_ref_index"] == f_pow == 5.0
    c.tick(frame(0.002, 0.0, 0.0, intent=Intent("open", t=0.002)))
    c.tick(frame(0.003, 0.0, 0.0, intent=Intent("close", "pinch", t=0.003)))
    tel = c.telemetry()
    assert (tel["f_ref_thumb"], tel["f_ref_index"]) == (0.71, 0.70)
    assert tel["slider_ref"][0] == pytest.approx((c.params.kp1 + c.params.kp2) * 0.71)
    assert tel["slider_ref"][2] == 0.0  # a pinch leaves the middle finger open
    c.tick(frame(0.004, 0.0, 0.0, intent=Intent("open", t=0.004)))
    assert c.mode == "open" and c.telemetry()["slider_ref"] == [0.0] * 5


def test_elastic_tension_is_the_free_finger_statics() -> None:
    """Below the first joint limit T_el = L / (sum c^2 / K + 1 / k_t), L = pulled cable [m]."""
    c = ForceSlipController(ih2_limits(), dt=DT)
    compliance = float(np.sum(INDEX.cable**2 / INDEX.stiffness) + 1.0 / K_TENDON)
    x = 20.0  # counts
    cable = x * c.m_per_count[1]
    assert c.elastic_tension(1, x) == pytest.approx(cable / compliance, rel=1e-9)
    assert c.elastic_tension(1, 0.0) == 0.0
    xs = np.linspace(0.0, COUNTS, 40)
    assert np.all(np.diff([c.elastic_tension(1, v) for v in xs]) > 0.0)


def test_outputs_bounded_for_any_finite_input() -> None:
    lim = ih2_limits()
    rng = np.random.default_rng(0)
    c = grasping(kp1=10.0, kp3=100.0, kp4=2000.0)
    for k in range(2000):
        q = rng.uniform(lim.angle_range[:, 0] - 0.5, lim.angle_range[:, 1] + 0.5)
        f = rng.uniform(0.0, 20.0, 2)
        i = c.tick(frame(k * DT, f[0], f[1], q)).motor_current
        assert i.shape == (5,) and np.all(np.isfinite(i))
        assert np.all(np.abs(i) <= lim.current_limit + 1e-12)


@pytest.mark.parametrize(
    ("name", "value", "range_text"),
    [("kp1", -0.1, "[0.0, 10.0] count/(N ms)"), ("slip_threshold", 0.0, "[0.01, 5.0]"),
     ("f_ref_thumb", 25.0, "[0.0, 20.0] N"), ("kd", math.nan, "[0.0, 0.1] N s/count")],
)  # fmt: skip
def test_bad_params_rejected_naming_field_and_range(name, value, range_text) -> None:
    c = ForceSlipController(ih2_limits(), dt=DT)
    before = c.params
    with pytest.raises(DeclarationError) as exc:
        c.set_params(**{name: value})
    assert exc.value.field == f"params.{name}" and range_text in exc.value.reason
    assert c.params is before
    with pytest.raises(DeclarationError, match="unknown parameter"):
        c.set_params(k_stiff=1.0)
    with pytest.raises(DeclarationError, match="mode"):
        c.set_mode("teleimpedance")


def test_needs_the_ih2_motors() -> None:
    lim = ih2_limits()
    bad = ActuatorLimits(lim.current_limit, lim.torque_per_amp, lim.angle_range, names=("a",) * 5)
    with pytest.raises(ParameterError, match="thumb_fe"):
        ForceSlipController(bad)
    SPEC.check_motors(5)
    with pytest.raises(ParameterError):
        SPEC.check_motors(1)
    assert MOTORS == get_hand("ih2").motor_names
