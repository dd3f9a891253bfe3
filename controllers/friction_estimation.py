"""Friction estimation in the Slide phase (000 §III-B1; REFERENCE §F).

The arm drags a ThimbleSense fingertip over the object's surface; the peaks of::

    ||F_t|| / ||F_n||   ->  mu_T   [-]   translational friction coefficient
    ||tau|| / ||F_n||   ->  mu_R   [m]   rotational (torsional) friction coefficient

within the first ``window`` = 600 ms of sliding are taken as the object's static friction
coefficients (000: "the peak values ... within the first 600 milliseconds of the Slide phase
are detected and assumed as the object's translational and rotational friction coefficient").

Our choices, each documented on its field:

* **Normal-force gate.** A ratio over a vanishing normal force is noise (F_n ~ 0 before the
  tip touches, or when it bounces): only samples with ||F_n|| >= ``min_normal_force`` enter
  the peaks, and the 600 ms window of a finger opens at its first gated sample after
  :meth:`FrictionEstimator.start`, so a slide that starts in the air still gets its full
  window of contact.
* **Smoothing.** F_n, ||F_t|| and |tau| are low-passed (first order, time constant
  ``filter_time``) before the ratio: the peak of a noisy ratio is biased upwards by about
  three standard deviations of its noise, while the filter's lag lowers a sharp breakaway
  peak; 0 gives the raw peak of the paper.
* **Validity.** An estimate needs ``min_samples`` gated samples in its window. A slide that
  only translates leaves tau ~ 0: its mu_R is then a lower bound, not the torsional limit
  (000 slid the sensor "along both translational and rotational directions"), and the
  estimate says so (``rotational`` False when the peak torsion is below ``min_torsion``);
  feeding such a mu_R to eq 2 would turn torque noise into slip.

Each sensed finger is tracked separately; :meth:`FrictionEstimator.estimate` reports the finger
that slid (the one with the most gated samples) unless a finger is named.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from controllers.errors import ParameterError, check_range
from controllers.slippage import SENSED_FINGERS, TipContact


@dataclass(frozen=True)
class FrictionEstimationParams:
    """Window, gate and smoothing of the Slide-phase estimate.

    Attributes:
        window: Length of the analysed start of sliding [s] (000 §III-B1: 0.6).
        min_normal_force: Samples with a (smoothed) normal force below this are ignored [N]
            (our choice 1 N: a fifth of the 5 N slide force, where the plant's F/T
            contact-sensing error of 0.03 N + 2 % moves the ratio by < 0.03).
        filter_time: Time constant of the first-order low-pass on F_n, ||F_t|| and |tau| [s]
            (our choice 1 ms: it lowers a breakaway peak by about slope x filter_time, < 0.01
            for a peak reached in 150 ms, and the noise bias of the peak by sqrt(2); raise it
            for noisy sensors; 0 = the raw peak of 000).
        min_samples: Gated samples needed in the window for a valid estimate [-] (our
            choice 50, i.e. 50 ms at 1 kHz).
        min_torsion: Peak |tau| in the window below which the slide did not twist the
            contact and mu_R is only a lower bound [Nm] (our choice 1 mNm: a fifth of the
            torsion limit at 5 N for mu_R = 1 mm, the low end for a fingertip pad).
        fingers: Sensed fingers (000 §III-A: thumb and middle).
    """

    window: float = 0.6
    min_normal_force: float = 1.0
    filter_time: float = 0.001
    min_samples: int = 50
    min_torsion: float = 0.001
    fingers: tuple[str, ...] = SENSED_FINGERS

    def validate(self) -> None:
        check_range("window", self.window, 1e-3, 10.0, "s")
        check_range("min_normal_force", self.min_normal_force, 1e-3, 50.0, "N")
        check_range("filter_time", self.filter_time, 0.0, 1.0, "s")
        check_range("min_samples", self.min_samples, 1, 1_000_000)
        check_range("min_torsion", self.min_torsion, 0.0, 1.0, "Nm")
        if not isinstance(self.min_samples, int):
            raise ParameterError(f"min_samples must be an integer, got {self.min_samples!r}")
        if not self.fingers or len(set(self.fingers)) != len(self.fingers):
            raise ParameterError(f"fingers must name distinct fingers, got {self.fingers!r}")


@dataclass(frozen=True)
class FrictionEstimate:
    """Result of one slide for one finger.

    Attributes:
        finger: The finger whose window this is.
        mu_t: Peak ||F_t|| / ||F_n|| in the window [-] (NaN without gated samples).
        mu_r: Peak |tau| / ||F_n|| in the window [m] (NaN without gated samples).
        samples: Gated samples in the window [-].
        valid: ``samples >= min_samples``.
        t_peak_t: Time of the mu_T peak after the window opened [s] (NaN if none).
        t_peak_r: Time of the mu_R peak after the window opened [s] (NaN if none).
        complete: The window has closed (its full length was observed).
        torsion: Peak smoothed |tau| in the window [Nm] (0 without gated samples).
        rotational: ``torsion >= min_torsion``: the slide twisted the contact, so mu_R is
            the torsional limit; otherwise it is only a lower bound (keep a prior mu_R).
    """

    finger: str
    mu_t: float
    mu_r: float
    samples: int
    valid: bool
    t_peak_t: float
    t_peak_r: float
    complete: bool
    torsion: float = 0.0
    rotational: bool = False


class _FingerWindow:
    """Smoothing state and running peaks of one finger."""

    __slots__ = (
        "fn",
        "ft",
        "tau",
        "primed",
        "t",
        "open",
        "n",
        "mu_t",
        "mu_r",
        "tp_t",
        "tp_r",
        "tau_max",
    )

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        self.fn = self.ft = self.tau = 0.0
        self.primed = False  # filter initialised with the first sample
        self.t = 0.0  # time since the window opened [s]
        self.open = False
        self.n = 0
        self.mu_t = self.mu_r = -1.0
        self.tp_t = self.tp_r = math.nan
        self.tau_max = 0.0


class FrictionEstimator:
    """Streaming Slide-phase estimator: call :meth:`start` when the slide begins, then
    :meth:`update` every sample; read :meth:`estimate` at any time (final once ``done``).

    Args:
        params: Window, gate, smoothing (validated).
    """

    def __init__(self, params: FrictionEstimationParams | None = None) -> None:
        self.params = params or FrictionEstimationParams()
        self.params.validate()
        self._w = {f: _FingerWindow() for f in self.params.fingers}
        self.running = False

    def start(self) -> None:
        """Begin a slide: forget earlier peaks; each finger's window opens at its first
        gated sample."""
        for w in self._w.values():
            w.clear()
        self.running = True

    def stop(self) -> None:
        """End the slide early (the peaks so far stay readable)."""
        self.running = False

    @property
    def done(self) -> bool:
        """True when every finger whose window opened has observed the full window and at
        least one has (False before :meth:`start` and while any open window runs)."""
        p = self.params.window
        opened = [w for w in self._w.values() if w.open]
        return bool(opened) and all(w.t >= p for w in opened)

    def update(self, contacts: Mapping[str, TipContact], dt: float) -> None:
        """Add one sample per finger taken `dt` [s] after the previous one (fingers absent
        from `contacts` or with non-finite values are skipped for this sample)."""
        if not self.running:
            return
        if not (math.isfinite(dt) and dt > 0.0):
            raise ParameterError(f"dt must be finite and > 0 s, got {dt!r}")
        p = self.params
        a = math.exp(-dt / p.filter_time) if p.filter_time > 0.0 else 0.0
        for f, w in self._w.items():
            c = contacts.get(f)
            if c is None:
                continue
            fn, ft, tau = abs(c.fn), abs(c.ft), abs(c.tau)
            if not math.isfinite(fn + ft + tau):
                continue
            if w.primed:
                w.fn = a * w.fn + (1.0 - a) * fn
                w.ft = a * w.ft + (1.0 - a) * ft
                w.tau = a * w.tau + (1.0 - a) * tau
            else:
                w.fn, w.ft, w.tau, w.primed = fn, ft, tau, True
            gated = w.fn >= p.min_normal_force
            if w.open:
                w.t += dt
            elif gated:
                w.open = True  # first gated sample: t = 0
            if not (w.open and gated and w.t < p.window):
                continue
            w.n += 1
            r_t = w.ft / w.fn
            r_r = w.tau / w.fn
            if r_t > w.mu_t:
                w.mu_t, w.tp_t = r_t, w.t
            if r_r > w.mu_r:
                w.mu_r, w.tp_r = r_r, w.t
            if w.tau > w.tau_max:
                w.tau_max = w.tau

    def estimate(self, finger: str | None = None) -> FrictionEstimate:
        """The estimate of `finger`, or of the finger with the most gated samples (the one
        that slid; the first sensed finger when none touched)."""
        if finger is None:
            finger = max(self._w, key=lambda f: self._w[f].n)
        elif finger not in self._w:
            raise ParameterError(f"finger must be one of {tuple(self._w)}, got {finger!r}")
        w = self._w[finger]
        has = w.n > 0
        return FrictionEstimate(
            finger=finger,
            mu_t=w.mu_t if has else math.nan,
            mu_r=w.mu_r if has else math.nan,
            samples=w.n,
            valid=w.n >= self.params.min_samples,
            t_peak_t=w.tp_t,
            t_peak_r=w.tp_r,
            complete=w.open and w.t >= self.params.window,
            torsion=w.tau_max,
            rotational=w.tau_max >= self.params.min_torsion,
        )


def estimate_friction(
    fn: np.ndarray,
    ft: np.ndarray,
    tau: np.ndarray,
    dt: float,
    params: FrictionEstimationParams | None = None,
) -> FrictionEstimate:
    """Offline estimate from one finger's slide recording: `fn`, `ft` (n,) [N], `tau` (n,)
    [Nm], sampled every `dt` [s] from the start of the slide. Same algorithm as the stream."""
    fn, ft, tau = (np.asarray(a, dtype=float).ravel() for a in (fn, ft, tau))
    if not (fn.shape == ft.shape == tau.shape):
        raise ParameterError(
            f"fn, ft, tau must have equal lengths, got {fn.shape}, {ft.shape}, {tau.shape}"
        )
    p = params or FrictionEstimationParams(fingers=("tip",))
    est = FrictionEstimator(p)
    est.start()
    finger = p.fingers[0]
    for i in range(fn.size):
        est.update({finger: TipContact(float(fn[i]), float(ft[i]), float(tau[i]))}, dt)
    return est.estimate(finger)
