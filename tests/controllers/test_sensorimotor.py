"""003's sensorimotor-inspired grasping controller: each law (eq 3-13) on a case computed by
hand, the admittance and the stiffness loop on spring contacts written here (a first-order
finger motor pressing a linear spring: no component of ours is replaced), the Haar slip
detector on stick-slip and smooth ratio traces, eq 13's max, refused parameters and inputs,
and a fuzzed tick that never raises nor commands beyond its limits."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from controllers.declaration import DeclarationError
from controllers.errors import ParameterError
from controllers.interfaces import ActuatorLimits, ControlFrame, Intent, TipContact
from controllers.position import MAX_CLOSE_DELAY
from controllers.sensorimotor import (
    FINGERS,
    GRIP,
    MODES,
    PROBE,
    SPEC,
    SensorimotorController,
    motor_fingers,
)
from controllers.sensorimotor_laws import (
    RATIO_MAX,
    HaarSlipDetector,
    admittance_yield,
    coordinated_increment,
    haar_detail,
    lowered_margin,
    object_stiffness,
    ratio_target,
    shear_normal_ratio,
    stiffness_class,
    stiffness_increment,
)
from controllers.sensorimotor_params import PARAMS, SensorimotorParams

DT = 0.001
NAMES = ("thumb", "index", "middle")
#: The test finger's geometry: motor travel [rad], contact angle [rad], tip travel [mm/rad]
#: (= the controller's default ``tip_radius``), lever [m], viscous friction [Nm s/rad].
TRAVEL, THETA_C, TIP_MM, LEVER, B = 1.5, 0.6, 40.0, 0.04, 0.05


def limits(names=NAMES, i_max: float = 1.0) -> ActuatorLimits:
    n = len(names)
    return ActuatorLimits(
        current_limit=np.full(n, i_max),
        torque_per_amp=np.ones(n),
        angle_range=np.array([[0.0, TRAVEL]] * n),
        names=tuple(names),
    )


def frame(t: float, q, contacts=None, intent=None) -> ControlFrame:
    q = np.asarray(q, dtype=float)
    return ControlFrame(
        t=t,
        dt=DT,
        motor_angle=q,
        motor_current=np.zeros(len(q)),
        tip_contact=contacts or {},
        intent=intent,
    )


def spring_grasp(
    mode: str = "sensorimotor",
    k_obj: float = 5.0,
    shear=lambda t: 0.0,
    seconds: float = 3.0,
    params: SensorimotorParams | None = None,
) -> tuple[SensorimotorController, list[dict], np.ndarray]:
    """Three fingers close (power grasp) on an object whose surface is a linear spring of
    `k_obj` [N/mm] at THETA_C: f_normal = k_obj TIP_MM (theta - THETA_C)^+, each motor a
    first-order plant B dtheta/dt = N K_t I - LEVER f_normal (1 Nm/A); the shear on every
    finger is `shear(t)` [N] while in contact. Returns the controller, the telemetry of every
    tick and the last angles [rad]."""
    c = SensorimotorController(limits(), params, dt=DT)
    th = np.zeros(3)
    c.reset(frame(0.0, th))
    c.set_mode(mode)
    close = Intent("close", "power", t=0.0)
    log = []
    for k in range(int(round(seconds / DT))):
        t = k * DT
        fn = k_obj * TIP_MM * np.maximum(th - THETA_C, 0.0)
        ft = shear(t)
        tc = {f: TipContact(float(fn[i]), ft if fn[i] > 0.0 else 0.0) for i, f in enumerate(NAMES)}
        cmd = c.tick(frame(t, th, tc, close)).motor_current
        th = np.clip(th + DT / B * (cmd - LEVER * fn), 0.0, TRAVEL)
        log.append(dict(c.telemetry()))
    return c, log, th


# --------------------------------------------------------------------------- the laws
def test_eq3_target_and_eq7_ratio_by_hand() -> None:
    assert ratio_target(0.4, 0.8) == pytest.approx(0.32)  # 003 §IV-A1: 0.32
    assert ratio_target(0.4, 0.6) == pytest.approx(0.24)  # Fig. 5b
    assert shear_normal_ratio(2.0, 0.5, 0.05) == pytest.approx(0.25)
    assert shear_normal_ratio(0.04, 0.5, 0.05) == 0.0  # no contact
    assert shear_normal_ratio(0.1, 5.0, 0.05) == RATIO_MAX


def test_eq4_admittance_discretised_exactly() -> None:
    # D = 0: y = f / K at once
    assert admittance_yield(0.0, 2.0, 4.0, 0.0, DT) == pytest.approx(0.5)
    # one period, K = 5 N/rad, D = 0.1 N s/rad: a = exp(-0.05) = 0.951229
    assert admittance_yield(0.0, 2.0, 5.0, 0.1, DT) == pytest.approx((1 - 0.951229) * 0.4, rel=1e-5)
    # a held force: y(kT) = f/K (1 - exp(-K k T / D)); 100 ms = 5 time constants -> 0.39730 rad
    y = 0.0
    for _ in range(100):
        y = admittance_yield(y, 2.0, 5.0, 0.1, DT)
    assert y == pytest.approx(0.4 * (1 - math.exp(-5.0)), rel=1e-9)
    assert y == pytest.approx(0.39730, abs=1e-5)


def test_eq6_increment_eq13_max_and_eq5_step_by_hand() -> None:
    # dK = T K_P (K_s e + K_sD de/dt) = 0.001 * 300 * (0.1 + 0.02 * 2) = 0.042 N/rad
    assert stiffness_increment(0.1, 2.0, 300.0, 1.0, 0.02, DT) == pytest.approx(0.042)
    assert stiffness_increment(-0.1, 0.0, 300.0, 1.0, 0.02, DT) == pytest.approx(-0.03)
    assert coordinated_increment([0.1, -0.2, 0.3]) == 0.3
    assert coordinated_increment([-0.2, -0.1]) == -0.1
    assert coordinated_increment([]) == 0.0


def test_eq8_to_10_object_stiffness_and_its_classes() -> None:
    # F_0 0.1 N at x_0 = 10 mm; means F = 2.1 N at x = 11 mm -> 2 N/mm
    assert object_stiffness(0.1, 10.0, 2.1, 11.0) == pytest.approx(2.0)
    assert object_stiffness(0.1, 10.0, 3.0, 10.0) == math.inf  # nothing moved: hard
    assert [stiffness_class(k, 2.0, 15.0) for k in (0.5, 1.99, 2.0, 15.0, 15.1, math.inf)] == [
        1,
        1,
        2,
        2,
        3,
        3,
    ]


def test_eq11_haar_detail_and_the_margin_update_by_hand() -> None:
    assert haar_detail([0.3, 0.3]) == 0.0
    assert haar_detail([0.5, 0.0]) == pytest.approx(0.5 / math.sqrt(2))
    assert haar_detail([1.0, 1.0, 0.0, 0.0]) == pytest.approx(1.0)  # level 2: 2 / 2
    with pytest.raises(ParameterError, match="samples"):
        haar_detail([1.0, 2.0, 3.0])
    assert lowered_margin(0.8, 0.1, 0.6) == pytest.approx(0.7)
    assert lowered_margin(0.65, 0.1, 0.6) == 0.6
    assert lowered_margin(0.6, 0.1, 0.6) == 0.6


def _stick_slip(n: int, drop_every: int = 40) -> list[float]:
    """A stick-slip ratio: the shear builds from 0.1 to 0.7 of the normal force, then the
    contact slips and it falls back at once (drop 0.6: d^2 = 0.6^2 / 2 = 0.18 at level 1)."""
    return [0.1 + 0.6 * (k % drop_every) / (drop_every - 1) for k in range(n)]


def test_haar_detector_fires_on_stick_slip_not_on_a_smooth_ramp() -> None:
    det = HaarSlipDetector(level=1, threshold=0.1)
    fired = [det.push(mu) for mu in _stick_slip(400)]
    assert sum(fired) == 9  # every drop after the first window: k = 40, 80, ..., 360
    assert det.energy < 0.1
    det.clear()
    ramp = [0.4 * k / 999 for k in range(1000)]  # 0 -> 0.4 in 1 s
    assert not any(det.push(mu) for mu in ramp)
    assert det.energy == pytest.approx((0.4 / 999) ** 2 / 2)
    coarse = HaarSlipDetector(level=3, threshold=0.1)  # window of 8: d = 2^-1.5 * sum diff
    assert any(coarse.push(mu) for mu in _stick_slip(400))


# --------------------------------------------------------------------------- the controller
def test_motor_names_give_fingers_and_abduction() -> None:
    names = ("thumb_fe", "index_fe", "ring_little_fe", "thumb_aa", "m4")
    assert motor_fingers(names) == (("thumb",), ("index",), ("ring", "little"), (), ())
    c = SensorimotorController(limits(names), dt=DT)
    assert c.abduction == (False, False, False, True, False)
    assert set(FINGERS) >= {f for fs in c.fingers for f in fs}


def test_the_admittance_yields_the_reference_by_f_over_k_open_loop_does_not() -> None:
    """A finger held at 1.0 rad with its posture pinned at 1.2 rad reads a steady 1 N: during
    the probe (K = k_init = 5 N/rad) the reference settles at 1.2 - 1/5 = 1.0 rad."""
    p = SensorimotorParams(n_samples=1000, probe_force=12.0)
    refs = {}
    for mode in ("sensorimotor", "open_loop"):
        c = SensorimotorController(limits(), p, dt=DT)
        c.reset(frame(0.0, [1.0] * 3))
        c.set_mode(mode)
        c.set_reference(1.2, motor=1)
        for k in range(300):
            c.tick(frame(k * DT, [1.0] * 3, {"index": TipContact(1.0, 0.0)}))
        tel = c.telemetry()
        assert tel["finger_state"][1] == PROBE
        refs[mode] = tel["motor_ref"][1]
    assert refs["sensorimotor"] == pytest.approx(1.2 - 1.0 / 5.0, abs=1e-6)
    assert refs["open_loop"] == pytest.approx(1.2)


@pytest.mark.parametrize(("k_obj", "cls", "f_init"), [(1.0, 1, 1.0), (5.0, 2, 2.0), (20.0, 3, 3.0)])
def test_contact_estimates_the_spring_and_grips_at_its_class_force(k_obj, cls, f_init) -> None:
    """eq 8-10 on the spring read back its stiffness; without shear the grip settles at the
    class's initial force (003 §III-C2: soft 1 N, medium 2 N, hard 3 N)."""
    c, log, th = spring_grasp(k_obj=k_obj, seconds=2.5)
    tel = log[-1]
    assert tel["finger_state"] == [GRIP] * 3
    assert tel["object_stiffness"][0] == pytest.approx(k_obj, rel=1e-6)
    assert tel["stiffness_class"] == [cls] * 3
    assert tel["f_normal"][0] == pytest.approx(f_init, rel=0.02)


