"""Parameters of the grasp-phases controller (004 Table I) and their declaration.

Units: PWM duties in [%] of full supply (100 % = the stall current on a stalled motor),
pressures in [mbar], motor positions in [rad] at the output shaft (relative encoder, 0 = the
hand open at power-on), times in [s].

The two feed-forward maps of eq 2 are piece-wise linear tables per motor: ``f_p`` (motor
position -> PWM that holds it against the progressive spring return) and ``f_f`` (target
barometer pressure -> PWM that produces it). Their defaults were identified on the simulated
KIT hand by the paper's procedures (§III-B: slowly ramping the PWM of the free hand and
recording the position; pressing each motor's fingers, opened, against a flat surface with a
rising PWM and recording f_Bar): ``python -m server.experiments.grasp_phases_identify``
prints them.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from controllers.declaration import ParamSpec, check_all
from controllers.errors import ParameterError

#: Identified f_p tables per motor (thumb, index, mrl): (position [rad], PWM [%]); output of
#: ``python -m server.experiments.grasp_phases_identify`` (8 s ramps to 80 %, seed 0, on the
#: hand's own sensors and PWM drive): up to the free hand's closed end, flat beyond it (past it
#: the ramp only stretches the tendon against the joint stops; docs/kit_hand.md).
F_P_DEFAULT: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...] = (
    (
        (0.0, 0.545, 1.09, 1.636, 2.181, 2.726, 3.272, 3.817, 4.362, 5.862),
        (0.0, 4.0, 6.32, 8.45, 10.4, 12.19, 14.45, 16.97, 21.8, 21.8),
    ),
    (
        (0.0, 0.596, 1.192, 1.788, 2.383, 2.979, 3.575, 4.171, 4.767, 6.267),
        (0.0, 1.79, 4.16, 6.57, 9.01, 11.45, 15.62, 20.62, 30.72, 30.72),
    ),
    (
        (0.0, 0.596, 1.192, 1.787, 2.383, 2.979, 3.575, 4.171, 4.767, 6.267),
        (0.0, 2.74, 8.72, 15.12, 21.76, 28.54, 37.87, 52.19, 67.53, 67.53),
    ),
)
#: Identified f_f tables per motor: (target f_Bar [mbar], PWM [%]); the thumb uses the
#: index's (004 identified f_f on the index finger), the mechanism's motor its middle finger.
#: Each ends at the largest f_Bar its 100 % ramp reached. Re-identified for the hand's force
#: calibrated to [28] (``sim.hands.kit.FORCE_SCALE``, issue 17; docs/kit_hand.md "The hand's
#: force"): the PWM for a pressure is ~2.2x the former tables' (index 600 mbar: 14.1 -> 31.1 %).
_FF_INDEX = (
    (0.0, 50.0, 150.0, 300.0, 600.0, 1000.0, 1500.0, 2000.0, 2014.4),
    (0.0, 2.76, 8.95, 16.95, 31.14, 49.65, 72.03, 95.0, 95.67),
)
F_F_DEFAULT: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...] = (
    _FF_INDEX,
    _FF_INDEX,
    (
        (0.0, 50.0, 150.0, 300.0, 600.0, 649.7),
        (0.0, 3.64, 10.2, 22.94, 52.66, 57.67),
    ),
)


@dataclass(frozen=True)
class GraspPhasesParams:
    """Attributes (Table I of 004 unless marked "ours"):
    c_max: Largest PWM, reach & close at full speed [%] (Table I: 100 %).
    c_min: Smallest closing PWM, the slow final approach [%] (Table I: 30 %).
    theta_re: Replace-contact threshold on the 400-800 Hz FFT energy of the last 32
        fingertip-accelerometer samples [LSB^2, 1 LSB = 1 mg] (Table I: 40000).
    theta_contact: Contact threshold on f_Bar [mbar] (Table I: 21 mbar).
    c_cl: Clamp of the PD term of eq 2 [%] (Table I: 11 %).
    kp_s: Gain of the friction target eq 3 [mbar] (Table I: 5000).
    kp_n: Proportional gain of eq 2 [%/mbar] (Table I: 1).
    kd_n: Derivative gain of eq 2 [% per mbar/ms] (Table I: 0.2; de/dt per 1 ms tick).
    kp_u: Gain of the unload rate control [% per mbar/ms] (Table I: -15).
    f_min: Smallest target pressure, eq 4 [mbar] (Table I: 120 mbar).
    mu: Assumed friction coefficient of eq 3 [-] (Table I: 0.4).
    unload_time: Planned unload duration [s] (004 §III-C: ~1 s).
    stall_speed: Encoder speed below which a closing motor counts as stalled [rad/s] (ours).
    stall_time: How long it must stay below to stall [s] (ours: 60 ms).
    closed_margin: A motor within this of its travel's end counts as closed [rad] (ours).
    open_margin: A retreating motor within this of 0 counts as open [rad] (ours).
    kp_hold: Position gain of the hold modes [%/rad] (ours).
    target_cutoff: Low-pass cut-off of the eq 3-4 target [Hz] (ours: sensor noise).
    open_ramp: Time over which the retreat's opening PWM ramps from 0 to -c_max [s]; 0 (the
        default): -c_max at once, 004 §III-D ("the fingers open with maximum motor speed").
        A ramp (ours) was measured on 10 objects that open with fingers still on them: no
        fewer drops, no more replaced (docs/kit_hand.md, "Replacing").
    """

    c_max: float = 100.0
    c_min: float = 30.0
    theta_re: float = 40000.0
    theta_contact: float = 21.0
    c_cl: float = 11.0
    kp_s: float = 5000.0
    kp_n: float = 1.0
    kd_n: float = 0.2
    kp_u: float = -15.0
    f_min: float = 120.0
    mu: float = 0.4
    unload_time: float = 1.0
    stall_speed: float = 0.3
    stall_time: float = 0.06
    closed_margin: float = 0.15
    open_margin: float = 0.1
    kp_hold: float = 40.0
    target_cutoff: float = 10.0
    open_ramp: float = 0.0  # 004 §III-D: maximum motor speed
    f_p: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...] = field(
        default=F_P_DEFAULT, repr=False
    )
    f_f: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...] = field(
        default=F_F_DEFAULT, repr=False
    )

    def validate(self) -> None:
        """ParameterError naming the field and its range (tables: increasing x, 3 motors)."""
        check_all(self, PARAMS)
        if self.c_min > self.c_max:
            raise ParameterError(f"params.c_min: must be <= c_max ({self.c_max}), got {self.c_min}")
        for name in ("f_p", "f_f"):
            tables = getattr(self, name)
            if len(tables) != 3:
                raise ParameterError(f"params.{name}: need 3 tables (one per motor)")
            for x, y in tables:
                xa, ya = np.asarray(x, float), np.asarray(y, float)
                ok = xa.shape == ya.shape and xa.size >= 2 and np.all(np.diff(xa) > 0)
                if not (ok and np.all(np.isfinite(ya)) and np.all(np.abs(ya) <= 100.0)):
                    raise ParameterError(
                        f"params.{name}: x must increase, y finite in [-100, 100] %"
                    )


_D = GraspPhasesParams()
PARAMS = (
    ParamSpec("c_max", _D.c_max, 1.0, 100.0, "%", "largest PWM (reach & close), Table I"),
    ParamSpec("c_min", _D.c_min, 0.0, 100.0, "%", "smallest closing PWM, Table I"),
    ParamSpec("theta_re", _D.theta_re, 0.0, 1e9, "LSB^2", "replace-contact FFT energy, Table I"),
    ParamSpec("theta_contact", _D.theta_contact, 0.1, 1000.0, "mbar", "contact threshold"),
    ParamSpec("c_cl", _D.c_cl, 0.0, 100.0, "%", "clamp of the PD term (eq 2), Table I"),
    ParamSpec("kp_s", _D.kp_s, 0.0, 1e5, "mbar", "friction target gain (eq 3), Table I"),
    ParamSpec("kp_n", _D.kp_n, 0.0, 100.0, "%/mbar", "force P gain (eq 2), Table I"),
    ParamSpec("kd_n", _D.kd_n, 0.0, 100.0, "%/(mbar/ms)", "force D gain (eq 2), Table I"),
    ParamSpec("kp_u", _D.kp_u, -1000.0, 0.0, "%/(mbar/ms)", "unload rate gain, Table I"),
    ParamSpec("f_min", _D.f_min, 0.0, 4000.0, "mbar", "smallest target (eq 4), Table I"),
    ParamSpec("mu", _D.mu, 0.01, 3.0, "-", "assumed friction coefficient (eq 3), Table I"),
    ParamSpec("unload_time", _D.unload_time, 0.05, 10.0, "s", "planned unload duration"),
    ParamSpec("stall_speed", _D.stall_speed, 0.0, 10.0, "rad/s", "stall speed", panel=False),
    ParamSpec("stall_time", _D.stall_time, 0.001, 2.0, "s", "stall duration", panel=False),
    ParamSpec("closed_margin", _D.closed_margin, 0.0, 2.0, "rad", "closed margin", panel=False),
    ParamSpec("open_margin", _D.open_margin, 0.0, 2.0, "rad", "open margin", panel=False),
    ParamSpec("kp_hold", _D.kp_hold, 0.0, 1000.0, "%/rad", "hold position gain", panel=False),
    ParamSpec("target_cutoff", _D.target_cutoff, 0.1, 500.0, "Hz", "target filter", panel=False),
    ParamSpec("open_ramp", _D.open_ramp, 0.0, 5.0, "s", "retreat PWM ramp", panel=False),
)
#: Flat names a ``set_params`` may change (the tables are set as whole params objects).
PARAM_NAMES = tuple(f.name for f in fields(GraspPhasesParams) if f.name not in ("f_p", "f_f"))
