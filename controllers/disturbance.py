"""Hand disturbance model (001 eq 9; 000 eq 8) and its least-squares identification.

All torques are at the motor's output shaft (the spool) in [Nm], angles in [rad] of the encoder
(see ``docs/model.md``, units convention). 001 eq 9::

    tau_model = (1 + n_s1) K_te (q - q_o) + D_1 qd      closing (qd > 0)
                (1 - n_s2) K_te (q - q_o) + D_2 qd      opening (qd < 0)

The elastic torque of the SoftHand grows faster than linearly with closure (each finger joint
that reaches its limit stiffens the tendon path), so K_te is generalised here to a continuous
piecewise-linear function of q with breakpoints ``knots``; with no knots it is eq 9 exactly. A
constant Coulomb torque per direction (``c_close`` > 0, ``c_open`` < 0) completes the
"direction-dependent Coulomb + viscous friction". Per direction the model is linear in its
parameters, so it is identified by ordinary least squares from constant-velocity sweeps
(001 §4), separately for closing and opening.

Only the products (1 + n_s1) K_te and (1 - n_s2) K_te are identifiable from motor current and
position: ``k_close``/``k_open`` store them per segment. Between the two directions the model
is blended smoothly, ``w = (1 + tanh(qd / v_smooth)) / 2``, so it stays continuous at rest.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from controllers.errors import ParameterError, check_range


def _finite(name: str, v: float, lo: float = -math.inf, hi: float = math.inf) -> None:
    check_range(name, v, lo, hi)


@dataclass(frozen=True)
class DisturbanceParams:
    """Piecewise disturbance model of the hand (001 eq 9), output side.

    Attributes:
        q_o: Motor angle at rest, hand open, in [rad] (001 eq 8-9: q_o).
        knots: Increasing breakpoints > q_o of the elastic slope in [rad]; empty = eq 9.
        k_close: Elastic slope (1 + n_s1) K_te per segment while closing in [Nm/rad]
            (len(knots) + 1 values, segment 0 starts at q_o).
        k_open: Elastic slope (1 - n_s2) K_te per segment while opening in [Nm/rad].
        c_close: Constant torque while closing in [Nm]: the Coulomb term (opposes motion, so
            physically >= 0) plus any elastic offset at q_o the fit absorbs.
        c_open: Constant torque while opening in [Nm] (Coulomb: physically <= 0).
        d_close: Viscous coefficient D_1 while closing in [Nm s/rad].
        d_open: Viscous coefficient D_2 while opening in [Nm s/rad].
        v_smooth: Velocity scale of the closing/opening blend in [rad/s].
    """

    q_o: float = 0.0
    knots: tuple[float, ...] = ()
    k_close: tuple[float, ...] = (0.0,)
    k_open: tuple[float, ...] = (0.0,)
    c_close: float = 0.0
    c_open: float = 0.0
    d_close: float = 0.0
    d_open: float = 0.0
    v_smooth: float = 0.2

    def validate(self) -> None:
        _finite("q_o", self.q_o, -10.0, 10.0)
        prev = self.q_o
        for i, b in enumerate(self.knots):
            _finite(f"knots[{i}]", b, prev + 1e-6, 100.0)
            prev = b
        n = len(self.knots) + 1
        for name in ("k_close", "k_open"):
            ks = getattr(self, name)
            if len(ks) != n:
                raise ParameterError(
                    f"{name} must have len(knots) + 1 = {n} slopes [Nm/rad], got {len(ks)}"
                )
            for i, k in enumerate(ks):
                _finite(f"{name}[{i}]", k, -100.0, 100.0)
        _finite("c_close", self.c_close, -10.0, 10.0)
        _finite("c_open", self.c_open, -10.0, 10.0)
        _finite("d_close", self.d_close, 0.0, 10.0)
        _finite("d_open", self.d_open, 0.0, 10.0)
        _finite("v_smooth", self.v_smooth, 1e-4, 10.0)

    @classmethod
    def eq9(
        cls,
        k_te: float,
        q_o: float,
        n_s1: float,
        n_s2: float,
        d_1: float,
        d_2: float,
        coulomb: float = 0.0,
    ) -> DisturbanceParams:
        """The model of 001 eq 9 from its own parameters (K_te [Nm/rad], q_o [rad], n_s [-],
        D [Nm s/rad]) plus an optional constant Coulomb torque [Nm]."""
        p = cls(
            q_o=q_o,
            k_close=((1.0 + n_s1) * k_te,),
            k_open=((1.0 - n_s2) * k_te,),
            c_close=abs(coulomb),
            c_open=-abs(coulomb),
            d_close=d_1,
            d_open=d_2,
        )
        p.validate()
        return p

    @property
    def coulomb_ratio(self) -> float:
        """(1 + n_s1) / (1 - n_s2) [-]: closing over opening elastic slope (first segment)."""
        return self.k_close[0] / self.k_open[0] if self.k_open[0] else math.inf

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=2)

    @classmethod
    def from_json(cls, text: str) -> DisturbanceParams:
        try:
            raw = json.loads(text)
            raw["knots"] = tuple(raw.get("knots", ()))
            raw["k_close"] = tuple(raw["k_close"])
            raw["k_open"] = tuple(raw["k_open"])
            p = cls(**raw)
        except (ValueError, KeyError, TypeError) as exc:
            raise ParameterError(f"disturbance parameters: invalid JSON ({exc})") from exc
        p.validate()
        return p


def save_disturbance(params: DisturbanceParams, path: str | Path) -> None:
    """Write `params` as JSON to `path` (validated first)."""
    params.validate()
    Path(path).write_text(params.to_json() + "\n", encoding="utf-8")


def load_disturbance(path: str | Path) -> DisturbanceParams:
    """Read and validate parameters written by :func:`save_disturbance`."""
    return DisturbanceParams.from_json(Path(path).read_text(encoding="utf-8"))


class DisturbanceModel:
    """Fast scalar evaluation of :class:`DisturbanceParams` (no allocation per call)."""

    def __init__(self, params: DisturbanceParams | None = None) -> None:
        self.params = params or DisturbanceParams()
        self.params.validate()
        p = self.params
        self._edges = (p.q_o, *p.knots)
        self._kc = tuple(float(k) for k in p.k_close)
        self._ko = tuple(float(k) for k in p.k_open)

    def elastic(self, q: float) -> tuple[float, float]:
        """Elastic torques (closing, opening) [Nm] at angle `q` [rad]."""
        e = self._edges
        tc = to = 0.0
        n = len(e)
        for i in range(n):
            lo = e[i]
            if q <= lo:
                break
            span = (q if i == n - 1 or q < e[i + 1] else e[i + 1]) - lo
            tc += self._kc[i] * span
            to += self._ko[i] * span
        return tc, to

    def torque(self, q: float, qd: float) -> float:
        """tau_model [Nm] at angle `q` [rad] and velocity `qd` [rad/s] (blended directions)."""
        p = self.params
        tc, to = self.elastic(q)
        closing = tc + p.c_close + p.d_close * qd
        opening = to + p.c_open + p.d_open * qd
        w = 0.5 * (1.0 + math.tanh(qd / p.v_smooth))
        return w * closing + (1.0 - w) * opening


# --------------------------------------------------------------------------- identification
@dataclass(frozen=True)
class DirectionFit:
    """Fit quality of one direction.

    Attributes:
        samples: Samples used [-].
        r2: Coefficient of determination of the torque fit [-].
        rms: RMS torque residual in [Nm].
    """

    samples: int
    r2: float
    rms: float


@dataclass(frozen=True)
class DisturbanceFit:
    """Identified parameters and fit quality per direction."""

    params: DisturbanceParams
    close: DirectionFit
    open: DirectionFit


def segment_basis(q: np.ndarray, q_o: float, knots: tuple[float, ...]) -> np.ndarray:
    """Regressors (n, len(knots) + 1): travel [rad] within each elastic segment at `q`."""
    q = np.asarray(q, dtype=float)
    edges = np.array([q_o, *knots, np.inf])
    return np.clip(q[:, None] - edges[None, :-1], 0.0, np.diff(edges)[None, :])


def fit_disturbance(
    q: np.ndarray,
    qd: np.ndarray,
    tau: np.ndarray,
    q_o: float = 0.0,
    knots: tuple[float, ...] = (),
    min_speed: float = 0.1,
    v_smooth: float = 0.2,
) -> DisturbanceFit:
    """Least-squares fit of 001 eq 9 (piecewise elastic slope, Coulomb, viscous) per direction.

    Args:
        q: Motor angles (n,) [rad] from quasi-static constant-velocity sweeps.
        qd: Motor velocities (n,) [rad/s]; several sweep speeds separate D from the Coulomb term.
        tau: Motor torque (n,) [Nm], output side (torque_per_amp * current).
        q_o: Rest angle [rad].
        knots: Breakpoints of the elastic slope [rad].
        min_speed: Samples slower than this [rad/s] are excluded (direction undefined).
        v_smooth: Blend scale stored in the result [rad/s].
    """
    q, qd, tau = (np.asarray(a, dtype=float).ravel() for a in (q, qd, tau))
    if not (q.shape == qd.shape == tau.shape) or q.size < 10:
        raise ParameterError(
            f"q, qd, tau must be equal-length 1-D arrays with >= 10 samples, got "
            f"{q.shape}, {qd.shape}, {tau.shape}"
        )
    if not (np.isfinite(q).all() and np.isfinite(qd).all() and np.isfinite(tau).all()):
        raise ParameterError("q, qd, tau must be finite")
    fits = {}
    coefs = {}
    for name, mask in (("close", qd > min_speed), ("open", qd < -min_speed)):
        n_par = len(knots) + 3
        if mask.sum() < 2 * n_par:
            raise ParameterError(
                f"{name}: need >= {2 * n_par} samples with |qd| > min_speed={min_speed} rad/s, "
                f"got {int(mask.sum())}"
            )
        X = np.column_stack([segment_basis(q[mask], q_o, knots), np.ones(mask.sum()), qd[mask]])
        y = tau[mask]
        beta, *_ = np.linalg.lstsq(X, y, rcond=None)
        res = y - X @ beta
        ss = float(np.sum((y - y.mean()) ** 2))
        fits[name] = DirectionFit(
            int(mask.sum()),
            1.0 - float(res @ res) / ss if ss > 0 else 0.0,
            float(np.sqrt(np.mean(res**2))),
        )
        coefs[name] = beta
    nk = len(knots) + 1
    bc, bo = coefs["close"], coefs["open"]
    params = DisturbanceParams(
        q_o=q_o,
        knots=tuple(float(k) for k in knots),
        k_close=tuple(float(v) for v in bc[:nk]),
        k_open=tuple(float(v) for v in bo[:nk]),
        c_close=float(bc[nk]),
        c_open=float(bo[nk]),
        d_close=max(float(bc[nk + 1]), 0.0),
        d_open=max(float(bo[nk + 1]), 0.0),
        v_smooth=v_smooth,
    )
    params.validate()
    return DisturbanceFit(params, fits["close"], fits["open"])
