"""Slide-phase friction estimation (000 §III-B1) on synthetic F/T with a known friction.

The synthetic slide: a stick phase in which ||F_t|| rises to the static limit mu_s F_n at
t_break, then a Stribeck-like fall (time constant 20 ms, i.e. 1 mm at 5 cm/s) to kinetic
sliding at mu_k = 0.8 mu_s; the torsion follows the same profile with mu_R. Noise sigma
0.03 N on the forces (the plant's F/T contact-sensing error) and 2e-5 Nm on the torsion.
Tolerance 0.012: the peak of the noise (about three standard deviations of the ratio,
3 sigma sqrt(1 + mu^2) / F_n <= 0.026 raw, /sqrt(2) after the 1 ms filter) against the
filter's lag on the breakaway peak (slope x filter_time <= 0.007); measured within
-0.007..+0.002 over three surfaces and five seeds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.errors import ParameterError
from controllers.friction_estimation import (
    FrictionEstimationParams,
    FrictionEstimator,
    estimate_friction,
)
from controllers.slippage import TipContact

DT = 0.001


def slide(
    mu_s: float,
    mu_r: float,
    fn: float = 5.0,
    t_break: float = 0.15,
    duration: float = 1.0,
    late_peak: float = 0.0,
    seed: int = 0,
    lead_in: float = 0.0,
    noise: float = 0.03,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Fn, Ft, tau) of one synthetic slide sampled at 1 kHz; `lead_in` [s] of no contact
    (F/T noise only) first; `late_peak` adds a ratio spike after the 600 ms window."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, DT)
    # stick ramp, then a Stribeck-like fall to kinetic 0.8 mu_s
    profile = np.where(t < t_break, t / t_break, 0.8 + 0.2 * np.exp(-(t - t_break) / 0.02))
    profile = np.where((t > 0.8) & (t < 0.85), 0.8 + late_peak, profile)
    f_n = np.full(t.size, fn)
    f_t = mu_s * fn * profile
    tau = mu_r * fn * profile
    n_lead = int(round(lead_in / DT))
    f_n = np.concatenate([np.zeros(n_lead), f_n])
    f_t = np.concatenate([np.zeros(n_lead), f_t])
    tau = np.concatenate([np.zeros(n_lead), tau])
    f_n = np.abs(f_n + noise * rng.standard_normal(f_n.size))
    f_t = np.abs(f_t + noise * rng.standard_normal(f_t.size))
    tau = tau + 2e-5 * rng.standard_normal(tau.size)
    return f_n, f_t, tau


@pytest.mark.parametrize(("mu_s", "mu_r"), [(0.35, 0.002), (0.55, 0.004), (1.0, 0.005)])
def test_recovers_a_known_friction_from_noisy_samples(mu_s: float, mu_r: float) -> None:
    for seed in range(5):
        est = estimate_friction(*slide(mu_s, mu_r, seed=seed), DT)
        assert est.valid and est.complete
        assert est.mu_t == pytest.approx(mu_s, abs=0.012), seed
        assert est.mu_r == pytest.approx(mu_r, abs=1e-4), seed
        assert est.t_peak_t == pytest.approx(0.15, abs=0.02)
        assert est.rotational and est.torsion == pytest.approx(mu_r * 5.0, rel=0.05)


def test_a_slide_without_torsion_flags_mu_r_as_a_lower_bound() -> None:
    est = estimate_friction(*slide(0.5, 0.0), DT)
    assert est.valid and not est.rotational and est.torsion < 1e-3
    assert est.mu_t == pytest.approx(0.5, abs=0.012)


def test_smoothing_removes_the_noise_bias_of_the_raw_peak() -> None:
    # sigma 0.15 N: the raw peak sits 0.03-0.08 above mu (measured over 6 seeds), 5 ms of
    # smoothing brings it within +-0.006
    raw_p = FrictionEstimationParams(filter_time=0.0, fingers=("t",))
    smooth_p = FrictionEstimationParams(filter_time=0.005, fingers=("t",))
    for seed in range(3):
        data = slide(0.35, 0.002, noise=0.15, seed=seed)
        raw = estimate_friction(*data, DT, raw_p).mu_t - 0.35
        smooth = estimate_friction(*data, DT, smooth_p).mu_t - 0.35
        assert raw > 0.025 and abs(smooth) < 0.012, seed


def test_only_the_first_600_ms_count() -> None:
    est = estimate_friction(*slide(0.5, 0.003, late_peak=1.0), DT)
    assert est.mu_t == pytest.approx(0.5, abs=0.012)  # the spike at 0.8 s is ignored
    longer = FrictionEstimationParams(window=1.0, fingers=("tip",))
    assert estimate_friction(*slide(0.5, 0.003, late_peak=1.0), DT, longer).mu_t > 0.85


def test_window_opens_at_contact_and_ignores_vanishing_normal_force() -> None:
    # 0.3 s in the air: Fn ~ 0 with noise, the raw ratio Ft / Fn is O(1) and random
    fn, ft, tau = slide(0.4, 0.002, lead_in=0.3, duration=0.9)
    assert np.max(ft[:300] / np.maximum(fn[:300], 1e-9)) > 1.0
    est = estimate_friction(fn, ft, tau, DT)
    assert est.mu_t == pytest.approx(0.4, abs=0.012)
    assert est.complete  # 0.9 s of contact after the lead-in


def test_no_contact_gives_no_estimate() -> None:
    fn, ft, tau = slide(0.4, 0.002, fn=0.0)
    est = estimate_friction(fn, ft, tau, DT)
    assert est.samples == 0 and not est.valid and not est.complete
    assert math.isnan(est.mu_t) and math.isnan(est.mu_r)


def test_streaming_picks_the_finger_that_slid() -> None:
    fn, ft, tau = slide(0.55, 0.004)
    est = FrictionEstimator()
    assert not est.done
    est.update({"middle": TipContact(5.0, 5.0)}, DT)  # before start(): ignored
    est.start()
    for i in range(fn.size):
        est.update({"middle": TipContact(fn[i], ft[i], tau[i]), "thumb": TipContact(0.05, 0.2)}, DT)
    assert est.done
    e = est.estimate()
    assert e.finger == "middle"
    assert e.mu_t == pytest.approx(0.55, abs=0.012)
    assert e == estimate_friction(fn, ft, tau, DT, FrictionEstimationParams(fingers=("middle",)))
    assert est.estimate("thumb").samples == 0
    with pytest.raises(ParameterError, match="finger must be one of"):
        est.estimate("index")


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"window": 0.0}, r"window must be finite and in \[0.001, 10.0\] s"),
        ({"min_normal_force": -1.0}, r"min_normal_force must be finite and in \[0.001, 50.0\] N"),
        ({"filter_time": 2.0}, r"filter_time must be finite and in \[0.0, 1.0\] s"),
        ({"min_samples": 0}, r"min_samples must be finite and in \[1, 1000000\]"),
        ({"min_torsion": -1.0}, r"min_torsion must be finite and in \[0.0, 1.0\] Nm"),
        ({"fingers": ()}, "fingers must name distinct fingers"),
    ],
)
def test_bad_params_name_the_field_and_range(changes: dict, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        FrictionEstimator(FrictionEstimationParams(**changes))


def test_bad_dt_is_rejected() -> None:
    est = FrictionEstimator()
    est.start()
    with pytest.raises(ParameterError, match="dt must be finite and > 0 s"):
        est.update({}, 0.0)