def test_a_soft_object_is_squeezed_less_than_under_open_loop_position_control() -> None:
    """003's egg: on a 1 N/mm object the reflex stops at the soft class's 1 N, position
    control (M1) presses the posture into it."""
    _, log_r, th_r = spring_grasp("sensorimotor", k_obj=1.0, seconds=2.5)
    _, log_p, th_p = spring_grasp("open_loop", k_obj=1.0, seconds=2.5)
    dent_r, dent_p = (th_r[0] - THETA_C) * TIP_MM, (th_p[0] - THETA_C) * TIP_MM  # [mm]
    assert dent_r == pytest.approx(1.0, rel=0.02)  # 1 N at 1 N/mm
    assert dent_p > 5.0 * dent_r
    assert log_p[-1]["f_normal"][0] > 5.0 * log_r[-1]["f_normal"][0]


@pytest.mark.parametrize(("zeta", "target"), [(0.8, 0.32), (0.7, 0.28), (0.6, 0.24)])
def test_k_rises_while_the_ratio_exceeds_the_target_then_holds_it(zeta, target) -> None:
    """A load ramp (shear 0 -> 1.5 N over 0.75 s, 003 Fig. 4's push) on a medium object: K
    rises while mu > mu_s zeta_p, and 1.5 s later the ratio is held at the target (Fig. 4-5:
    0.32, 0.28, 0.24) with f_normal = shear / target."""
    load = 1.5
    _, log, _ = spring_grasp(
        k_obj=5.0,
        shear=lambda t: 0.0 if t < 1.5 else min((t - 1.5) * 2.0, load),
        seconds=3.8,
        params=SensorimotorParams(zeta_p=zeta, zeta_min=min(0.6, zeta)),
    )
    ramp = log[1500:2250]
    over = [(a, b) for a, b in zip(ramp, ramp[1:], strict=False) if b["ratio"][0] > target + 0.01]
    assert len(over) > 100
    assert all(b["k_virtual"][0] > a["k_virtual"][0] for a, b in over)
    end = log[-1]
    assert end["zeta_p"] == pytest.approx(zeta)
    assert end["ratio"][0] == pytest.approx(target, abs=0.003)
    assert end["f_normal"][0] == pytest.approx(load / target, rel=0.01)


