"""003's EMG pattern recognition (§III-B): the TKEO and its threshold by hand and against the
operator's closed form on a sine, onset of a synthetic burst, waveform length by hand, the
five-class classifier on synthetic six-channel EMG, and refused inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.emg_pattern import (
    CLASSES,
    INCREMENT,
    INTENT_OF_CLASS,
    SEGMENT,
    LdaClassifier,
    OnsetDetector,
    detect_onset,
    tkeo,
    tkeo_threshold,
    waveform_length,
    wl_features,
)
from controllers.errors import ParameterError
from controllers.sensorimotor import POSTURES

FS = 2000.0  # [Hz]


def test_tkeo_by_hand_and_on_a_sine() -> None:
    # Psi(1) = 2^2 - 3 * 1 = 1, Psi(2) = 3^2 - 2 * 2 = 5
    assert tkeo([1.0, 2.0, 3.0, 2.0]).tolist() == [1.0, 5.0]
    # A sin(w n): Psi = A^2 sin^2(w), the same at every sample
    a, w = 0.3, 2 * math.pi * 50 / FS
    x = a * np.sin(w * np.arange(400))
    assert np.allclose(tkeo(x), a * a * math.sin(w) ** 2, rtol=0, atol=1e-15)


def test_eq2_threshold_by_hand() -> None:
    # |Psi| of [1, 2, 3, 2] = [1, 5]: mu 3, sigma 2 -> eta = 3 + 3 * 2 = 9
    assert tkeo_threshold([1.0, 2.0, 3.0, 2.0], 3.0) == pytest.approx(9.0)
    assert tkeo_threshold([0.0, 1.0, 0.0, -1.0, 0.0], 5.0) == pytest.approx(1.0)  # sigma 0


def _burst(seed: int, onset: int = 2000, n: int = 4000) -> np.ndarray:
    """Rest noise 10 uV RMS, then a 0.5 mV RMS contraction from sample `onset` [mV]."""
    rng = np.random.default_rng(seed)
    x = rng.normal(0.0, 0.01, n)
    x[onset:] = rng.normal(0.0, 0.5, n - onset)
    return x


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_onset_of_a_synthetic_burst_within_a_few_samples(seed: int) -> None:
    x = _burst(seed)
    eta = tkeo_threshold(x[:1000], 30.0)  # 0.5 s of rest
    k = detect_onset(x, eta)
    assert k is not None and 2000 <= k <= 2005
    assert detect_onset(x[:2000], eta) is None  # none in the rest part
    det = OnsetDetector(eta)
    first = next(i for i, v in enumerate(x) if det.push(float(v)))
    assert first == k + 1  # the online detector reports sample k when x(k + 1) arrives
    two = detect_onset(x, eta, min_run=2)
    assert two is not None and k <= two <= 2010


def test_waveform_length_and_its_segments_by_hand() -> None:
    assert waveform_length([[0.0, 1.0, 3.0, 2.0]]).tolist() == [4.0]
    x = np.array([[0.0, 1.0, 3.0, 2.0, 2.0, 6.0], [0.0, 0.0, 1.0, 1.0, 0.0, 0.0]])
    # 4-sample segments every 2 samples at 1 kHz: starts 0 and 2
    f = wl_features(x, 1000.0, segment=0.004, increment=0.002)
    assert f.tolist() == [[4.0, 1.0], [5.0, 1.0]]
    assert f[1].tolist() == waveform_length(x[:, 2:6]).tolist()
    assert (SEGMENT, INCREMENT) == (0.25, 0.025)  # 003 §III-B


#: Activation of the six channels of 003 §III-B (extensor pollicis brevis, flexor pollicis
#: longus, extensor indicis, FDS distal, extensor digiti quinti, FDS proximal) per class.
PATTERNS = {
    "rest": (0.02, 0.02, 0.02, 0.02, 0.02, 0.02),
    "open": (0.6, 0.1, 0.7, 0.1, 0.6, 0.1),
    "power": (0.2, 0.6, 0.2, 0.8, 0.1, 0.8),
    "tip": (0.5, 0.7, 0.6, 0.2, 0.05, 0.2),
    "tripod": (0.4, 0.6, 0.5, 0.6, 0.05, 0.3),
}


def _emg(cls: str, seconds: float, rng: np.random.Generator) -> np.ndarray:
    """Six channels of synthetic EMG [mV]: band-limited noise whose RMS is the class's
    activation (+-15 % drift of each channel's gain, as electrodes shift)."""
    n = int(seconds * FS)
    gain = np.array(PATTERNS[cls]) * rng.uniform(0.85, 1.15, 6)
    white = rng.normal(0.0, 1.0, (6, n + 1))
    return gain[:, None] * (white[:, 1:] + white[:, :-1]) / math.sqrt(2.0)


def test_the_classifier_separates_the_five_classes() -> None:
    rng = np.random.default_rng(7)
    train_x, train_y, test_x, test_y = [], [], [], []
    for cls in CLASSES:
        for xs, ys in ((train_x, train_y), (test_x, test_y)):
            f = wl_features(_emg(cls, 2.0, rng), FS)
            xs.append(f)
            ys += [cls] * len(f)
    clf = LdaClassifier().fit(np.vstack(train_x), train_y)
    assert clf.classes == CLASSES
    pred = clf.predict(np.vstack(test_x))
    acc = np.mean([p == t for p, t in zip(pred, test_y, strict=True)])
    assert acc >= 0.95
    assert clf.predict_one(test_x[2][0]) == "power"


def test_every_class_maps_to_an_intent_of_the_sensorimotor_controller() -> None:
    assert set(INTENT_OF_CLASS) == set(CLASSES)
    assert INTENT_OF_CLASS["rest"] is None and INTENT_OF_CLASS["open"] == ("open", None)
    for cls in ("power", "tip", "tripod"):
        action, grasp = INTENT_OF_CLASS[cls]  # type: ignore[misc]
        assert action == "close" and grasp in POSTURES


def test_bad_inputs_are_refused_naming_the_field() -> None:
    with pytest.raises(ParameterError, match="x must be a finite"):
        tkeo([0.0, math.nan, 1.0])
    with pytest.raises(ParameterError, match="at least 3"):
        tkeo([1.0, 2.0])
    with pytest.raises(ParameterError, match=r"j must be finite and in \[0.0, 100.0\]"):
        tkeo_threshold([0.0, 1.0, 0.0], -1.0)
    with pytest.raises(ParameterError, match="x must be finite"):
        OnsetDetector(1.0).push(math.inf)
    with pytest.raises(ParameterError, match="fs"):
        wl_features(np.zeros((2, 100)), 0.0)
    with pytest.raises(ParameterError, match="one segment"):
        wl_features(np.zeros((2, 100)), FS)
    clf = LdaClassifier()
    with pytest.raises(ParameterError, match="not trained"):
        clf.predict(np.zeros((1, 6)))
    with pytest.raises(ParameterError, match="labels must be of"):
        clf.fit(np.zeros((4, 2)), ["rest", "open", "fist", "rest"])
    with pytest.raises(ParameterError, match="at least 2 classes"):
        clf.fit(np.zeros((4, 2)), ["rest"] * 4)
    with pytest.raises(ParameterError, match="features must be a finite"):
        clf.fit(np.full((4, 2), math.nan), ["rest", "open"] * 2)
    clf.fit(np.array([[0.0, 0.0], [0.1, 0.0], [1.0, 1.0], [1.1, 1.0]]), ["rest"] * 2 + ["open"] * 2)
    with pytest.raises(ParameterError, match="need 2 columns"):
        clf.predict(np.zeros((1, 3)))
    with pytest.raises(ParameterError, match="shrinkage"):
        LdaClassifier(shrinkage=2.0)
