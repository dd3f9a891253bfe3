"""Slippage index of the sensed fingertips (000 §III-B1, eq 1-3; REFERENCE §F).

A contact does not slip while its wrench stays inside the linearised limit surface of
Howe et al. (000 eq 1)::

    ||F_t|| / mu_T + ||tau|| / mu_R <= ||F_n||

so the slippage index of each sensed finger (000 eq 2: S_1 thumb, S_3 middle) is::

    S_i = (1 + m) (||F_t,i|| / mu_T + ||tau_i|| / mu_R) - ||F_n,i||        [N]

and the reflexes act on the worst case (000 eq 3) ``S_w = max(S_1, S_3, 0)``.

``m`` is the **safety margin** (our addition; m = 0 is eq 2 exactly). In MuJoCo, as on any
Coulomb contact, ||F_t|| cannot exceed mu ||F_n||: with mu_T equal to the true friction, eq 2
reaches 0 only at the sliding limit and never turns positive, so a reflex would act only once
the object is already sliding. With m > 0 the index turns positive when the contact uses more
than 1 / (1 + m) of its friction, i.e. the reflex keeps the grip force a fraction m above the
slip limit; 000 §II (footnote 2) measured 16-42 % in humans, [1] 10-40 %, so the default is
0.2.

A finger whose normal force is below ``contact_force`` is not touching: its S_i is 0 (eq 2
would read F/T noise as slip).

``limit_surface`` ``linear`` is eq 1 (Howe et al.'s linear approximation, the default);
``elliptic`` uses ``sqrt((||F_t|| / mu_T)^2 + (||tau|| / mu_R)^2)`` instead of the sum: the
elliptic friction cone MuJoCo uses for the plant's condim-4 contacts (docs/model.md), on which
the linear sum reads slip before the contact slides when both loads are present.

Units: forces [N], torsional torque [Nm], mu_T [-], mu_R [m] (torque per unit normal force),
indices [N].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from controllers.errors import ParameterError, check_range
from controllers.interfaces import TipContact

#: Limit surfaces of the friction load (module docstring).
LIMIT_SURFACES: tuple[str, ...] = ("linear", "elliptic")

__all__ = [
    "LIMIT_SURFACES",
    "SENSED_FINGERS",
    "SlippageMonitor",
    "SlippageParams",
    "TipContact",
    "contact_from_force",
    "slippage_index",
    "worst_slippage",
]

#: Fingers that carry a ThimbleSense on the SoftHand, in the order of eq 2 (S_1, S_3).
SENSED_FINGERS: tuple[str, ...] = ("thumb", "middle")


def contact_from_force(force: np.ndarray) -> TipContact:
    """Fallback contact from a fingertip force alone (3,) [N] in the fingertip frame (x along
    the phalanx, z out of the pad; the force the object exerts on the tip, as in
    ``ControlFrame.tip_force``): the normal is taken as the pad normal z, so
    ``fn = max(-f_z, 0)``, ``ft = ||(f_x, f_y)||`` and ``tau = 0``. Exact for a contact on the
    middle of the pad; a contact on the tip's end cap reads part of its normal force as
    tangential. Prefer the intrinsic-contact-sensing values when the frame carries them."""
    fx, fy, fz = float(force[0]), float(force[1]), float(force[2])
    return TipContact(-fz if fz < 0.0 else 0.0, math.hypot(fx, fy), 0.0)


@dataclass(frozen=True)
class SlippageParams:
    """Friction coefficients and gates of the slippage index.

    Attributes:
        mu_t: Static translational friction coefficient mu_T,o [-] (000 eq 1-2; estimated in
            the Slide phase, :mod:`controllers.friction_estimation`). Default 0.55: wood, the
            middle of the three 000 §IV surfaces in ``sim/objects.py``.
        mu_r: Static rotational friction coefficient mu_R,o [m] (torsional torque per unit
            normal force). Default 5 mm: the torsional friction of the plant's object geoms
            (``sim/scene.py``); for a Hertzian disc of radius a, 3 pi mu_T a / 16 gives
            ~1 mm at a = 5 mm, so a real pad may need a smaller value.
        safety_margin: m of the module docstring [-]: the index turns positive above
            1 / (1 + m) of the friction limit. 0 = 000 eq 2 exactly; default 0.2 (000 §II:
            humans keep 16-42 %).
        contact_force: Normal force below which a finger is not in contact and contributes
            S_i = 0 [N] (our choice 0.2 N: the FSR threshold of 002, ~10x the plant's F/T
            contact-sensing error of 0.03 N).
        limit_surface: ``linear`` (000 eq 1) or ``elliptic`` (the simulator's cone).
    """

    mu_t: float = 0.55
    mu_r: float = 0.005
    safety_margin: float = 0.2
    contact_force: float = 0.2
    limit_surface: str = "linear"

    def validate(self) -> None:
        check_range("mu_t", self.mu_t, 0.01, 5.0)
        check_range("mu_r", self.mu_r, 1e-5, 0.1, "m")
        check_range("safety_margin", self.safety_margin, 0.0, 2.0)
        check_range("contact_force", self.contact_force, 0.0, 50.0, "N")
        if self.limit_surface not in LIMIT_SURFACES:
            raise ParameterError(
                f"limit_surface must be one of {LIMIT_SURFACES}, got {self.limit_surface!r}"
            )


def slippage_index(contact: TipContact, params: SlippageParams) -> float:
    """S_i [N] of one finger (000 eq 2 with the safety margin; 0 below ``contact_force``)."""
    fn = abs(contact.fn)
    if fn < params.contact_force:
        return 0.0
    lt = abs(contact.ft) / params.mu_t
    lr = abs(contact.tau) / params.mu_r
    load = lt + lr if params.limit_surface == "linear" else math.sqrt(lt * lt + lr * lr)
    return (1.0 + params.safety_margin) * load - fn


def worst_slippage(indices: Mapping[str, float] | tuple[float, ...]) -> float:
    """S_w = max(S_1, S_3, 0) [N] (000 eq 3) over any number of sensed fingers."""
    values = indices.values() if isinstance(indices, Mapping) else indices
    worst = 0.0
    for s in values:
        if s > worst:
            worst = s
    return worst


class SlippageMonitor:
    """S_i of every sensed finger and S_w, per control tick.

    Args:
        params: Friction coefficients and gates (validated).
        fingers: Sensed fingers (default thumb and middle, 000 §III-A).
    """

    def __init__(
        self, params: SlippageParams | None = None, fingers: tuple[str, ...] = SENSED_FINGERS
    ) -> None:
        if not fingers:
            raise ParameterError("fingers must name at least one sensed finger")
        self.params = params or SlippageParams()
        self.params.validate()
        self.fingers = tuple(fingers)
        self.indices: dict[str, float] = dict.fromkeys(self.fingers, 0.0)
        self.s_w = 0.0
        self.in_contact = False

    def set_params(self, params: SlippageParams) -> None:
        """Swap the coefficients (validated first; nothing changes on ParameterError)."""
        params.validate()
        self.params = params

    def update(self, contacts: Mapping[str, TipContact]) -> float:
        """S_w [N] for this tick's contacts. A sensed finger missing from `contacts` (no
        sensor reading) or with a non-finite reading counts as not touching."""
        p = self.params
        touching = False
        worst = 0.0
        for f in self.fingers:
            c = contacts.get(f)
            s = 0.0
            if c is not None and math.isfinite(c.fn + c.ft + c.tau):
                if abs(c.fn) >= p.contact_force:
                    touching = True
                s = slippage_index(c, p)
            self.indices[f] = s
            if s > worst:
                worst = s
        self.s_w = worst
        self.in_contact = touching
        return worst

    def reset(self) -> None:
        self.indices = dict.fromkeys(self.fingers, 0.0)
        self.s_w = 0.0
        self.in_contact = False