def _gripped(p: SensorimotorParams | None = None, fn: float = 2.0) -> SensorimotorController:
    """A controller whose three fingers grip at fixed angles, each reading `fn` [N] and a
    shear 0.3 `fn`, which is their shear reference (``settle_time`` 0: taken at the probe's
    end)."""
    p = replace(p or SensorimotorParams(), settle_time=0.0)
    c = SensorimotorController(limits(), p, dt=DT)
    c.reset(frame(0.0, [0.7] * 3))
    tc = {f: TipContact(fn, 0.3 * fn) for f in NAMES}
    for k in range(50):
        c.tick(frame(k * DT, [0.7] * 3, tc))
    assert c.telemetry()["finger_state"] == [GRIP] * 3
    return c


def test_stick_slip_lowers_zeta_p_by_steps_down_to_its_minimum() -> None:
    c = _gripped()
    t0, fn = 0.05, 2.0
    zetas = []
    for k, mu in enumerate(_stick_slip(1200, drop_every=150)):  # a slip every 0.15 s
        tc = {"thumb": TipContact(fn, mu * fn), "index": TipContact(fn, 0.3 * fn)}
        tc["middle"] = TipContact(fn, 0.3 * fn)
        c.tick(frame(t0 + k * DT, [0.7] * 3, tc))
        zetas.append(c.telemetry()["zeta_p"])
    assert zetas[149] == pytest.approx(0.8)  # before the first drop
    assert zetas[150] == pytest.approx(0.7)  # 003 Fig. 7b: 0.8 -> 0.7 at the slip
    assert zetas[449] == pytest.approx(0.7)  # the drop at 300 is within slip_refractory
    assert zetas[450] == pytest.approx(0.6)
    assert min(zetas) == pytest.approx(0.6)  # never below zeta_min
    assert c.slip_events == 4  # drops 150, 450, 750, 1050 (0.2 s refractory)
    assert c.telemetry()["ratio_target"] == pytest.approx(0.24)


