"""The engine's "slide to estimate friction" (000 §III-B1): protocol ``friction``.

The protocol is the arm's ``touch`` -> ``hold`` 1 s -> ``slide`` (the ``slide`` protocol's
segments) -> ``twist`` (``wire.commands.PROTOCOLS``): 000 moved the ThimbleSense "along both
translational and rotational directions". While it runs, :class:`FrictionRun` feeds the
session's own control frames (``ControlFrame.tip_contact`` of the hand's F/T fingertips:
||F_n||, ||F_t||, torsion) to two ``controllers.friction_estimation.FrictionEstimator``:

* mu_T from the drag, started when the slide's set-point starts to move horizontally (the
  press before it only lowers it), so its 600 ms window covers the start of sliding;
* mu_R from the twist, started when the twist's set-point starts to turn (its press before
  it holds still), the peak of ||tau||/||F_n|| in its first 600 ms.

When the protocol ends, :meth:`FrictionRun.result` gives the ``friction_estimate`` event body
(docs/protocol.md) against the model's own friction of the object (``mu_true`` [-] and
``mu_r_true`` [m], the geoms' sliding and torsional coefficients; ground truth, read for the
report only).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from controllers.friction_estimation import (
    FrictionEstimate,
    FrictionEstimationParams,
    FrictionEstimator,
)
from controllers.interfaces import TipContact
from sim.plant import Plant
from sim.slip_adapter import true_friction

#: The protocol's name in ``wire.commands.PROTOCOLS``.
PROTOCOL = "friction"
#: ``reason`` of an estimate a hand without fingertip F/T sensors cannot make.
NO_FT = "the hand has no fingertip F/T sensor"
#: ``reason`` when no F/T tip pressed the surface with the estimator's minimum normal force.
NO_CONTACT = "no tip contact"


def _r(x: float, nd: int = 4) -> float | None:
    return round(float(x), nd) if math.isfinite(x) else None


def no_estimate(plant: Plant, reason: str) -> dict[str, Any]:
    """The ``friction_estimate`` body of a run that gives no estimate (``reason`` says why)."""
    spec = plant.monitor.spec
    mu, mu_r = true_friction(plant) if spec is not None else (math.nan, math.nan)
    return {
        "object": spec.name if spec is not None else "none",
        "surface": spec.surface if spec is not None else "none",
        "mu_true": _r(mu),
        "mu_r_true": _r(mu_r, 6),
        "mu_t": None,
        "mu_r": None,
        "error": None,
        "error_mu_r": None,
        "fingers": [],
        "rotational": False,
        "samples": 0,
        "reason": reason,
    }


class FrictionRun:
    """The estimator of one ``friction`` protocol run, fed every control tick.

    Args:
        fingers: The hand's F/T fingertips (SoftHand: thumb, middle); the estimate is the
            one of the finger that slid (most samples with ||F_n|| >= 1 N in its window).
        control_dt: Control period [s] (the estimator's sample interval).
    """

    def __init__(self, fingers: Sequence[str], control_dt: float) -> None:
        self.params = FrictionEstimationParams(fingers=tuple(fingers))
        self.estimator = FrictionEstimator(self.params)
        """mu_T: the drag's estimator."""
        self.twist_estimator = FrictionEstimator(self.params)
        """mu_R: the twist's estimator."""
        self.control_dt = control_dt
        self._press_xy: np.ndarray | None = None
        self._press_R: np.ndarray | None = None
        self.dragging = False
        self.twisting = False

    def update(self, plant: Plant, contacts: Mapping[str, TipContact]) -> None:
        """One control tick: `contacts` are the tick's ``ControlFrame.tip_contact`` (read only
        while the drag or the twist runs, so the other ticks do not evaluate them)."""
        seg = plant.segment_active
        if seg != "slide" and self.dragging:
            self.estimator.stop()
        if seg != "twist" and self.twisting:
            self.twist_estimator.stop()
        if seg == "slide":
            xy = plant.target.p[:2]
            if self._press_xy is None:
                self._press_xy = xy.copy()
            elif not self.dragging and not np.array_equal(xy, self._press_xy):
                self.dragging = True
                self.estimator.start()
            if self.dragging:
                self.estimator.update(contacts, self.control_dt)
        elif seg == "twist":
            R = plant.target.R
            if self._press_R is None:
                self._press_R = R.copy()
            elif not self.twisting and not np.array_equal(R, self._press_R):
                self.twisting = True
                self.twist_estimator.start()
            if self.twisting:
                self.twist_estimator.update(contacts, self.control_dt)

    def result(self, plant: Plant) -> dict[str, Any]:
        """The ``friction_estimate`` event body: the estimate of the finger that slid against
        the model's mu of the object's surface; ``reason`` set (and the estimates None) when
        the drag never started or too few samples carried the minimum normal force."""
        est: FrictionEstimate = self.estimator.estimate()
        if not self.dragging:
            return no_estimate(plant, "the slide's drag did not start")
        if est.samples == 0:
            return no_estimate(plant, NO_CONTACT)
        body = no_estimate(plant, "")
        body.update(fingers=[est.finger], samples=est.samples, rotational=est.rotational)
        if not est.valid:
            n = self.params.min_samples
            body["reason"] = f"{NO_CONTACT}: {est.samples} samples over 1 N, {n} needed"
            return body
        mu_true = body["mu_true"]
        body.update(
            mu_t=_r(est.mu_t),
            mu_r=_r(est.mu_r, 6),
            error=None if mu_true is None else _r(est.mu_t - mu_true),
            reason=None,
        )
        tw: FrictionEstimate = self.twist_estimator.estimate()
        if self.twisting and tw.valid and tw.rotational:
            mu_r_true = body["mu_r_true"]
            body.update(
                mu_r=_r(tw.mu_r, 6),
                rotational=True,
                error_mu_r=None if mu_r_true is None else _r(tw.mu_r - mu_r_true, 6),
            )
        return body
