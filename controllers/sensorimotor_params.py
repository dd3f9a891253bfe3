"""Parameters of the sensorimotor-inspired grasping controller (003 §III; REFERENCE §H) and
their declaration.

Units: angles [rad] at each finger motor's output shaft (as every controller of the platform
sees them, ``ActuatorLimits.angle_range``), fingertip forces [N] (``ControlFrame.tip_contact``),
the admittance's virtual stiffness K [N/rad] and damping D [N s/rad] (force over motor angle:
eq 4 turns a normal force into an angle), object stiffness [N/mm] (003's classes), times [s].

003 gives the friction model (mu_s, zeta_p and its update), the stiffness classes with their
initial forces, the slip threshold and the fingertip force limit; it gives no gain of the
admittance, the stiffness update or the inner tracking loop ("the stiffness adjustment
strategy" is designed for "the reflex force amplitude and the time required", §III-C2). Those
defaults are ours, chosen for a finger motor of ~1.5 rad travel whose fingertip moves ~40 mm
per radian (a two-link finger of ~90 mm, both joints on one motor, 003 §II); the hand module
of 003 (a later session) sets its own. docs/sensorimotor.md gives the reasoning per parameter.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from controllers.declaration import ParamSpec, check_all
from controllers.errors import ParameterError


@dataclass(frozen=True)
class SensorimotorParams:
    """Attributes (003 unless marked "ours"):
    mu_s: Assumed static friction coefficient of eq 3 [-] (003 §III-C1: 0.4, "suitable for
        most objects in ADLs").
    zeta_p: Initial grasping safety margin of eq 3 [-] (003 §III-C1: 0.8; target ratio
        mu_s zeta_p = 0.32, Fig. 4).
    zeta_min: Lowest safety margin the slip update reaches [-] (003 §III-C3: 0.8 -> 0.6).
    zeta_step: Safety-margin decrement per detected slip [-] (003 §III-C3: "adjusted every
        0.1").
    slip_threshold: d_s of eq 12 on the Haar detail energy d^2 of the ratio [-] (003 Fig. 7:
        0.1).
    haar_level: Scale j of the Haar detail used by eq 12 [-] (ours: 1, the finest detail,
        d = (mu[n-1] - mu[n]) / sqrt(2) on the last two samples; level j uses the last 2^j).
    slip_refractory: After a detected slip, the margin is not lowered again for this long
        [s] (ours: one slip event lowers zeta_p by one step, Fig. 7b 0.8 -> 0.7).
    k_p: Scale factor K_P of eq 6 [N/rad/s] (ours: the stiffness update per second; eq 6's
        per-sample increment is K_P (K_s e + K_sD de/dt) times the control period; 300 holds
        the ratio within 0.01 of its target ~1 s after a load ramp on the spring contacts of
        tests/controllers/test_sensorimotor.py, 1000 rings on a 1 N/mm object).
    k_s: Gain K_s of the ratio term of eq 6 [-] (ours).
    k_sd: Gain K_sD of the ratio-derivative term of eq 6 [s] (ours).
    damping: Virtual damping D of eq 4 [N s/rad] (ours: D / K = 4 ms at K = 5 N/rad, 20 ms
        at the ~1 N/rad of a soft grip; 0.1 made that grip's stiffness loop ring on the test
        spring, its admittance lagging by D / K = 100 ms).
    k_init: Virtual stiffness K from the first contact until the object is classified
        [N/rad] (ours: 0.1 N of contact yields the reference by 20 mrad).
    k_min: Smallest virtual stiffness [N/rad] (ours).
    k_max: Largest virtual stiffness [N/rad] (ours: at 200 N/rad eq 4 yields 60 mrad at the
        12 N limit, the tracking loop's own stiffness then dominates).
    f_contact: Contact threshold on the effective tactile unit's normal force [N] (003
        Table I: 0.05 N resolution; §IV-A1 "0.05 N <= f_normal").
    n_samples: n of eq 9-10: samples after the contact whose means give F and x [-] (ours:
        10 samples, 10 ms at 1 kHz).
    probe_force: The probe of eq 8-10 ends early once F - F_0 reaches this [N] (ours: a hard
        object is classified before it is squeezed beyond its initial force, 003 >2.5 N).
    soft_max: Object stiffness below which the object is soft [N/mm] (003 §III-C2: 2).
    hard_min: Object stiffness above which the object is hard [N/mm] (003 §III-C2: 15).
    f_init_soft: Initial grasping force of a soft object [N] (003 §III-C2: 0.1-1.5 N; 1.0 N,
        the paper cup of Fig. 4b).
    f_init_medium: Initial grasping force of a medium object [N] (003: 1.5-2.5 N; 2.0 N, the
        hard plastic cup of Fig. 4a).
    f_init_hard: Initial grasping force of a hard object [N] (003: "over 2.5 N"; ours 3.0).
    f_max: Largest fingertip force: above it the virtual stiffness never grows [N] (003 §II:
        maximum fingertip grasping force 12 N).
    tip_radius: Fingertip travel per radian of the finger motor [mm/rad], to read eq 8's
        angle x as a displacement in the N/mm of the classes (ours; the hand's geometry).
    closure_rate: Posture closure speed [1/s] of the travel (ours: 1.0, a 1.4 rad travel in
        1 s at 003 §II's 80 deg/s joint velocity).
    track_stiffness: Gain of the inner trajectory-tracking loop [Nm/rad] at the motor's
        output shaft (ours, as ``controllers.position``).
    track_damping: Damping of the inner loop [Nm s/rad] (ours).
    ratio_cutoff: Low-pass of the ratio fed to eq 6 [Hz] (ours: the derivative term of eq 6
        on raw tactile noise; eq 12 reads the raw ratio).
    velocity_cutoff: Low-pass of the motor velocity estimate [Hz] (ours).
    release_time: A gripping finger that reads no contact for this long is free again [s]
        (ours: a bounce is not a release).
    contact_margin: Under the reflex, a finger's posture theta_0 stops this far past the
        motor angle at which its tip first touched [rad] (ours, where 003 is silent: the
        reach-to-grasp closes until contact, then the force law acts through eq 4's f/K
        instead of the posture running to the end of the travel; 100: never stops).
    settle_time: After a finger's grip begins, its shear reference (the shear eq 6 does not
        read as load) follows the reading this long [s] and is then kept (ours: a finger
        curling onto an object slides its tip along it; that kinematic shear is no load).
    joint_radius: Fingertip travel per radian of the finger's summed joint angles [mm/rad],
        eq 8's x when the hand publishes its joint angles (``ControlFrame.extra``
        ``joint_angle``; ours: the hand's geometry).
    """

    mu_s: float = 0.4
    zeta_p: float = 0.8
    zeta_min: float = 0.6
    zeta_step: float = 0.1
    slip_threshold: float = 0.1
    haar_level: float = 1.0
    slip_refractory: float = 0.2
    k_p: float = 300.0
    k_s: float = 1.0
    k_sd: float = 0.02
    damping: float = 0.02
    k_init: float = 5.0
    k_min: float = 0.5
    k_max: float = 200.0
    f_contact: float = 0.05
    n_samples: float = 10.0
    probe_force: float = 2.5
    soft_max: float = 2.0
    hard_min: float = 15.0
    f_init_soft: float = 1.0
    f_init_medium: float = 2.0
    f_init_hard: float = 3.0
    f_max: float = 12.0
    tip_radius: float = 40.0
    closure_rate: float = 1.0
    track_stiffness: float = 0.5
    track_damping: float = 0.01
    ratio_cutoff: float = 20.0
    velocity_cutoff: float = 50.0
    release_time: float = 0.05
    contact_margin: float = 1.0
    settle_time: float = 0.05
    joint_radius: float = 60.0

    def validate(self) -> None:
        """ParameterError naming the first field out of its range, or a pair out of order."""
        check_all(self, PARAMS)
        for lo, hi in (
            ("zeta_min", "zeta_p"),
            ("k_min", "k_init"),
            ("k_init", "k_max"),
            ("soft_max", "hard_min"),
            ("f_contact", "f_init_soft"),
        ):
            a, b = getattr(self, lo), getattr(self, hi)
            if a > b:
                raise ParameterError(f"params.{lo}: must be <= {hi} ({b}), got {a}")
        if self.haar_level != int(self.haar_level) or self.n_samples != int(self.n_samples):
            raise ParameterError(
                f"params.haar_level and params.n_samples must be whole numbers, got "
                f"{self.haar_level}, {self.n_samples}"
            )


_D = SensorimotorParams()
PARAMS = (
    ParamSpec("mu_s", _D.mu_s, 0.05, 2.0, "-", "assumed friction coefficient (003 eq 3)"),
    ParamSpec("zeta_p", _D.zeta_p, 0.1, 1.0, "-", "initial grasping safety margin (003 eq 3)"),
    ParamSpec("zeta_min", _D.zeta_min, 0.1, 1.0, "-", "lowest margin after slips (003)"),
    ParamSpec("zeta_step", _D.zeta_step, 0.0, 0.5, "-", "margin step per slip (003 §III-C3)"),
    ParamSpec("slip_threshold", _D.slip_threshold, 1e-6, 10.0, "-", "d_s on Haar d^2 (eq 12)"),
    ParamSpec("haar_level", _D.haar_level, 1.0, 6.0, "-", "Haar scale j (window 2^j)", False),
    ParamSpec("slip_refractory", _D.slip_refractory, 0.0, 5.0, "s", "slip hold-off", False),
    ParamSpec("k_p", _D.k_p, 0.0, 1e4, "N/rad/s", "stiffness update scale K_P (eq 6)"),
    ParamSpec("k_s", _D.k_s, 0.0, 100.0, "-", "ratio gain K_s (eq 6)"),
    ParamSpec("k_sd", _D.k_sd, 0.0, 10.0, "s", "ratio-rate gain K_sD (eq 6)"),
    ParamSpec("damping", _D.damping, 0.0, 100.0, "N s/rad", "virtual damping D (eq 4)"),
    ParamSpec("k_init", _D.k_init, 0.01, 1e4, "N/rad", "virtual stiffness at contact"),
    ParamSpec("k_min", _D.k_min, 0.01, 1e4, "N/rad", "smallest virtual stiffness", False),
    ParamSpec("k_max", _D.k_max, 0.01, 1e4, "N/rad", "largest virtual stiffness", False),
    ParamSpec("f_contact", _D.f_contact, 0.01, 5.0, "N", "contact threshold (003 Table I)"),
    ParamSpec("n_samples", _D.n_samples, 1.0, 1000.0, "-", "n of eq 9-10", False),
    ParamSpec("probe_force", _D.probe_force, 0.05, 12.0, "N", "probe ends at F - F_0", False),
    ParamSpec("soft_max", _D.soft_max, 0.01, 1000.0, "N/mm", "soft below (003 §III-C2)", False),
    ParamSpec("hard_min", _D.hard_min, 0.01, 1000.0, "N/mm", "hard above (003 §III-C2)", False),
    ParamSpec("f_init_soft", _D.f_init_soft, 0.1, 1.5, "N", "initial force, soft (003)"),
    ParamSpec("f_init_medium", _D.f_init_medium, 1.5, 2.5, "N", "initial force, medium (003)"),
    ParamSpec("f_init_hard", _D.f_init_hard, 2.5, 12.0, "N", "initial force, hard (003)"),
    ParamSpec("f_max", _D.f_max, 0.1, 12.0, "N", "largest fingertip force (003 §II)"),
    ParamSpec("tip_radius", _D.tip_radius, 1.0, 1000.0, "mm/rad", "tip travel per rad", False),
    ParamSpec("closure_rate", _D.closure_rate, 0.05, 20.0, "1/s", "posture closure speed"),
    ParamSpec("track_stiffness", _D.track_stiffness, 0.0, 100.0, "Nm/rad", "inner loop gain"),
    ParamSpec("track_damping", _D.track_damping, 0.0, 10.0, "Nm s/rad", "inner loop damping"),
    ParamSpec("ratio_cutoff", _D.ratio_cutoff, 0.1, 1000.0, "Hz", "eq 6 ratio filter", False),
    ParamSpec("velocity_cutoff", _D.velocity_cutoff, 1.0, 1000.0, "Hz", "velocity filter", False),
    ParamSpec("release_time", _D.release_time, 0.0, 5.0, "s", "no contact -> free", False),
    ParamSpec("contact_margin", _D.contact_margin, 0.0, 100.0, "rad", "posture past the contact"),
    ParamSpec("settle_time", _D.settle_time, 0.0, 5.0, "s", "shear reference window", False),
    ParamSpec(
        "joint_radius", _D.joint_radius, 1.0, 1000.0, "mm/rad", "tip travel per joint rad", False
    ),
)
#: Flat names a ``set_params`` may change.
PARAM_NAMES = tuple(f.name for f in fields(SensorimotorParams))