def test_a_smooth_load_ramp_is_no_slip() -> None:
    c = _gripped()
    for k in range(1000):
        mu = 0.3 + 0.3 * k / 999
        tc = {f: TipContact(2.0, 2.0 * mu) for f in NAMES}
        c.tick(frame(0.05 + k * DT, [0.7] * 3, tc))
        assert c.telemetry()["slip"] == [0.0] * 3
    assert c.telemetry()["zeta_p"] == pytest.approx(0.8)
    assert c.slip_events == 0


def test_eq13_every_finger_steps_its_stiffness_by_the_largest_increment() -> None:
    """The thumb's load ratio (its shear over the settled 1.2 N, per normal) is over the
    target, the index's on it: both K rise by the thumb's dK."""
    p = SensorimotorParams(k_sd=0.0, ratio_cutoff=1000.0, f_init_hard=2.5)
    c = _gripped(p, fn=4.0)  # hard (nothing moved): the floor 0.32 * 2.5 / 4 = 0.2
    k_before = list(c.telemetry()["k_virtual"])
    tc = {"thumb": TipContact(4.0, 1.2 + 2.0), "index": TipContact(4.0, 1.2 + 1.28)}
    tc["middle"] = TipContact(4.0, 1.2 + 1.28)
    c.tick(frame(0.05, [0.7] * 3, tc))
    tel = c.telemetry()
    steps = [a - b for a, b in zip(tel["k_virtual"], k_before, strict=True)]
    assert steps[0] == pytest.approx(tel["delta_k"]) and tel["delta_k"] > 0.0
    assert steps[1] == pytest.approx(steps[0]) and steps[2] == pytest.approx(steps[0])
    # the thumb's own eq 6 increment on its filtered ratio (filter: a = exp(-2 pi 1000 T))
    a = math.exp(-2.0 * math.pi * 1000.0 * DT)
    mu_f = a * 0.2 + (1 - a) * 0.5  # from the floor's 0.2 (no load before)
    assert tel["delta_k"] == pytest.approx(DT * 300.0 * (mu_f - 0.32), rel=1e-6)


def test_k_never_grows_beyond_the_12_newton_limit() -> None:
    c = _gripped(fn=12.5)
    k0 = c.telemetry()["k_virtual"][0]
    for k in range(200):
        tc = {f: TipContact(12.5, 10.0) for f in NAMES}  # ratio 0.8, far over the target
        c.tick(frame(0.05 + k * DT, [0.7] * 3, tc))
    assert c.telemetry()["k_virtual"][0] <= k0


