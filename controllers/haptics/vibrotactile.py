"""Vibrotactile texture channel: fingertip x acceleration -> vibration-motor drive voltage.

Signal chain per channel (001 §5.2, after its ref. [21]), run at the physics rate:

    a_x [m/s^2] --sensitivity--> v_acc [V] --1st-order low-pass 1 kHz--> --DC block-->
      --gain A--> --band-pass 46-307 Hz--> --power stage x k_amp--> clamp +-1.8 V --> motor

All stages before the clamp are linear and time invariant, so they are one cascade of
second-order sections (designed with ``scipy.signal``) followed by one scalar gain
``sensitivity * A * k_amp`` and the clamp. The cascade runs in blocks of ``n`` samples through
its exact lifted state-space form (``[y; x'] = M [x; u]``, one small matmul per block, no
allocation): ``scipy.signal.sosfilt`` with a ``zi`` state gives the same samples to 1e-12
(tested) but costs ~25 us per call, more than the whole haptics budget (10 us per step).

The motor is an eccentric-rotating-mass vibrator (Precision Microdrives, 24 x 7 mm, 001 §5.2)
driven by the running RMS of its voltage; see :class:`ErmMotor`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from controllers.errors import ParameterError
from controllers.errors import check_range as _check

G = 9.81  # [m/s^2]
#: Inputs are clipped to +-ACCEL_LIMIT [m/s^2] (~100 g, far beyond the ADXL327's +-2 g), so
#: no finite input can overflow the filter states.
ACCEL_LIMIT = 1000.0


@dataclass(frozen=True)
class VibrotactileParams:
    """Parameters of one vibrotactile channel (all four channels share them).

    Attributes:
        sensitivity: Accelerometer output per acceleration [V/(m/s^2)] (ADXL327 at 3 V supply:
            420 mV/g = 0.0428 V/(m/s^2), datasheet).
        lowpass_hz: Accelerometer on-board first-order low-pass corner [Hz] (001 §5.2: 1000 Hz).
        dc_block_hz: Corner of the DC-block capacitor (first-order high-pass) [Hz] (our choice:
            1 uF into 100 kOhm = 1.6 Hz; removes gravity and slow arm motion).
        gain: Adjustable gain A [-], in [0, 4] (001 §5.2).
        band_hz: Band-pass edges (low, high) [Hz] (001 §5.2: 46-307 Hz), -3 dB points.
        band_order: Butterworth order of the band-pass prototype (1-4); the band-pass has twice
            this order (our choice: 2, i.e. 40 dB/decade skirts).
        amplification: Power-stage scaling k_amp [-], in [0, 7] (001 §5.2 "current
            amplification, scaling factor up to 7"; the motor is a resistive load, so its
            voltage scales by the same factor).
        v_max: Largest drive voltage magnitude [V] (001 §5.3: motor max operating voltage 1.8 V).
        rms_window: Time constant of the running RMS of the drive voltage [s] (our choice:
            50 ms, about an ERM's mechanical time constant).
        motor_v_start: Motor start voltage (RMS) [V]: below it the ERM does not spin (our choice:
            0.40 V, between 001 §5.3's smooth surface, 0.386 V = "no vibration", and 0.884 V).
        motor_v_ref: Reference drive RMS voltage [V] (001 §5.3: 0.884 V).
        motor_f_ref: Vibration frequency at ``motor_v_ref`` [Hz] (001 §5.3: 120 Hz).
        motor_a_ref: Vibration amplitude at ``motor_v_ref`` [g] (001 §5.3: 0.4119 g).
    """

    sensitivity: float = 0.0428  # ADXL327 datasheet, 420 mV/g
    lowpass_hz: float = 1000.0  # 001 §5.2
    dc_block_hz: float = 1.6  # our choice
    gain: float = 2.0  # 001 §5.2: A in [0, 4]; calibrated on the sandpaper run (docs/haptics.md)
    band_hz: tuple[float, float] = (46.0, 307.0)  # 001 §5.2
    band_order: int = 2  # our choice
    amplification: float = 3.0  # 001 §5.2: up to x7; calibrated with `gain`
    v_max: float = 1.8  # 001 §5.3
    rms_window: float = 0.05  # our choice
    motor_v_start: float = 0.40  # our choice, see above
    motor_v_ref: float = 0.884  # 001 §5.3
    motor_f_ref: float = 120.0  # 001 §5.3
    motor_a_ref: float = 0.4119  # 001 §5.3

    def validate(self, fs: float | None = None) -> None:
        """Raise ParameterError naming the first bad field and its range.

        Args:
            fs: Sample rate the chain will run at [Hz]; checks the band against Nyquist.
        """
        _check("vibro.sensitivity", self.sensitivity, 0.0, 1.0, "V/(m/s^2)")
        _check("vibro.lowpass_hz", self.lowpass_hz, 10.0, 1e5, "Hz")
        _check("vibro.dc_block_hz", self.dc_block_hz, 0.01, 20.0, "Hz")
        _check("vibro.gain (A)", self.gain, 0.0, 4.0, "")
        _check("vibro.amplification", self.amplification, 0.0, 7.0, "")
        _check("vibro.v_max", self.v_max, 0.0, 1.8, "V")
        _check("vibro.rms_window", self.rms_window, 1e-3, 10.0, "s")
        if not (isinstance(self.band_order, int) and 1 <= self.band_order <= 4):
            raise ParameterError(
                f"vibro.band_order must be an integer in [1, 4], got {self.band_order!r}"
            )
        if len(self.band_hz) != 2:
            raise ParameterError(f"vibro.band_hz must be (low, high) in Hz, got {self.band_hz!r}")
        lo, hi = self.band_hz
        nyq = 0.5 * fs if fs else 1e5
        _check("vibro.band_hz[0]", lo, 1.0, nyq * 0.95, "Hz")
        _check("vibro.band_hz[1]", hi, 1.0, nyq * 0.95, "Hz")
        if not lo < hi:
            raise ParameterError(f"vibro.band_hz must have low < high, got {self.band_hz!r}")
        _check("vibro.motor_v_ref", self.motor_v_ref, 0.01, 1.8, "V")
        _check("vibro.motor_v_start", self.motor_v_start, 0.0, self.motor_v_ref * 0.99, "V")
        _check("vibro.motor_f_ref", self.motor_f_ref, 1.0, 1000.0, "Hz")
        _check("vibro.motor_a_ref", self.motor_a_ref, 0.0, 10.0, "g")

    @property
    def overall_gain(self) -> float:
        """Volts at the motor per m/s^2 of in-band acceleration, before the clamp [V/(m/s^2)]."""
        return self.sensitivity * self.gain * self.amplification


def design_sos(p: VibrotactileParams, fs: float) -> tuple[np.ndarray, int]:
    """Second-order sections of the linear chain (low-pass, DC block, band-pass), unit gain.

    The 1 kHz sensor low-pass is an analogue filter before sampling; at fs = 2 kHz its corner
    is at Nyquist, so it is discretised by the bilinear transform *without* pre-warping (the
    analogue response is kept below ~400 Hz to < 1 %; above, it rolls to a zero at Nyquist).
    The DC block and the band-pass are Butterworth designs with pre-warped edges.

    Returns:
        (sos (n_sections, 6), index of the first band-pass section).
    """
    wc = 2.0 * np.pi * p.lowpass_hz
    b, a = signal.bilinear([wc], [1.0, wc], fs=fs)
    lp = np.concatenate([np.r_[b, 0.0], np.r_[a, 0.0]])[None, :]
    dc = signal.butter(1, p.dc_block_hz, "highpass", fs=fs, output="sos")
    bp = signal.butter(p.band_order, list(p.band_hz), "bandpass", fs=fs, output="sos")
    return np.vstack([lp, dc, bp]), 2


def sos_to_ss(sos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Exact state-space (A, B, C, D) of a cascade of sections, transposed direct form II
    states (the ones ``sosfilt`` keeps in ``zi``), section by section."""
    n = 2 * sos.shape[0]
    A = np.zeros((n, n))
    B = np.zeros(n)
    C = np.zeros(n)
    D = 1.0
    # signal entering section i = C_prev x + D_prev u
    for i, (b0, b1, b2, a0, a1, a2) in enumerate(sos):
        b0, b1, b2, a1, a2 = b0 / a0, b1 / a0, b2 / a0, a1 / a0, a2 / a0
        j = 2 * i
        # section: y = z0 + b0 w ; z0' = z1 + (b1 - a1 b0) w - a1 z0 ; z1' = (b2 - a2 b0) w - a2 z0
        A[j : j + 2, :] = np.outer([b1 - a1 * b0, b2 - a2 * b0], C)
        A[j, j] += -a1
        A[j, j + 1] += 1.0
        A[j + 1, j] += -a2
        B[j : j + 2] = np.array([b1 - a1 * b0, b2 - a2 * b0]) * D
        C = b0 * C
        C[j] += 1.0
        D = b0 * D
    return A, B, C, D


def lifted_block_matrix(sos: np.ndarray, n: int) -> np.ndarray:
    """M ((n + s), (s + n)) with [y_0..y_{n-1}; x_n] = M [x_0; u_0..u_{n-1}] for the cascade."""
    A, B, C, D = sos_to_ss(sos)
    s = A.shape[0]
    M = np.zeros((n + s, s + n))
    Ak = np.eye(s)
    for k in range(n):
        M[k, :s] = C @ Ak
        M[k, s + k] = D
        for j in range(k):
            M[k, s + j] = C @ np.linalg.matrix_power(A, k - 1 - j) @ B
        Ak = A @ Ak
    M[n:, :s] = np.linalg.matrix_power(A, n)
    for j in range(n):
        M[n:, s + j] = np.linalg.matrix_power(A, n - 1 - j) @ B
    return M


class VibrotactileArray:
    """``n_ch`` identical channels run together, in blocks of ``block`` samples at ``fs``.

    The filter state lives in two ping-pong buffers ``[x; u]`` ((s + block), n_ch): one matmul
    with the lifted matrix (gain folded into its output rows) writes ``[x'; g y]`` into the
    other, whose lower rows then receive the next block's inputs. The running mean square is
    one more product per block, ``ms' = w . [v^2; ms]``, ping-ponged the same way: it reads
    ``[v^2; ms]`` from one (block + 1, n_ch) buffer and writes ``ms'`` into the other's last row.

    Nothing is allocated per block. At one call per 1 ms tick on (block, 4) arrays, numpy's
    per-call overhead is the whole cost (~0.3 us per ufunc, ~2 us per ``np.clip``), so each
    step is one ufunc writing ``out=`` into a preallocated buffer, with its bounds
    pre-broadcast to the buffer's shape (a scalar or broadcast operand costs ~0.1-0.4 us more).

    Args:
        params: Chain parameters (validated).
        fs: Sample rate [Hz] (physics rate, 2 kHz).
        n_ch: Number of channels (4: thumb, index, middle, ring; 001 §5.2 footnote 3).
        block: Samples per :meth:`process` call (physics steps per control tick).
    """

    def __init__(self, params: VibrotactileParams, fs: float, n_ch: int = 4, block: int = 2):
        params.validate(fs)
        self.params = params
        self.fs = float(fs)
        self.n_ch = n_ch
        self.block = block
        self.sos, self.bp_start = design_sos(params, fs)
        s = 2 * self.sos.shape[0]
        M = lifted_block_matrix(self.sos, block)  # [y; x'] = M [x; u]
        self._M = np.vstack([M[block:], params.overall_gain * M[:block]])  # [x'; g y]
        self._k = 0  # index of the buffers holding the current state
        self._bufs = (np.zeros((s + block, n_ch)), np.zeros((s + block, n_ch)))
        self._io = (self._bufs[0][s:], self._bufs[1][s:])  # their rows u, resp. g y
        # [v^2 of the block, oldest sample first; ms] ((block + 1), n_ch) [V^2], and weights
        # w with ms' = w . [v^2; ms] (exponential window: w = (1 - b) b^(block-1..0), b^block)
        self._sq = (np.zeros((block + 1, n_ch)), np.zeros((block + 1, n_ch)))
        self._sq_v = (self._sq[0][:block], self._sq[1][:block])
        self._ms = (self._sq[0][block], self._sq[1][block])
        beta = math.exp(-1.0 / (params.rms_window * fs))
        self._rms_w = np.append((1.0 - beta) * beta ** np.arange(block - 1, -1, -1), beta**block)
        self._accel_hi = np.full((block, n_ch), ACCEL_LIMIT)
        self._accel_lo = -self._accel_hi
        # Drive voltage, stored sample-major so the clamp writes it straight from g y;
        # ``voltage`` is its transposed view (not C-contiguous; copies of it are).
        self._v = np.zeros((block, n_ch))
        self.voltage = self._v.T  # last block of drive voltage (n_ch, block) [V]
        self.set_mask(np.ones(n_ch))

    def set_mask(self, mask: np.ndarray) -> None:
        """Which motors are driven: 1.0 driven, 0.0 off (n_ch,); off motors get 0 V while
        their filters keep running."""
        hi = self.params.v_max * np.asarray(mask, float).reshape(1, self.n_ch)
        self._hi = np.repeat(hi, self.block, axis=0)  # (block, n_ch), like g y
        self._lo = -self._hi

    def reset(self) -> None:
        for b in self._bufs + self._sq:
            b[:] = 0.0
        self._v[:] = 0.0

    @property
    def rms(self) -> np.ndarray:
        """Running RMS of each channel's drive voltage (n_ch,) [V] (exponential window
        ``rms_window``)."""
        return np.sqrt(self._ms[self._k])

    def process(self, accel_x: np.ndarray) -> np.ndarray:
        """Filter one block; returns the drive voltage (n_ch, block) [V], |v| <= v_max (0 for
        masked channels). The returned array is reused by the next call.

        Args:
            accel_x: Tangential accelerations (n_ch, block) [m/s^2], finite (clipped to
                +-ACCEL_LIMIT).
        """
        k = self._k
        self._k = j = 1 - k
        u, v = self._io[k], self._v
        # np.maximum then np.minimum is np.clip's arithmetic, without its wrapper
        np.maximum(accel_x.T, self._accel_lo, out=u)
        np.minimum(u, self._accel_hi, out=u)
        np.dot(self._M, self._bufs[k], out=self._bufs[j])  # np.matmul costs ~0.3 us more
        np.maximum(self._io[j], self._lo, out=v)
        np.minimum(v, self._hi, out=v)
        np.multiply(v, v, out=self._sq_v[k])
        np.dot(self._rms_w, self._sq[k], out=self._ms[j])
        return self.voltage


class ErmMotor:
    """Eccentric-rotating-mass vibration motor driven by the running RMS drive voltage.

    Speed (vibration frequency) rises linearly above the start voltage, through the 001 §5.3
    point (0.884 V -> 120 Hz); amplitude is centripetal, ~ f^2 (our choice, the usual ERM
    model):

        f = f_ref (V - V_start) / (V_ref - V_start)   for V > V_start, else 0   [Hz]
        a = a_ref (f / f_ref)^2                                                  [g]
    """

    def __init__(self, params: VibrotactileParams):
        self.params = params
        self._k = params.motor_f_ref / (params.motor_v_ref - params.motor_v_start)

    def frequency(self, v_rms: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Vibration frequency (n,) [Hz] for RMS drive voltages (n,) [V]."""
        np.subtract(v_rms, self.params.motor_v_start, out=out)
        np.maximum(out, 0.0, out=out)
        out *= self._k
        return out

    def amplitude(self, freq: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Vibration amplitude (n,) [g] at frequencies (n,) [Hz]."""
        np.multiply(freq, 1.0 / self.params.motor_f_ref, out=out)
        out *= out
        out *= self.params.motor_a_ref
        return out
