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
from collections.abc import Callable, Mapping, Sequence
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


class _Motion:
    """The estimator of one protocol segment (``slide``, ``twist``): started once the arm's
    set-point (`setpoint` of the plant) first differs from its value at the segment's start
    (the press before the motion only lowers or holds it), fed while the segment runs and
    stopped after it."""

    def __init__(
        self, segment: str, setpoint: Callable[[Plant], np.ndarray],
        params: FrictionEstimationParams,
    ) -> None:  # fmt: skip
        self.segment = segment
        self.setpoint = setpoint
        self.estimator = FrictionEstimator(params)
        self._press: np.ndarray | None = None
        self.moving = False
        """The set-point has moved: the estimator runs (or ran)."""

    def update(self, plant: Plant, contacts: Mapping[str, TipContact], dt: float) -> None:
        if plant.segment_active != self.segment:
            if self.moving:
                self.estimator.stop()
            return
        x = self.setpoint(plant)
        if self._press is None:
            self._press = x.copy()
        elif not self.moving and not np.array_equal(x, self._press):
            self.moving = True
            self.estimator.start()
        if self.moving:
            self.estimator.update(contacts, dt)


class FrictionRun:
    """The estimator of one ``friction`` protocol run, fed every control tick.

    Args:
        fingers: The hand's F/T fingertips (SoftHand: thumb, middle); the estimate is the
            one of the finger that slid (most samples with ||F_n|| >= 1 N in its window).
        control_dt: Control period [s] (the estimator's sample interval).
    """

    def __init__(self, fingers: Sequence[str], control_dt: float) -> None:
        self.params = FrictionEstimationParams(fingers=tuple(fingers))
        self.control_dt = control_dt
        self.drag = _Motion("slide", lambda plant: plant.target.p[:2], self.params)
        """mu_T: the drag (the set-point moves horizontally)."""
        self.twist = _Motion("twist", lambda plant: plant.target.R, self.params)
        """mu_R: the twist (the set-point turns)."""

    def update(self, plant: Plant, contacts: Mapping[str, TipContact]) -> None:
        """One control tick: `contacts` are the tick's ``ControlFrame.tip_contact`` (read only
        while the drag or the twist runs, so the other ticks do not evaluate them)."""
        self.drag.update(plant, contacts, self.control_dt)
        self.twist.update(plant, contacts, self.control_dt)

    def result(self, plant: Plant) -> dict[str, Any]:
        """The ``friction_estimate`` event body: the estimate of the finger that slid against
        the model's mu of the object's surface; ``reason`` set (and the estimates None) when
        the drag never started or too few samples carried the minimum normal force."""
        est: FrictionEstimate = self.drag.estimator.estimate()
        if not self.drag.moving:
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
        tw: FrictionEstimate = self.twist.estimator.estimate()
        if self.twist.moving and tw.valid and tw.rotational:
            mu_r_true = body["mu_r_true"]
            body.update(
                mu_r=_r(tw.mu_r, 6),
                rotational=True,
                error_mu_r=None if mu_r_true is None else _r(tw.mu_r - mu_r_true, 6),
            )
        return body