def test_tip_posture_closes_thumb_index_and_the_abduction_only() -> None:
    names = ("thumb", "index", "middle", "ring", "little", "thumb_aa")
    c = SensorimotorController(limits(names), dt=DT)
    c.reset(frame(0.0, [0.0] * 6))
    for k in range(2000):
        c.tick(frame(k * DT, [0.0] * 6, intent=Intent("close", "tip", t=0.0)))
    ref = c.telemetry()["motor_ref"]
    assert ref == pytest.approx([TRAVEL, TRAVEL, 0.0, 0.0, 0.0, TRAVEL])
    assert c.grasp == "tip"


def test_open_releases_the_grip_and_resets_the_margin() -> None:
    c = _gripped()
    c.zeta = 0.6
    c.set_mode("open")
    c.tick(frame(0.1, [0.7] * 3, {f: TipContact(2.0, 0.6) for f in NAMES}))
    tel = c.telemetry()
    assert tel["finger_state"] == [0.0] * 3 and tel["zeta_p"] == pytest.approx(0.8)
    c.tick(frame(0.2, [0.7] * 3, intent=Intent("close", "power", t=0.2)))
    assert c.mode == "sensorimotor"  # a close intent leaves open for the operator's mode


def test_hold_keeps_the_reflex_of_the_mode_before_it() -> None:
    """``hold`` freezes the posture; K keeps adapting after ``sensorimotor``, not after
    ``open_loop`` (003's M1 has no reflex)."""
    over = {f: TipContact(2.0, 1.0) for f in NAMES}  # ratio 0.5 > 0.32
    for before, rises in (("sensorimotor", True), ("open_loop", False)):
        c = _gripped()
        c.set_mode(before)
        c.set_mode("hold")
        k0 = c.telemetry()["k_virtual"][0]
        for k in range(100):
            c.tick(frame(0.05 + k * DT, [0.7] * 3, over))
        assert (c.telemetry()["k_virtual"][0] > k0) == rises, before
        assert c.telemetry()["mode"] == "hold"


def test_watchdog_open_reaches_open_and_hold_is_safe_at_once() -> None:
    c = _gripped()
    c.watchdog_enter("hold", 0.5)
    assert c.mode == "hold" and c.watchdog_safe() is not None
    c.watchdog_leave()
    assert c.mode == "sensorimotor" and c.watchdog_safe() is None
    c.watchdog_enter("open", 0.5)
    t = 0.1
    while c.watchdog_safe() is None and t < 5.0:
        c.tick(frame(t, [0.7] * 3))
        t += DT
    safe = c.watchdog_safe()
    assert safe is not None and safe["closure"] == 0.0
    c.watchdog_leave()
    assert c.mode == "sensorimotor"


# --------------------------------------------------------------------------- refusals
@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"mu_s": -0.1}, r"params\.mu_s.*\[0\.05, 2\.0\] -"),
        ({"zeta_p": 1.5}, r"params\.zeta_p"),
        ({"slip_threshold": math.nan}, r"params\.slip_threshold"),
        ({"f_max": 20.0}, r"params\.f_max.*12\.0\] N"),
        ({"f_init_soft": 2.0}, r"params\.f_init_soft.*\[0\.1, 1\.5\] N"),
        ({"zeta_min": 0.9}, r"params\.zeta_min: must be <= zeta_p"),
        ({"haar_level": 1.5}, r"haar_level.*whole"),
        ({"k_p": math.inf}, r"params\.k_p"),
    ],
)
def test_bad_params_are_refused_naming_the_field_and_nothing_changes(changes, match) -> None:
    c = SensorimotorController(limits(), dt=DT)
    before = c.params
    with pytest.raises(ParameterError, match=match):
        c.set_params(**changes)
    assert c.params is before
    with pytest.raises(ParameterError, match=match.split(r"\.")[-1].split(".")[0]):
        SensorimotorParams(**changes).validate()


