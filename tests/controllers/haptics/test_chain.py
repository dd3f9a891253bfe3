"""HapticsChain: modes of 001 §7.2, NaN and saturation safety, parameter swaps, telemetry."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from controllers.errors import ParameterError
from controllers.haptics import HapticsChain, HapticsParams, VibrotactileParams

F = 120.0  # [Hz]


def drive(chain: HapticsChain, ticks: int = 400, tau: float = 1.0, force: float = 8.0):
    """Run with a 120 Hz, 4 m/s^2 vibration on all four fingers."""
    n = chain.n_substeps
    for k in range(ticks):
        t = (k * n + np.arange(n)) * chain.physics_dt
        acc = np.tile(4.0 * math.sqrt(2) * np.sin(2 * np.pi * F * t), (4, 1))
        chain.update(tau, force, acc)
    return chain.outputs()


def test_mode_half_drives_only_thumb_and_index():
    out = drive(HapticsChain(HapticsParams(mode="half")))
    assert np.all(out.vibro_rms[:2] > 0.3) and np.all(out.vibro_rms[2:] == 0.0)
    assert np.all(out.vibro_voltage[2:] == 0.0) and np.any(out.vibro_voltage[:2] != 0.0)
    assert out.cuff_force > 1.0  # half = mech + partial vibration (001 §7.2)


@pytest.mark.parametrize("mode", ["mech", "half", "full"])
def test_electro_enabled_gates_the_electrotactile_channel(mode: str):
    """``electro_enabled`` drives the channel in every mode but ``off``: 8 N sensed -> grade
    ceil(8 x 7.5 / 29.5) = 3, 37.5 Hz, 10 mA; disabled (or mode off) -> nothing, the other
    devices unchanged."""
    on = drive(HapticsChain(HapticsParams(mode=mode)))
    off = drive(HapticsChain(HapticsParams(mode=mode, electro_enabled=False)))
    assert (on.electro_grade, on.electro_frequency, on.electro_current) == (3, 37.5, 0.010)
    assert (off.electro_grade, off.electro_frequency, off.electro_current) == (0, 0.0, 0.0)
    assert off.cuff_force == on.cuff_force and np.array_equal(off.vibro_rms, on.vibro_rms)
    none = drive(HapticsChain(HapticsParams(mode="off", electro_enabled=True)))
    assert none.electro_grade == 0 and none.cuff_force == 0.0


def test_mode_full_drives_four_and_mech_none():
    full = drive(HapticsChain(HapticsParams(mode="full")))
    assert np.all(full.vibro_rms > 0.3)
    mech = drive(HapticsChain(HapticsParams(mode="mech")))
    assert np.all(mech.vibro_rms == 0.0) and mech.cuff_force > 1.0


def test_mode_off_drives_nothing():
    out = drive(HapticsChain(HapticsParams(mode="off")))
    assert out.cuff_force == 0.0 and out.cuff_current == 0.0 and out.cuff_pressure == 0.0
    assert np.all(out.vibro_voltage == 0.0) and np.all(out.vibro_rms == 0.0)
    assert np.all(out.vibro_amplitude == 0.0)
    assert out.electro_frequency == 0.0 and out.electro_grade == 0


def test_set_mode_switches_channels_and_rejects_unknown():
    chain = HapticsChain()
    drive(chain, 100)
    chain.set_mode("half")
    out = drive(chain, 1)
    assert np.all(out.vibro_voltage[2:] == 0.0) and out.mode == "half"
    with pytest.raises(ParameterError, match=r"\['off', 'mech', 'half', 'full'\]"):
        chain.set_mode("max")
    with pytest.raises(ParameterError, match="haptics.mode"):
        HapticsChain(HapticsParams(mode="loud"))


def test_nan_never_propagates_and_is_counted():
    chain = HapticsChain()
    drive(chain, 50)
    acc = np.full((4, 2), np.nan)
    acc[0, 0] = np.inf
    for _ in range(100):
        chain.update(float("nan"), float("nan"), acc)
    out = chain.outputs()
    tel = chain.telemetry()
    assert tel["nan_inputs"] == 300
    for v in (out.cuff_force, out.cuff_current, out.cuff_pressure, out.electro_frequency):
        assert math.isfinite(v)
    assert np.all(np.isfinite(out.vibro_voltage)) and np.all(np.isfinite(out.vibro_rms))
    out = drive(chain, 100)  # and the chain recovers
    assert np.all(out.vibro_rms > 0.3) and out.cuff_force > 1.0


def test_extreme_inputs_stay_within_device_limits():
    p = HapticsParams(vibro=VibrotactileParams(gain=4.0, amplification=7.0))
    chain = HapticsChain(p)
    rng = np.random.default_rng(3)
    for _ in range(3000):
        scale = 10.0 ** rng.uniform(-3, 300)
        chain.update(rng.choice([-1, 1]) * scale, scale, rng.normal(0, 1, (4, 2)) * scale)
        o = chain.outputs()
        assert 0.0 <= o.cuff_force <= 14.0
        assert np.max(np.abs(o.vibro_voltage)) <= 1.8 and np.all(o.vibro_rms <= 1.8)
        assert 0.0 <= o.electro_frequency <= 100.0 and 0 <= o.electro_grade <= 8


def test_bad_params_raise_and_keep_old():
    chain = HapticsChain()
    good = chain.params
    for bad, fragment in (
        (replace(good, vibro=VibrotactileParams(gain=5.0)), "[0.0, 4.0]"),
        (replace(good, vibro=VibrotactileParams(amplification=-1.0)), "[0.0, 7.0]"),
        (replace(good, vibro=VibrotactileParams(gain=float("nan"))), "gain"),
    ):
        with pytest.raises(ParameterError) as err:
            chain.set_params(bad)
        assert fragment in str(err.value)
        assert chain.params == good
    with pytest.raises(ParameterError, match="shape"):
        chain.update(0.0, 0.0, np.zeros((5, 2)))
    with pytest.raises(ParameterError, match="integer multiple"):
        HapticsChain(physics_dt=0.0005, control_dt=0.0012)


def test_set_params_changes_gain_linearly():
    a = drive(HapticsChain(HapticsParams(vibro=VibrotactileParams(gain=1.0))))
    chain = HapticsChain()
    chain.set_params(HapticsParams(vibro=VibrotactileParams(gain=0.5)))
    b = drive(chain)
    assert b.vibro_rms == pytest.approx(0.5 * a.vibro_rms, rel=1e-6)


def test_outputs_are_immutable_snapshots_and_telemetry_is_json():
    chain = HapticsChain()
    out = drive(chain, 10)
    with pytest.raises(ValueError):
        out.vibro_voltage[0, 0] = 1.0
    snap = out.vibro_voltage.copy()
    drive(chain, 10)
    assert np.array_equal(out.vibro_voltage, snap)
    tel = chain.telemetry()
    json.dumps(tel)
    assert tel["haptics_mode"] == "full" and len(tel["vibro_rms_v"]) == 4


def test_outputs_are_the_device_states():
    """Each snapshot field is its device's value (outputs() passes them by position); the
    motor fields, derived on first read, follow the motor model and are read-only too."""
    chain = HapticsChain(HapticsParams(mode="half"))
    out = drive(chain, 200, tau=1.2, force=6.0)
    c, e = chain.cuff, chain.electro
    assert out.t == pytest.approx(200 * chain.control_dt) and out.mode == "half"
    assert (out.cuff_force, out.cuff_pressure) == (c.force, c.pressure_kpa)
    assert (out.cuff_current, out.cuff_dx_load) == (c.current, c.dx_load)
    assert 0.0 < out.cuff_pressure < out.cuff_force and 0.0 < out.cuff_dx_load < 0.1
    # 6 N sensed: grade ceil(8 (6 - 0.5) / (30 - 0.5)) = 2, 25 Hz, 10 mA (current-limited)
    assert (out.electro_frequency, out.electro_grade) == (e.frequency, e.grade) == (25.0, 2)
    assert out.electro_current == e.current == pytest.approx(0.010)
    assert np.array_equal(out.vibro_voltage, chain.vibro.voltage)
    assert np.array_equal(out.vibro_rms, chain.vibro.rms)
    freq = chain.motor.frequency(chain.vibro.rms, np.empty(4))
    assert np.array_equal(out.vibro_frequency, freq) and np.all(freq[:2] > 0.0)
    assert np.array_equal(out.vibro_amplitude, chain.motor.amplitude(freq, np.empty(4)))
    assert out.vibro_frequency is out.vibro_frequency  # computed once
    for a in (out.vibro_voltage, out.vibro_rms, out.vibro_frequency, out.vibro_amplitude):
        with pytest.raises(ValueError):
            a[0] = 1.0
    tel = chain.telemetry()
    assert tel["vibro_frequency_hz"] == out.vibro_frequency.tolist()
    assert tel["vibro_amplitude_g"] == out.vibro_amplitude.tolist()
