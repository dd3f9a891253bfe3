"""Vibrotactile chain (001 §5.2): filter response against the analytic Butterworth design,
equivalence with scipy's sosfilt, clamp, motor model, bad parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from controllers.errors import ParameterError
from controllers.haptics.vibrotactile import (
    ErmMotor,
    VibrotactileArray,
    VibrotactileParams,
    design_sos,
)

FS = 2000.0


def prewarp(f: float) -> float:
    """Analogue angular frequency [rad/s] that the bilinear transform maps to f [Hz]."""
    return 2.0 * FS * math.tan(math.pi * f / FS)


def bandpass_mag(f: float, p: VibrotactileParams) -> float:
    """|H| of the digital Butterworth band-pass of order 2N with -3 dB edges band_hz:
    the analogue prototype 1/sqrt(1 + ((W^2 - W0^2)/(W B))^(2N)) at pre-warped frequencies."""
    w, wl, wh = prewarp(f), prewarp(p.band_hz[0]), prewarp(p.band_hz[1])
    q = (w * w - wl * wh) / (w * (wh - wl))
    return 1.0 / math.sqrt(1.0 + q ** (2 * p.band_order))


def chain_mag(f: float, p: VibrotactileParams) -> float:
    """|H| of the whole linear chain before the clamp, per m/s^2 of input [V/(m/s^2)]:
    the 1 kHz low-pass is bilinear without pre-warping (analogue pole at 2 pi 1 kHz, read at
    the warped frequency), the DC block a pre-warped first-order Butterworth high-pass."""
    w = prewarp(f)
    lp = 1.0 / math.sqrt(1.0 + (w / (2 * math.pi * p.lowpass_hz)) ** 2)
    r = w / prewarp(p.dc_block_hz)
    hp = r / math.sqrt(1.0 + r * r)
    return p.overall_gain * lp * hp * bandpass_mag(f, p)


def measured_gain(f: float, p: VibrotactileParams, amp: float = 1.0) -> float:
    """Steady-state output RMS / input RMS of a sine at f [Hz] through VibrotactileArray."""
    arr = VibrotactileArray(p, FS, n_ch=4, block=2)
    t = np.arange(int(3.0 * FS)) / FS
    x = amp * np.sin(2 * np.pi * f * t)
    out = np.empty((4, t.size))
    for k in range(0, t.size, 2):
        out[:, k : k + 2] = arr.process(np.tile(x[k : k + 2], (4, 1)))
    tail = slice(int(1.0 * FS), None)  # after the DC block's transient (tau = 0.1 s)
    return float(np.sqrt(np.mean(out[1, tail] ** 2)) / (amp / math.sqrt(2.0)))


@pytest.mark.parametrize("f", [20.0, 46.0, 120.0, 307.0, 600.0])
def test_bandpass_design_matches_analytic_butterworth(f):
    """The scipy band-pass sections equal the analytic response to 1e-9 (design check)."""
    p = VibrotactileParams()
    sos, i_bp = design_sos(p, FS)
    _, h = signal.sosfreqz(sos[i_bp:], worN=[f], fs=FS)
    assert abs(h[0]) == pytest.approx(bandpass_mag(f, p), rel=1e-9)


def test_bandpass_edges_are_minus_3db_and_centre_is_unity():
    p = VibrotactileParams()
    assert bandpass_mag(46.0, p) == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert bandpass_mag(307.0, p) == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    centre = FS / math.pi * math.atan(math.sqrt(prewarp(46.0) * prewarp(307.0)) / (2 * FS))
    assert bandpass_mag(centre, p) == pytest.approx(1.0, rel=1e-12)
    assert 115.0 < centre < 125.0  # the chain's peak sits at 001's 120 Hz


@pytest.mark.parametrize("f", [20.0, 46.0, 120.0, 307.0, 600.0])
def test_running_chain_magnitude_matches_design(f):
    """Sine through the block-running chain: output RMS / input RMS = analytic |H| within 2 %
    (RMS over 2 s of steady state; the window error is < 0.5 % at >= 20 Hz)."""
    p = VibrotactileParams()
    amp = 0.2 / p.overall_gain  # well below the 1.8 V clamp
    assert measured_gain(f, p, amp) == pytest.approx(chain_mag(f, p), rel=0.02)


def test_stopband_attenuation_at_20_and_600_hz():
    p = VibrotactileParams()
    assert chain_mag(20.0, p) / p.overall_gain < 0.2
    assert chain_mag(600.0, p) / p.overall_gain < 0.1
    assert chain_mag(120.0, p) / p.overall_gain > 0.98


def test_lifted_blocks_equal_sosfilt_with_zi():
    """The block runner is the same filter as scipy.signal.sosfilt carrying zi."""
    p = VibrotactileParams()
    arr = VibrotactileArray(p, FS, n_ch=4, block=2)
    rng = np.random.default_rng(1)
    x = rng.normal(0.0, 2.0, (4, 4000)) + 9.81  # gravity offset: exercises the DC block
    zi = np.zeros((arr.sos.shape[0], 4, 2))
    ref = np.empty_like(x)
    for k in range(0, x.shape[1], 2):
        ref[:, k : k + 2], zi = signal.sosfilt(arr.sos, x[:, k : k + 2], axis=-1, zi=zi)
    ref = np.clip(ref * p.overall_gain, -p.v_max, p.v_max)
    out = np.hstack([arr.process(x[:, k : k + 2]).copy() for k in range(0, x.shape[1], 2)])
    assert np.max(np.abs(out - ref)) < 1e-12


def test_clamp_never_exceeds_1_8_volt():
    p = VibrotactileParams(gain=4.0, amplification=7.0)
    arr = VibrotactileArray(p, FS)
    rng = np.random.default_rng(2)
    peak = 0.0
    for scale in (1.0, 1e3, 1e9, 1e300):
        for _ in range(500):
            v = arr.process(rng.normal(0.0, scale, (4, 2)))
            peak = max(peak, float(np.max(np.abs(v))))
            assert np.all(np.isfinite(v))
    assert peak == pytest.approx(1.8)  # it does saturate, and only to the limit
    assert np.all(arr.rms <= 1.8 + 1e-12)


def test_running_rms_of_a_sine():
    """A 120 Hz sine whose drive amplitude is 0.884 sqrt(2) V reads 0.884 V RMS."""
    p = VibrotactileParams()
    g = 0.884 * math.sqrt(2.0) / chain_mag(120.0, p)  # input amplitude [m/s^2]
    arr = VibrotactileArray(p, FS)
    t = np.arange(int(1.0 * FS)) / FS
    x = g * np.sin(2 * np.pi * 120.0 * t)
    for k in range(0, t.size, 2):
        arr.process(np.tile(x[k : k + 2], (4, 1)))
    assert arr.rms == pytest.approx(np.full(4, 0.884), rel=0.03)


def test_motor_model_reproduces_001_points():
    """001 §5.3: 0.884 V RMS -> 0.4119 g at 120 Hz; 0.386 V (smooth) -> no vibration."""
    m = ErmMotor(VibrotactileParams())
    f = m.frequency(np.array([0.0, 0.386, 0.884, 1.8]), np.empty(4))
    a = m.amplitude(f, np.empty(4))
    assert f[0] == f[1] == 0.0 and a[1] == 0.0
    assert f[2] == pytest.approx(120.0) and a[2] == pytest.approx(0.4119)
    assert f[3] > f[2] and a[3] > a[2]


@pytest.mark.parametrize(
    ("field", "value", "fragment"),
    [
        ("gain", 4.5, "[0.0, 4.0]"),
        ("gain", -0.1, "[0.0, 4.0]"),
        ("gain", float("nan"), "[0.0, 4.0]"),
        ("amplification", 7.5, "[0.0, 7.0]"),
        ("amplification", float("nan"), "[0.0, 7.0]"),
        ("v_max", 2.5, "[0.0, 1.8]"),
        ("band_order", 7, "[1, 4]"),
        ("band_hz", (400.0, 300.0), "low < high"),
        ("band_hz", (46.0, 1200.0), "band_hz[1]"),
    ],
)
def test_bad_parameters_name_field_and_range(field, value, fragment):
    p = VibrotactileParams(**{field: value})
    with pytest.raises(ParameterError) as err:
        p.validate(FS)
    msg = str(err.value)
    assert field.split("_")[0] in msg and fragment in msg