def test_unknown_param_mode_reference_and_limits_are_refused() -> None:
    c = SensorimotorController(limits(), dt=DT)
    with pytest.raises(DeclarationError, match="params.gain.*valid"):
        c.set_params(gain=1.0)
    with pytest.raises(DeclarationError, match="mode"):
        c.set_mode("reflex")
    with pytest.raises(ParameterError, match=r"q_ref of motor 1.*\[0\.0, 1\.5\] rad"):
        c.set_reference(2.0, motor=1)
    with pytest.raises(ParameterError, match="motor must be in"):
        c.set_reference(1.0, motor=3)
    with pytest.raises(ParameterError, match="dt"):
        SensorimotorController(limits(), dt=0.0)
    bad = ActuatorLimits(np.ones(3), np.ones(3), np.array([[0.0, 1.0], [1.0, 1.0], [0.0, 1.0]]))
    with pytest.raises(ParameterError, match=r"limits.angle_range\[1\]\[1\]"):
        SensorimotorController(bad, dt=DT)


def test_non_finite_or_negative_tactile_readings_are_rejected_without_raising() -> None:
    c = _gripped()
    before = c.telemetry()["f_normal"][0]
    for k, bad in enumerate(
        [TipContact(math.nan, 0.1), TipContact(1.0, -0.5), TipContact(math.inf, 0.0)]
    ):
        c.tick(frame(0.05 + k * DT, [0.7] * 3, {"thumb": bad, "index": TipContact(2.0, 0.6)}))
        assert c.telemetry()["f_normal"][0] == before  # the last valid reading kept
    assert c.rejected_inputs == 3
    with pytest.raises(ParameterError, match="motor_angle"):
        c.tick(frame(0.1, [0.7, math.nan, 0.7]))


def test_fuzzed_ticks_never_raise_and_stay_within_the_current_limits() -> None:
    rng = np.random.default_rng(3)
    names = ("thumb", "index", "middle", "ring", "little", "thumb_abd")
    c = SensorimotorController(limits(names, i_max=0.7), dt=DT)
    c.reset(frame(0.0, np.zeros(6)))
    intents = [Intent("close", g) for g in ("power", "tip", "tripod", "lateral")]
    intents += [Intent("open"), Intent("hold"), Intent("release")]
    intent = None
    for k in range(3000):
        if k % 97 == 0:
            intent = Intent(**{**intents[rng.integers(len(intents))].__dict__, "t": k * DT})
        if k % 331 == 0:
            c.set_mode(MODES[rng.integers(len(MODES))])
        if k % 503 == 0:
            c.set_params(zeta_p=float(rng.uniform(0.6, 1.0)), zeta_min=0.6)
        q = rng.uniform(-0.5, 2.0, 6)  # beyond the travel at both ends too
        scale = 10.0 ** rng.uniform(-3, 3, 5)
        tc = {f: TipContact(float(rng.uniform(0, 1) * scale[i]), float(rng.uniform(0, 2) * scale[i]))
              for i, f in enumerate(names[:5]) if rng.uniform() < 0.8}  # fmt: skip
        cmd = c.tick(frame(k * DT, q, tc, intent)).motor_current
        assert cmd.shape == (6,) and np.all(np.isfinite(cmd)) and np.all(np.abs(cmd) <= 0.7)
        tel = c.telemetry()
        assert 0.6 - 1e-12 <= tel["zeta_p"] <= 1.0
        assert all(0.5 <= k_ <= 200.0 for k_ in tel["k_virtual"])


# --------------------------------------------------------------------------- declaration
def test_the_declaration_matches_the_params_the_telemetry_and_its_laws() -> None:
    d = SensorimotorParams()
    assert {p.name: p.default for p in SPEC.params} == {
        p.name: float(getattr(d, p.name)) for p in PARAMS
    }
    assert (d.mu_s, d.zeta_p, d.zeta_min, d.zeta_step, d.slip_threshold) == (
        0.4,
        0.8,
        0.6,
        0.1,
        0.1,
    )
    assert (d.soft_max, d.hard_min, d.f_max) == (2.0, 15.0, 12.0)
    c = SPEC.build(limits(), None, DT)
    tel = c.telemetry()
    assert set(tel) == {s.name for s in SPEC.telemetry}
    for s in SPEC.telemetry:
        assert isinstance(tel[s.name], list) == s.motors, s.name
        if s.motors:
            assert len(tel[s.name]) == 3
    assert SPEC.param_values(c) == {p.name: p.default for p in SPEC.params}
    rigid = _gripped().telemetry()  # fingers that did not move: eq 8 gives +inf
    assert rigid["object_stiffness"] == [1e9] * 3 and rigid["stiffness_class"] == [3.0] * 3
    json.dumps(rigid, allow_nan=False)  # JSON-ready (the published state)
    names = {p.name for p in SPEC.params}
    for law in SPEC.laws:
        assert set(law.placeholders()) <= names and law.result in tel
    assert SPEC.default_mode == "sensorimotor" and {"open_loop", "open", "hold"} <= set(MODES)


