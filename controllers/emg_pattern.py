"""EMG pattern recognition of 003 §III-B: TKEO onset detection, waveform-length features and a
five-class grasp classifier (REFERENCE §H).

Pipeline (per EMG channel x, raw samples [mV])::

    onset       Psi(n) = x(n)^2 - x(n+1) x(n-1)                                   (eq 1)
                active when |Psi(n)| > mu + J sigma, mu and sigma of |Psi| at rest  (eq 2)
    features    WL = sum_k |x(k) - x(k-1)| over a 250 ms segment, one per channel, fused
                into one feature vector; segments every 25 ms
    classes     rest ("no motion"), open, power, tip, tripod

003: "the rectified TKEO-processed EMG exceeds the threshold"; we compute mu and sigma of the
same rectified |Psi| over the rest recording (the paper says "the TKEO-processed EMG during the
nonactivated state"; Psi of a rest recording is nearly all positive, so the two agree to a few
percent). Psi(n) needs x(n+1): "the TKEO induces a one-sample time delay in real-time
operation" (:class:`OnsetDetector` reports sample n when x(n+1) arrives).

003 uses "a segment of 250 ms and a window length of 25 ms": we read the segment as the
analysis window of the WL feature and the 25 ms as the increment between overlapping segments
(the usual scheme of myoelectric pattern recognition; the classifier decides every 25 ms).
003's sampling rate reads "200 Hz" next to a 20-500 Hz band-pass: the functions here take the
rate as an argument.

The classifier. 003 uses a one-against-one SVM with an RBF kernel. scikit-learn is not in the
project's dependencies (requirements*.lock) and a kernel SVM needs a quadratic-programming
solver; we use linear discriminant analysis instead (:class:`LdaClassifier`): one pooled
covariance, closed-form training in numpy, the standard baseline of time-domain EMG features
such as WL (Englehart & Hudgins, IEEE TBME 2003; Hargrove et al. 2007 found LDA on time-domain
features on a par with SVMs). It separates classes whose WL vectors differ in their means,
which is what distinct grasp patterns over six forearm channels give.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import linalg

from controllers.errors import ParameterError, check_range

#: The five classes of 003 §III-B, in the order of the classifier's outputs.
CLASSES: tuple[str, ...] = ("rest", "open", "power", "tip", "tripod")
#: What each class asks of a hand controller, as an intent (action, grasp): rest changes
#: nothing (None), open opens, the three grasps close to their posture
#: (``controllers.sensorimotor.POSTURES``).
INTENT_OF_CLASS: dict[str, tuple[str, str | None] | None] = {
    "rest": None,
    "open": ("open", None),
    "power": ("close", "power"),
    "tip": ("close", "tip"),
    "tripod": ("close", "tripod"),
}
#: 003 §III-B: WL segment and increment [s].
SEGMENT, INCREMENT = 0.25, 0.025


def _signal(name: str, x: object, ndim: int) -> np.ndarray:
    """`x` as a finite float array of `ndim` dimensions; ParameterError naming `name`."""
    a = np.asarray(x, dtype=float)
    if a.ndim != ndim or not np.all(np.isfinite(a)):
        shape = "(n,)" if ndim == 1 else "(channels, n)" if ndim == 2 else f"{ndim}-D"
        raise ParameterError(f"{name} must be a finite {shape} array, got shape {a.shape}")
    return a


# --------------------------------------------------------------------------- onset
def tkeo(x: Sequence[float] | np.ndarray) -> np.ndarray:
    """eq 1: Psi(n) = x(n)^2 - x(n+1) x(n-1) of samples `x` (n,) [mV] -> (n - 2,) [mV^2],
    Psi of x[1], ..., x[n-2]."""
    a = _signal("x", x, 1)
    if a.size < 3:
        raise ParameterError(f"x needs at least 3 samples for the TKEO, got {a.size}")
    return a[1:-1] ** 2 - a[2:] * a[:-2]


def tkeo_threshold(rest: Sequence[float] | np.ndarray, j: float) -> float:
    """eq 2: eta = mu + J sigma [mV^2] of |Psi| over a `rest` recording (n,) [mV], multiplier
    `j` [-] in [0, 100]."""
    check_range("j", j, 0.0, 100.0)
    psi = np.abs(tkeo(rest))
    return float(psi.mean() + j * psi.std())


def detect_onset(x: Sequence[float] | np.ndarray, threshold: float, min_run: int = 1) -> int | None:
    """Index into `x` (n,) [mV] of the first sample whose |Psi| exceeds `threshold` [mV^2]
    for `min_run` consecutive samples (1: 003's rule, one sample over), or None."""
    check_range("threshold", threshold, 0.0, math.inf, "mV^2")
    check_range("min_run", min_run, 1, 10_000)
    over = np.abs(tkeo(x)) > threshold
    run = 0
    for k, o in enumerate(over.tolist()):
        run = run + 1 if o else 0
        if run >= min_run:
            return k - min_run + 2  # Psi index k is sample k + 1 of x
    return None


class OnsetDetector:
    """Online eq 1-2 on one channel, one sample late.

    Args:
        threshold: eta [mV^2] (:func:`tkeo_threshold`).
        min_run: Consecutive samples over the threshold that make an onset [-].
    """

    def __init__(self, threshold: float, min_run: int = 1) -> None:
        check_range("threshold", threshold, 0.0, math.inf, "mV^2")
        check_range("min_run", min_run, 1, 10_000)
        self.threshold, self.min_run = float(threshold), int(min_run)
        self.reset()

    def reset(self) -> None:
        self._x1 = self._x0 = math.nan  # x(n), x(n-1)
        self._run = 0
        self.psi = 0.0
        self.active = False

    def push(self, x: float) -> bool:
        """Sample x(n+1) [mV]; True while the muscle is active (|Psi(n)| over the threshold
        for ``min_run`` samples). ParameterError if `x` is not finite (nothing changes)."""
        check_range("x", x, -math.inf, math.inf, "mV")
        x = float(x)
        if self._x0 == self._x0:  # three samples seen
            self.psi = self._x1 * self._x1 - x * self._x0
            self._run = self._run + 1 if abs(self.psi) > self.threshold else 0
            self.active = self._run >= self.min_run
        self._x0, self._x1 = self._x1, x
        return self.active


# --------------------------------------------------------------------------- features
def waveform_length(x: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """WL of each channel of `x` (channels, n) [mV]: sum_k |x(k) - x(k-1)| -> (channels,)
    [mV]."""
    a = _signal("x", x, 2)
    if a.shape[1] < 2:
        raise ParameterError(f"x needs at least 2 samples per channel, got {a.shape[1]}")
    return np.abs(np.diff(a, axis=1)).sum(axis=1)


def wl_features(
    x: Sequence[Sequence[float]] | np.ndarray,
    fs: float,
    segment: float = SEGMENT,
    increment: float = INCREMENT,
) -> np.ndarray:
    """WL feature vectors of `x` (channels, n) [mV] sampled at `fs` [Hz]: one per `segment`
    [s] window, windows every `increment` [s] -> (n_windows, channels) [mV] (003 §III-B:
    250 ms, 25 ms)."""
    check_range("fs", fs, 1.0, 1e6, "Hz")
    check_range("segment", segment, 1e-3, 10.0, "s")
    check_range("increment", increment, 1e-4, 10.0, "s")
    a = _signal("x", x, 2)
    w, s = int(round(segment * fs)), int(round(increment * fs))
    if w < 2 or s < 1:
        raise ParameterError(f"segment and increment must span >= 2 and >= 1 samples at {fs} Hz")
    if a.shape[1] < w:
        raise ParameterError(f"x needs at least one segment of {w} samples, got {a.shape[1]}")
    d = np.abs(np.diff(a, axis=1))  # (channels, n - 1)
    c = np.concatenate([np.zeros((a.shape[0], 1)), np.cumsum(d, axis=1)], axis=1)
    starts = np.arange(0, a.shape[1] - w + 1, s)
    return (c[:, starts + w - 1] - c[:, starts]).T


# --------------------------------------------------------------------------- classifier
class LdaClassifier:
    """Linear discriminant analysis over :data:`CLASSES` (the module docstring says why
    not 003's SVM).

    Discriminant of class k: g_k(f) = f^T S^-1 m_k - m_k^T S^-1 m_k / 2 + ln P_k, m_k the
    class mean, S the pooled within-class covariance shrunk toward its mean variance,
    S = (1 - gamma) S_w + gamma tr(S_w)/d I (a few training windows per class keep S
    invertible).

    Args:
        shrinkage: gamma in [0, 1] [-] (ours: 0.01).
    """

    def __init__(self, shrinkage: float = 0.01) -> None:
        check_range("shrinkage", shrinkage, 0.0, 1.0)
        self.shrinkage = float(shrinkage)
        self.classes: tuple[str, ...] = ()
        self._w = np.zeros((0, 0))
        self._b = np.zeros(0)

    def fit(self, features: np.ndarray, labels: Sequence[str]) -> LdaClassifier:
        """Train on `features` (m, d) [feature units] with one of :data:`CLASSES` per row;
        ParameterError on non-finite features, unknown labels, fewer than 2 classes or a
        class with no sample."""
        f = _signal("features", features, 2)
        labels = list(labels)
        if len(labels) != f.shape[0]:
            raise ParameterError(
                f"labels: need one per feature row ({f.shape[0]}), got {len(labels)}"
            )
        bad = sorted({str(v) for v in labels} - set(CLASSES))
        if bad:
            raise ParameterError(f"labels must be of {list(CLASSES)}, got {bad}")
        classes = tuple(c for c in CLASSES if c in labels)
        if len(classes) < 2:
            raise ParameterError(f"labels: need at least 2 classes, got {list(classes)}")
        if f.shape[0] <= len(classes):
            raise ParameterError(f"features: need more rows than classes ({len(classes)})")
        y = np.array([classes.index(v) for v in labels])
        d = f.shape[1]
        means = np.array([f[y == k].mean(axis=0) for k in range(len(classes))])
        centred = f - means[y]
        s_w = centred.T @ centred / (f.shape[0] - len(classes))
        scale = float(np.trace(s_w)) / d
        s = (1.0 - self.shrinkage) * s_w + self.shrinkage * max(scale, 1e-12) * np.eye(d)
        try:
            w = linalg.solve(s, means.T, assume_a="pos")  # S^-1 m_k, (d, K)
        except linalg.LinAlgError as exc:
            raise ParameterError(
                f"features: singular covariance ({exc}); raise shrinkage"
            ) from None
        prior = np.array([np.mean(y == k) for k in range(len(classes))])
        self._w = w
        self._b = -0.5 * np.einsum("kd,dk->k", means, w) + np.log(prior)
        self.classes = classes
        return self

    def scores(self, features: np.ndarray) -> np.ndarray:
        """Discriminants g_k (m, K) of `features` (m, d) (K = the trained classes)."""
        if not self.classes:
            raise ParameterError("classifier: not trained (call fit first)")
        f = _signal("features", features, 2)
        if f.shape[1] != self._w.shape[0]:
            raise ParameterError(
                f"features: need {self._w.shape[0]} columns (as trained), got {f.shape[1]}"
            )
        return f @ self._w + self._b

    def predict(self, features: np.ndarray) -> list[str]:
        """The class of each row of `features` (m, d)."""
        return [self.classes[k] for k in np.argmax(self.scores(features), axis=1)]

    def predict_one(self, feature: Sequence[float] | np.ndarray) -> str:
        """The class of one feature vector (d,)."""
        return self.predict(_signal("feature", feature, 1)[None, :])[0]
