"""Parameters of the slip-reflex controller (``controllers/slip_reflex.py``): gains with units,
ranges and sources, their declaration table for a registry or a gain panel, and flat-named
replacement for live retuning.

000 gives no gains ("experimentally identified based on the desired reflex speed",
footnote 6); the defaults are derived from this plant's units and measurements
(docs/slip_reflex.md).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from controllers.errors import ParameterError
from controllers.errors import check_range as _check
from controllers.hand_impedance import ImpedanceParams
from controllers.slippage import SlippageParams
from controllers.synergy import SynergyParams

#: Sources of I_FF.
FF_SOURCES: tuple[str, ...] = ("param", "emg")


#: Numeric parameters: name -> (lo, hi, unit, one-line doc). Defaults are the dataclass's.
PARAMETERS: dict[str, tuple[float, float, str, str]] = {
    "i_ff": (0.0, 5.0, "A", "feed-forward grasp current I_FF (source param)"),
    "i_ff_emg_max": (0.0, 5.0, "A", "I_FF at a stiffness synergy K_s = 1 (source emg)"),
    "i_ff_rate": (0.1, 1000.0, "A/s", "largest I_FF change per second"),
    "c_f": (0.0, 10.0, "A/N", "Current reflex gain c_F (000 eq 4)"),
    "c_p": (0.0, 5.0, "rad/N", "Pose reflex gain c_P (000 eq 10)"),
    "k_pose": (5.0, 50.0, "Nm/rad", "constant stiffness K of the Pose reflex"),
    "c_i": (0.0, 5.0, "rad/N", "Impedance reflex pose gain c_I (000 eq 11)"),
    "c_i_bar": (0.0, 100.0, "Nm/rad/N", "Impedance reflex stiffness gain cbar_I (000 eq 11)"),
    "k_impedance": (5.0, 50.0, "Nm/rad", "stiffness K_0 of the Impedance reflex at rest"),
    "k_min": (5.0, 50.0, "Nm/rad", "lower stiffness bound (001 §6)"),
    "k_max": (5.0, 50.0, "Nm/rad", "upper stiffness bound (001 §6)"),
    "dq_max": (0.0, 5.0, "rad", "largest reflex reference excursion dq_d"),
    "qd_margin": (0.0, 10.0, "rad", "while the reflex acts, q_0 follows the closure by <= this"),
    "slip_cutoff": (0.0, 500.0, "Hz", "low-pass of S_w before the reflex; 0 = none (000)"),
    "integral_time": (0.0, 100.0, "s", "0 = proportional law; > 0 integrates c S_w / T_i"),
    "release_time": (0.0, 600.0, "s", "integral law: decay time of the increments; 0 = hold"),
    "settle_speed": (0.0, 10.0, "rad/s", "auto-arm: mean motor speed below this ..."),
    "settle_time": (0.0, 10.0, "s", "... for this long, with a sensed finger in contact"),
    "release_current": (0.0, 5.0, "A", "I_FF target below this: the operator lets go, disarm"),
    "safe_time": (1e-3, 5.0, "s", "time to ramp a released reflex (and I_FF for open) out"),
    "ff_velocity_cutoff": (0.1, 1000.0, "Hz", "low-pass of the reference velocity (tau_ff)"),
}


@dataclass(frozen=True)
class SlipReflexParams:
    """Gains of the reflex controller (flat names are accepted by ``set_params``).

    000 gives no numbers ("experimentally identified based on the desired reflex speed",
    footnote 6). The defaults are derived in docs/slip_reflex.md from this plant: current
    limit 2.165 A (2 Nm), N K_t = 0.924 Nm/A, output stiffness 0.084 K Nm/rad, and, measured
    on the block_tape side grasp, ~4.7 N of middle-tip normal force per ampere and a standing
    S_w that itself grows by ~2.4 N per ampere while the soft fingers wrap (the tips creep at
    their friction limit, docs/model.md "Grasp creep"): c_F a < 1 keeps that loop stable.

    Attributes:
        i_ff: I_FF when ``i_ff_source`` is ``param`` [A] (our choice 0.8: between the
            paper cup's 0.4 A and the mug's 1.5 A of docs/model.md; set per object, 000 §IV
            set it "just enough" for the sandpaper block).
        i_ff_source: ``param`` or ``emg``: I_FF = i_ff_emg_max clip(K_s, 0, 1) with K_s the
            stiffness synergy of the co-contraction FDS + EDC (001 eq 5).
        i_ff_emg_max: I_FF at K_s = 1 [A] (our choice 2.0, below the 2.165 A limit;
            co-contraction 1 gives K_s 0.53, 1.06 A).
        i_ff_rate: Rate limit of I_FF [A/s] (our choice 10: 0 -> 2 A in 0.2 s, bumpless).
        c_f: Current reflex gain c_F [A/N] (our choice 0.2: a 1 N slip adds 0.2 A, ~1 N more
            on the middle tip; loop gain 0.2 x 2.4 N/A ~ 0.5 against the wrap creep).
        c_p: Pose reflex gain c_P [rad/N] (our choice 0.1: at K_pose = 20, k = 1.68 Nm/rad,
            a blocked hand gets 0.18 A per N of slip, as c_F).
        k_pose: Constant K of the Pose reflex [paper Nm/rad] (our choice 20 = K_0 + dK of the
            Impedance reflex at S_w = 2 N: 000 footnote 8 presets Pose at k + dk).
        c_i: Impedance reflex pose gain c_I [rad/N] (our choice = c_p).
        c_i_bar: Impedance reflex stiffness gain cbar_I [paper Nm/rad per N] (our choice 5:
            K_0 = 10 -> 20 at S_w = 2 N; below 2 N Impedance then adds less current than
            Pose, above it more, footnote 8).
        k_impedance: K_0 of the Impedance reflex [paper Nm/rad] (001 Fig. 8: compliant 10).
        k_min: Lower K bound [paper Nm/rad] (001 §6: 5).
        k_max: Upper K bound [paper Nm/rad] (001 §6: 50).
        dq_max: Largest dq_d [rad] (our choice 1.5: at K = 50, 6.3 Nm, beyond the limit).
        qd_margin: While the reflex acts (dq_d > 0), q_0 follows the hand's closure by at
            most this much beyond where it stood when the reflex began to act [rad], so q_d
            <= that contact pose + qd_margin + dq_max (default 10: beyond the 5.5 rad travel,
            no bound, q_0 follows all closure). q_0 follows the closure I_FF makes; without
            the bound a reflex whose push lets the soft fingers curl on (the tips sliding over
            the object, which S_w reads as slip) drags q_d along with the hand: on the pinch
            the motor closed from 2.5 to 4.4 rad before the lift, the current at its limit
            from 14 ms after arming (docs/slip_reflex.md "Why the lift-off slip needed the
            current limit"); the pinch's gain set uses 0. 000 §II
            moves the virtual pose "into the object" by the reflex's increment, not on with
            the hand.
        slip_cutoff: First-order low-pass of S_w for the reflex [Hz] (0 = none, 000: its
            footnote 7 notes that filtering delays the reflex; the Current reflex then passes
            S_w noise straight to the current, the oscillation of 000 Fig. 7).
        integral_time: T_i of the integral law [s]; 0 = proportional (the default, 000 eq 4,
            10, 11 as written).
        release_time: Integral law: exponential decay time of dI_d, dq_d, dK [s] (0 = held).
        auto_arm: Arm the reflex by itself once the grasp settles (else only :meth:`arm`).
        settle_speed: Auto-arm speed threshold [rad/s]: the motor moved less than
            settle_speed x settle_time during settle_time (our choice 0.2: ~5 % of the free
            closing speed; 0.02 rad = 13 encoder steps over 0.1 s).
        settle_time: Auto-arm dwell [s] (our choice 0.1).
        release_current: The operator lets go when the I_FF target falls below this [A]:
            the reflex disarms (its current ramps out within ``safe_time``) and auto-arms
            again only on a new grasp above it (our choice 0.1 A: a quarter of the lightest
            grasp current of docs/model.md, the paper cup's 0.4 A; without it an armed Pose
            or Impedance reflex would hold the fingers at q_0 after the operator relaxes).
        safe_time: Time to ramp a released reflex current (mode switch, ``baseline``,
            ``open``) and, for ``open``, I_FF to zero [s] (as controllers/teleimpedance.py).
        ff_velocity_cutoff: Low-pass of the reference velocity fed to tau_ff [Hz] (as
            controllers/teleimpedance.py: 10).
        impedance: Impedance-loop gains (inertia, damping ratio, gear ratio, feed-forward).
        slippage: Friction coefficients and gates of S_i (000 eq 2).
        synergy: Stiffness synergy a_k, b_k of 001 eq 5 (source ``emg``).
    """

    i_ff: float = 0.8
    i_ff_source: str = "param"
    i_ff_emg_max: float = 2.0
    i_ff_rate: float = 10.0
    c_f: float = 0.2
    c_p: float = 0.1
    k_pose: float = 20.0
    c_i: float = 0.1
    c_i_bar: float = 5.0
    k_impedance: float = 10.0
    k_min: float = 5.0
    k_max: float = 50.0
    dq_max: float = 1.5
    qd_margin: float = 10.0
    slip_cutoff: float = 0.0
    integral_time: float = 0.0
    release_time: float = 0.0
    auto_arm: bool = True
    settle_speed: float = 0.2
    settle_time: float = 0.1
    release_current: float = 0.1
    safe_time: float = 0.1
    ff_velocity_cutoff: float = 10.0
    impedance: ImpedanceParams = field(default_factory=ImpedanceParams)
    slippage: SlippageParams = field(default_factory=SlippageParams)
    synergy: SynergyParams = field(default_factory=SynergyParams)

    def validate(self) -> None:
        for name, (lo, hi, unit, _) in PARAMETERS.items():
            _check(name, getattr(self, name), lo, hi, unit)
        _check("k_max", self.k_max, self.k_min, 50.0, "Nm/rad")
        _check("k_pose", self.k_pose, self.k_min, self.k_max, "Nm/rad")
        _check("k_impedance", self.k_impedance, self.k_min, self.k_max, "Nm/rad")
        if self.i_ff_source not in FF_SOURCES:
            raise ParameterError(
                f"i_ff_source must be one of {FF_SOURCES}, got {self.i_ff_source!r}"
            )
        if not isinstance(self.auto_arm, bool):
            raise ParameterError(f"auto_arm must be True or False, got {self.auto_arm!r}")
        self.impedance.validate()
        self.slippage.validate()
        self.synergy.validate()


#: Default gains per grasp of the 000 experiments (``server/experiments/slip_trial.py``
#: ``TrialConfig.grasp``): flat overrides of the :class:`SlipReflexParams` defaults, each a
#: declared parameter of :data:`PARAMETERS` within its range (checked by :func:`gain_set`).
#: ``side``: the dataclass defaults, set on the SoftHand's side grasp of block_tape.
#: ``pinch``: tuned on the pinch (the two F/T tips carry ~56 % of the grip) by the sweep of
#: docs/slip_reflex.md "Gains on the pinch" (c_F 0.4 A/N, c_P = c_I 0.2 rad/N then, cbar_I 10,
#: K_pose 30), with the push bounded ("Why the lift-off slip needed the current limit"):
#: q_0 does not follow the reflex's own closure (qd_margin 0), dq_d <= 0.2 rad and K <= K_pose
#: (k_max 30, 000 footnote 8), so Pose and Impedance stay below the 2.165 A limit and
#: Impedance holds with less grip than Pose. c_P = c_I 0.3 rad/N (slip15f, docs/slip_reflex.md
#: "What the remaining slip is"): at 0.2 the push fell off its cap mid-burst as S_w dropped
#: below 1 N and the lift-off slipped in 2-3 bursts; at 0.3 it stays at the cap down to
#: 0.67 N and the lift-off has no slip event.
GAIN_SETS: dict[str, dict[str, float]] = {
    "side": {},
    "pinch": {
        "c_f": 0.4,
        "c_p": 0.3,
        "k_pose": 30.0,
        "c_i": 0.3,
        "c_i_bar": 10.0,
        "k_max": 30.0,
        "dq_max": 0.2,
        "qd_margin": 0.0,
    },
}


def gain_set(name: str) -> dict[str, float]:
    """The gain overrides :data:`GAIN_SETS` [`name`] (a copy), validated against the
    declared ranges; ParameterError names an unknown set (with the choices) or a bad gain."""
    if name not in GAIN_SETS:
        raise ParameterError(f"gain set must be one of {sorted(GAIN_SETS)}, got {name!r}")
    gains = dict(GAIN_SETS[name])
    unknown = sorted(set(gains) - set(PARAMETERS))
    if unknown:
        raise ParameterError(
            f"gain set {name}: unknown gains {unknown}; valid: {sorted(PARAMETERS)}"
        )
    SlipReflexParams(**gains).validate()  # type: ignore[arg-type]
    return gains


def parameter_table() -> list[tuple[str, float, float, float, str, str]]:
    """(name, default, lo, hi, unit, doc) of every numeric parameter, for a registry or a
    gain panel."""
    d = SlipReflexParams()
    return [(n, float(getattr(d, n)), lo, hi, u, doc) for n, (lo, hi, u, doc) in PARAMETERS.items()]


def replace_params(params: SlipReflexParams, changes: dict[str, Any]) -> SlipReflexParams:
    """`params` with flat-named changes applied (top level, impedance.*, slippage.*,
    synergy.*)."""
    groups = {
        "impedance": {f.name for f in dataclasses.fields(ImpedanceParams)},
        "slippage": {f.name for f in dataclasses.fields(SlippageParams)},
        "synergy": {f.name for f in dataclasses.fields(SynergyParams)},
    }
    top = {f.name for f in dataclasses.fields(SlipReflexParams)} - set(groups)
    out: dict[str, dict[str, Any]] = {"": {}, **{g: {} for g in groups}}
    for key, v in changes.items():
        if key in top:
            out[""][key] = v
            continue
        for g, names in groups.items():
            if key in names:
                out[g][key] = v
                break
        else:
            valid = sorted(top.union(*groups.values()))
            raise ParameterError(f"unknown parameter {key!r}; valid: {valid}")
    new = dataclasses.replace(params, **out[""])
    for g in groups:
        if out[g]:
            new = dataclasses.replace(new, **{g: dataclasses.replace(getattr(new, g), **out[g])})
    return new