def test_the_hands_closing_order_delays_each_motors_posture() -> None:
    """``ActuatorLimits.close_delay`` (003's hand: the thumb A/A before the flexion motors,
    sim/hands/hit.py): a delayed motor's posture starts closing that long after the close
    intent, and every posture opens at once."""
    names = ("thumb_fe", "thumb_aa", "index_fe")
    lim = limits(names)
    delayed = ActuatorLimits(
        current_limit=lim.current_limit,
        torque_per_amp=lim.torque_per_amp,
        angle_range=lim.angle_range,
        names=names,
        close_delay=np.array([0.3, 0.0, 0.3]),
    )
    c = SensorimotorController(delayed, dt=DT)
    q = np.zeros(3)
    c.reset(frame(0.0, q))
    close = Intent("close", "power", t=0.0)
    refs = []
    for k in range(600):
        c.tick(frame(k * DT, q, intent=close))
        refs.append(list(c.telemetry()["motor_ref"]))  # type: ignore[arg-type]
    r = np.array(refs)
    rate = SensorimotorParams().closure_rate * TRAVEL  # [rad/s] of the posture
    assert r[299, 0] == 0.0 and r[299, 2] == 0.0  # F/E: not before 0.3 s
    assert r[299, 1] == pytest.approx(0.3 * rate, rel=0.01)  # A/A: at once
    assert r[-1, 0] == pytest.approx(0.3 * rate, rel=0.02)  # F/E: 0.3 s of closing by 0.6 s
    opening = Intent("open", t=0.6)
    c.tick(frame(0.6, q, intent=opening))
    after = np.array(c.telemetry()["motor_ref"])  # type: ignore[arg-type]
    assert np.all(after < r[-1] - 0.9 * rate * DT)  # every posture opens at once


@pytest.mark.parametrize("bad", [-0.1, MAX_CLOSE_DELAY + 0.1, math.nan])
def test_a_closing_delay_out_of_range_is_refused_naming_the_motor(bad: float) -> None:
    lim = limits(("thumb_fe", "index_fe"))
    lim = ActuatorLimits(
        current_limit=lim.current_limit,
        torque_per_amp=lim.torque_per_amp,
        angle_range=lim.angle_range,
        names=lim.names,
        close_delay=np.array([0.0, bad]),
    )
    with pytest.raises(ParameterError, match=r"limits.close_delay\[1\] \(index_fe\)"):
        SensorimotorController(lim, dt=DT)


def test_f_max_is_a_ceiling_of_the_normal_force() -> None:
    """A finger pressing more than f_max is brought back to it by its own eq 6 (sim/hands/
    hit.py's mug: the tips at their friction cone pressed 14-15 N, above 003's 12 N, while K
    only stopped growing). Here a 2 N shear holds the grip at 2 / 0.32 = 6.25 N; f_max lowered
    to 4 N mid-grip brings every finger to 4 N (K only frozen would keep 6.25 N). The shear
    is a load: it rises over 0.5 s from 1 s after the close, once the grip has settled."""
    c = SensorimotorController(limits(), dt=DT)
    th = np.zeros(3)
    c.reset(frame(0.0, th))
    close = Intent("close", "power", t=0.0)
    fns = []
    for k in range(6000):
        t = k * DT
        if k == 3000:
            c.set_params(f_max=4.0)
        fn = 5.0 * TIP_MM * np.maximum(th - THETA_C, 0.0)
        ft = min(max(t - 1.0, 0.0) * 4.0, 2.0)  # a load ramp: no slip (a step would be one)
        tc = {f: TipContact(float(fn[i]), ft if fn[i] > 0.0 else 0.0) for i, f in enumerate(NAMES)}
        cmd = c.tick(frame(t, th, tc, close)).motor_current
        th = np.clip(th + DT / B * (cmd - LEVER * fn), 0.0, TRAVEL)
        fns.append(fn.copy())
    f = np.array(fns)
    target = 2.0 / ratio_target(0.4, 0.8)
    np.testing.assert_allclose(f[2500:3000].mean(axis=0), target, rtol=0.03)
    np.testing.assert_allclose(f[-500:].mean(axis=0), 4.0, atol=0.1)
    assert f[-500:].max() < 4.2


# --------------------------------------------------------------------------- the choices
def test_the_posture_stops_contact_margin_past_the_contact_under_the_reflex_only() -> None:
    """003's reach-to-grasp: the posture closes until the tip touches (THETA_C), then holds
    contact_margin past it; eq 4's f/K sets the force. Position control (M1) closes to the
    travel's end. Once the object is gone (no contact for release_time) the posture closes on."""
    p = SensorimotorParams(contact_margin=0.2)
    c, log, th = spring_grasp("sensorimotor", k_obj=5.0, seconds=3.5, params=p)
    _, log_p, th_p = spring_grasp("open_loop", k_obj=5.0, seconds=2.5, params=p)
    p_u = replace(p, contact_margin=100.0)
    _, log_u, _ = spring_grasp("sensorimotor", k_obj=5.0, seconds=2.5, params=p_u)
    # the contact's motor angle is THETA_C within one tick's motion (1 mrad)
    assert max(t["motor_ref"][0] for t in log) <= THETA_C + 0.2 + 1e-3
    # uncapped, the reference overshoots it (the posture runs on; K falls to the 2 N)
    assert max(t["motor_ref"][0] for t in log_u) > THETA_C + 0.2 + 0.01
    assert log_p[-1]["motor_ref"][0] == pytest.approx(TRAVEL)
    # medium: f_init 2 N, approached from below (near the cap's bound 200 N/rad * 0.2 rad over
    # 1 + 200 * LEVER / track_stiffness: 2.35 N, eq 4's loop gain is low)
    assert 1.8 <= log[-1]["f_normal"][0] <= 2.04
    # the object removed: the finger is free after release_time, the cap lifted
    for k in range(500):
        c.tick(frame(3.5 + k * DT, th, {f: TipContact(0.0, 0.0) for f in NAMES}))
    tel = c.telemetry()
    fs, ref = tel["finger_state"], tel["motor_ref"]
    assert isinstance(fs, list) and isinstance(ref, list)
    assert fs[0] == 0 and ref[0] == pytest.approx(TRAVEL)


def test_the_shear_at_the_grip_settling_is_no_load_a_later_shear_is() -> None:
    """A 1 N shear from the first contact (a finger sliding its tip along the object as it
    curls) leaves the grip at the class force (medium: 2 N; read as load it would be
    1 / 0.32 = 3.1 N); 1 N more, ramped in after the grip settled, holds 1 / 0.32 over it."""
    c, log, _ = spring_grasp(
        k_obj=5.0,
        shear=lambda t: 1.0 + min(max(t - 2.0, 0.0) * 2.0, 1.0),
        seconds=4.5,
    )
    at2 = log[1999]
    assert at2["shear_ref"][0] == pytest.approx(1.0)
    assert at2["f_normal"][0] == pytest.approx(2.0, rel=0.02)
    assert log[-1]["f_normal"][0] == pytest.approx(1.0 / 0.32, rel=0.02)


def _probe_class(extra: dict) -> float:
    """One finger touched at 0.7 rad, its force rising 0 -> 2 N over the probe while the motor
    turns 0.05 rad (the cable stretching); `extra` the hand's sensors. Its class."""
    c = SensorimotorController(limits(), dt=DT)
    c.reset(frame(0.0, [0.7] * 3))
    for k in range(30):
        q = np.full(3, 0.7 + 0.05 * k / 30)
        tc = {"thumb": TipContact(0.1 + 0.07 * k, 0.0)}
        c.tick(
            ControlFrame(
                t=k * DT,
                dt=DT,
                motor_angle=q,
                motor_current=np.zeros(3),
                tip_contact=tc,
                extra=extra,
            )
        )
    cls = c.telemetry()["stiffness_class"]
    assert isinstance(cls, list)
    return float(cls[0])


def test_eq8_reads_the_published_joint_angles_not_the_cable() -> None:
    """Through the motor angle the stretching cable reads as travel: 0.6 N over 2 mm, soft.
    With the hand's joint angles (``extra["joint_angle"]``) still, nothing yielded: hard.
    Joint angles that are not finite are rejected and eq 8 falls back to the motor angle."""
    assert _probe_class({}) == 1
    assert _probe_class({"joint_angle": np.full((5, 2), 0.4)}) == 3
    assert _probe_class({"joint_angle": np.full((5, 2), np.nan)}) == 1
