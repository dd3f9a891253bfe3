"""One scripted slip-reflex trial of 000 §III-IV on the plant (the SoftHand on its arm).

::

    approach   the SoftHand's pinch from above (``sim/hands/softhand.py`` PINCH_GRASPS, the
               default: the thumb tip against the index, middle and ring tips, so that the
               two F/T tips carry the grip as 000's ThimbleSenses, docs/slip_reflex.md) or
               its side grasp (``grasp="side"``, GRASPS, as the console), plus
               ``approach_dy``; hand released (``open``)
    grasp      the mode's controller closes the hand with I_FF; the reflex arms by itself
               once the grasp settles (or at lift-off at the latest, 000: "during Lift-off")
    lift       15 cm, minimum jerk
    hold       the arm holds
    push       the object's centre of mass is pushed (``server.disturbances``, the engine's
               force disturbance), downwards by default: it loads the grasp along the slip
    hold       after the push
    place      back down by the lift height (``place``)

The closed loop is the project's control step (``sim.control_loop``) with the reflex's frame:
:func:`slip_control_step` reads the sensors into a :class:`~controllers.slip_reflex.SlipFrame`
(``sim.slip_adapter.slip_frame``: the ordinary control frame plus the fingertip contacts with
their torsion, which ``control_step``'s frame does not carry), ticks the controller and sends
its command through ``sim.control_loop.apply_currents`` (per-motor clip, non-finite -> 0 A).

**In-loop current noise** (000 Fig. 7, footnote 7). The plant's current loop is a clean
first-order lag (``current_bandwidth`` 200 Hz): its sensor noise (0.01 A) is only on the
reading, so the drive current follows the command exactly. On the real board the loop closes
on the noisy sensor, so the drive current is the command *minus* the sensor noise within the
loop's bandwidth. ``current_noise`` > 0 emulates that: a fresh N(0, sigma) [A] per 1 ms tick
is subtracted from the command before the plant's current-loop lag.

Deterministic for a given configuration: the plant's own seed drives its sensor noise, a
separate ``numpy`` generator with the same seed the in-loop current noise.
Units: forces [N], currents [A], angles [rad], K paper Nm/rad, lengths [m], times [s].
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers.disturbance import load_disturbance
from controllers.slip_reflex import SlipReflexController
from controllers.slip_reflex_params import SlipReflexParams, gain_set
from controllers.slippage import SlippageParams, slippage_index
from server.disturbances import ObjectDisturbances
from server.experiments.identification_sweeps import DEFAULT_PARAMS_PATH
from sim.adapters import actuator_limits, control_period
from sim.control_loop import StepResult, apply_currents
from sim.errors import ConfigError
from sim.hands.softhand import HAND, PINCH_GRASPS
from sim.objects import Grasp
from sim.plant import Plant
from sim.scene import SceneConfig
from sim.slip_adapter import slip_frame, true_friction

#: Trace sampling period [s].
TRACE_DT = 0.002
#: Relative speed of the object in the palm frame above which it counts as slipping [m/s]
#: (our choice: 2 cm/s, ~10x the creep of a steady hold, docs/model.md "Grasp creep").
SLIP_SPEED = 0.02
#: A slip event lasts at least this long [s] (debounce of the speed test).
SLIP_MIN_TIME = 0.01
#: Lowest lift that counts as "lifted" [m]: two thirds of the 15 cm lift.
LIFTED_HEIGHT = 0.10
#: Grasps of a trial, the default first: the 000-like pinch (``PINCH_GRASPS``, the reflex
#: gains of ``GAIN_SETS["pinch"]``) or the SoftHand's side grasp (``GRASPS``, as the console;
#: the dataclass defaults).
GRASP_KINDS = ("pinch", "side")


@dataclass(frozen=True)
class TrialConfig:
    """One trial.

    Attributes:
        object_name: Library object (``block_tape``, ``block_wood``, ``block_sandpaper``,
            ``tied_blocks``).
        mode: Reflex mode: ``baseline`` (I_FF only), ``current``, ``pose``, ``impedance``.
        i_ff: Feed-forward grasp current I_FF [A].
        gains: Flat overrides of :class:`SlipReflexParams` (``c_f``, ``c_p``, ...), on top
            of the grasp's gain set (``controllers.slip_reflex_params.GAIN_SETS[grasp]``).
        mu_t: Translational friction the reflex uses [-] (the Slide phase's estimate); None:
            the model's own (``sim.slip_adapter.true_friction``).
        mu_r: Rotational friction the reflex uses [m]; None: the model's own.
        grasp: ``pinch`` (``PINCH_GRASPS``, the thumb tip against the index, middle and
            ring tips; the default) or ``side`` (the SoftHand's ``GRASPS``, palm and fingers
            wrapped round the block); it also picks the reflex's gain set.
        approach_dy: Palm offset along y added to the grasp [m] (0: the grasp's own).
        approach_time: Approach segment [s].
        grasp_time: From the grasp command to the lift [s].
        lift_height: Lift [m] (000: 15 cm).
        lift_time: Lift duration [s].
        hold_time: Hold before the push [s].
        push_force: Push magnitude [N] (0: no push).
        push_direction: Push direction, world (3,) [-] (normalised).
        push_time: Push duration [s].
        after_push_time: Hold after the push [s].
        place: Put the object back down (``place`` by the lift height).
        place_time: Place duration [s].
        current_noise: In-loop current noise sigma [A] (module docstring); 0: the plant's
            clean loop.
        added_mass: Mass added to the object before the trial [kg] (same for every
            surface: the blocks stay alike in shape and weight).
        stop_when_lost: End the trial after the lift or a later phase that leaves the object
            below :data:`LIFTED_HEIGHT` (it is lost: the arm stands still above it); the
            quick runs use it, the result's ``held_in_air`` is the same.
        seed: Plant sensor noise and in-loop noise seed.
    """

    object_name: str = "block_tape"
    mode: str = "impedance"
    i_ff: float = 0.45
    gains: Mapping[str, float] = field(default_factory=dict)
    mu_t: float | None = None
    mu_r: float | None = None
    grasp: str = "pinch"
    approach_dy: float = 0.0
    approach_time: float = 3.0
    grasp_time: float = 1.5
    lift_height: float = 0.15
    lift_time: float = 2.0
    hold_time: float = 1.0
    push_force: float = 0.0
    push_direction: tuple[float, float, float] = (0.0, 0.0, -1.0)
    push_time: float = 0.3
    after_push_time: float = 1.0
    place: bool = True
    place_time: float = 2.0
    current_noise: float = 0.0
    added_mass: float = 0.0
    stop_when_lost: bool = False
    seed: int = 0

    def __post_init__(self) -> None:
        if self.grasp not in GRASP_KINDS:
            raise ConfigError(f"trial: grasp must be one of {GRASP_KINDS}, got {self.grasp!r}")

    @property
    def grasps(self) -> dict[str, Grasp]:
        """The scene's per-object grasp overrides for this trial."""
        return {**HAND.grasps, **PINCH_GRASPS} if self.grasp == "pinch" else dict(HAND.grasps)

    @property
    def reflex_gains(self) -> dict[str, float]:
        """The gains the trial's reflex runs with: the grasp's gain set, then ``gains``."""
        return {**gain_set(self.grasp), **dict(self.gains)}

    @property
    def label(self) -> str:
        """``object/mode`` plus the noise when set."""
        s = f"{self.object_name}/{self.mode}"
        return s + (f"/noise {self.current_noise:g} A" if self.current_noise else "")


@dataclass(frozen=True)
class TrialResult:
    """Trace (every :data:`TRACE_DT`, each (n,)) and phase start times of one trial.

    Trace keys: t [s]; phase (index into ``phases``); height [m] (object above rest);
    rel_disp [m] (object displacement in the palm frame since lift-off); rel_speed [m/s];
    grip [N] (total normal force of the hand on the object); fn_thumb, fn_middle [N] (sensed
    tips' ||F_n||); f_slip [N] (sum over the sensed tips of ||F_t||/mu_T + ||tau||/mu_R: the
    normal force eq 1 needs, true friction); s_w [N]; current_cmd [A]; current [A] (drive
    current after the loop lag); stiffness [paper Nm/rad]; delta_q [rad]; motor_q [rad];
    armed [0/1]; pad_thumb, pad_middle [m] (the object's slip against each sensed tip since
    lift-off: the distance between the object's and the tip body's material points that
    met at the tip's contact centroid at lift-off; NaN without that contact, 0 before the
    lift); pad_speed [m/s] (the faster tip's rate of that slip).
    """

    config: TrialConfig
    phases: tuple[tuple[str, float], ...]
    trace: dict[str, np.ndarray]
    true_mu: tuple[float, float]
    dropped: bool
    final_height: float

    def window(self, *names: str) -> np.ndarray:
        """Mask of the trace samples in the named phases."""
        idx = [i for i, (n, _) in enumerate(self.phases) if n in names]
        return np.isin(self.trace["phase"], idx)

    def phase_start(self, name: str) -> float:
        """Start of the first phase `name` [s]."""
        return next(t for n, t in self.phases if n == name)


def contact_centroid(plant: Plant, geom: int) -> np.ndarray | None:
    """Force-weighted centroid (3,) [m] (world) of the contacts of hand geom `geom` with the
    object, None without one."""
    d = plant.data
    obj = plant.monitor.is_object_geom
    acc, w = np.zeros(3), 0.0
    for j in range(d.ncon):
        con = d.contact[j]
        g1, g2 = int(con.geom[0]), int(con.geom[1])
        if con.efc_address < 0 or not ((g1 == geom and obj[g2]) or (g2 == geom and obj[g1])):
            continue
        fn = abs(float(d.efc_force[con.efc_address]))
        acc += fn * con.pos
        w += fn
    return acc / w if w > 1e-6 else None


class PadTracker:
    """The object's slip against one sensed tip body since :meth:`start`: the material points
    of object and tip that coincide at the tip's contact centroid then, and their distance
    later (a slide or a spin at the pad; the tip yielding with the object is not slip)."""

    def __init__(self, plant: Plant, finger: str) -> None:
        m = plant.model
        self.plant = plant
        self.geom = plant.monitor.tip_geoms[finger]
        self.tip = int(m.geom_bodyid[self.geom])
        self.obj = m.body("object").id
        self._b: tuple[np.ndarray, np.ndarray] | None = None

    def start(self) -> None:
        """Latch the contact point (no contact: :meth:`slip` is NaN)."""
        d = self.plant.data
        x = contact_centroid(self.plant, self.geom)
        if x is None:
            self._b = None
            return
        bo = d.xmat[self.obj].reshape(3, 3).T @ (x - d.xpos[self.obj])
        bt = d.xmat[self.tip].reshape(3, 3).T @ (x - d.xpos[self.tip])
        self._b = (bo, bt)

    def slip(self) -> np.ndarray:
        """Object's material point minus the tip's (3,) [m], world (NaN without a latched
        contact)."""
        if self._b is None:
            return np.full(3, np.nan)
        d = self.plant.data
        bo, bt = self._b
        xo = d.xpos[self.obj] + d.xmat[self.obj].reshape(3, 3) @ bo
        xt = d.xpos[self.tip] + d.xmat[self.tip].reshape(3, 3) @ bt
        return np.asarray(xo - xt)


def slip_control_step(
    plant: Plant, controller: SlipReflexController, offset: float = 0.0
) -> StepResult:
    """``sim.control_loop.control_step`` with the reflex's frame: sensors -> SlipFrame ->
    controller -> `offset` [A] added (the in-loop current noise) -> per-motor clip -> motors.
    Does not step the physics."""
    frame = slip_frame(plant, plant.read_sensors())
    cmd = controller.tick(frame)
    drive = cmd.motor_current + offset if offset else cmd.motor_current
    applied, fault = apply_currents(plant, drive)
    return StepResult(frame, cmd.motor_current, applied, fault)


def build_controller(plant: Plant, cfg: TrialConfig) -> SlipReflexController:
    """The reflex controller of `cfg` with the identified disturbance model and the friction
    it should use."""
    ctl = SlipReflexController(
        actuator_limits(plant),
        SlipReflexParams(i_ff=cfg.i_ff),
        load_disturbance(DEFAULT_PARAMS_PATH),
        control_period(plant),
    )
    gains = cfg.reflex_gains
    if gains:
        ctl.set_params(None, **gains)
    mu_t, mu_r = true_friction(plant)
    ctl.set_friction(cfg.mu_t if cfg.mu_t is not None else mu_t, cfg.mu_r or mu_r)
    return ctl


#: Per-tick observer of :func:`run_trial`: (phase name, plant, controller, this tick's step),
#: called after the controller's tick and before the physics step (the probes, 1 ms).
TickHook = Callable[[str, Plant, SlipReflexController, StepResult], None]


def run_trial(cfg: TrialConfig, on_tick: TickHook | None = None) -> TrialResult:
    """Run one trial (see the module docstring); `on_tick` sees every control tick."""
    plant = Plant(SceneConfig(object_name=cfg.object_name, seed=cfg.seed, grasps=cfg.grasps))
    if cfg.added_mass:
        plant.add_object_mass(cfg.added_mass)
    dist = ObjectDisturbances(plant)
    ctl = build_controller(plant, cfg)
    ctl.set_mode(cfg.mode)
    ctl.reset(slip_frame(plant, plant.read_sensors()))
    ctl.set_safe("open")
    rng = np.random.default_rng(cfg.seed)
    period = control_period(plant)
    m = plant.model
    palm = m.body("hand_palm").id
    obj = m.body("object").id
    true_mu = true_friction(plant)
    slip_params = SlippageParams(mu_t=true_mu[0], mu_r=true_mu[1], safety_margin=0.0)
    every = max(1, round(TRACE_DT / period))
    rows: list[tuple[float, ...]] = []
    phases: list[tuple[str, float]] = []
    ref: list[np.ndarray | None] = [None]

    def rel_pos() -> np.ndarray:
        d = plant.data
        R = d.xmat[palm].reshape(3, 3)
        return R.T @ (d.xpos[obj] - d.xpos[palm])

    prev = [rel_pos()]
    pads = {f: PadTracker(plant, f) for f in ("thumb", "middle")}
    pad_prev = {f: np.zeros(3) for f in pads}
    started = [False]

    def run(name: str, seconds: float) -> None:
        phases.append((name, plant.time))
        k = len(phases) - 1
        for i in range(round(seconds / period)):
            noise = -cfg.current_noise * float(rng.standard_normal()) if cfg.current_noise else 0.0
            step = slip_control_step(plant, ctl, noise)
            if on_tick is not None:
                on_tick(name, plant, ctl, step)
            dist.step()
            plant.step(plant.substeps)
            if i % every:
                continue
            p = rel_pos()
            speed = float(np.linalg.norm(p - prev[0])) / (every * period)
            prev[0] = p
            pad = {f: pt.slip() if started[0] else np.zeros(3) for f, pt in pads.items()}
            pad_speed = float(
                np.nanmax([np.linalg.norm(pad[f] - pad_prev[f]) for f in pads] + [0.0])
            ) / (every * period)
            pad_prev.update(pad)
            r0 = ref[0]
            disp = float(np.linalg.norm(p - r0)) if r0 is not None else 0.0
            c = step.frame.tip_contact if hasattr(step.frame, "tip_contact") else {}
            f_slip = 0.0
            for f in ("thumb", "middle"):
                tc = c.get(f)
                if tc is not None and tc.fn > slip_params.contact_force:
                    f_slip += slippage_index(tc, slip_params) + tc.fn
            tel = ctl.telemetry()
            rows.append(
                (
                    plant.time,
                    k,
                    plant.monitor.height(),
                    disp,
                    speed,
                    plant.monitor.grip_force,
                    c["thumb"].fn if "thumb" in c else 0.0,
                    c["middle"].fn if "middle" in c else 0.0,
                    f_slip,
                    ctl.s_w,
                    float(step.command[0]),
                    float(plant.data.act[0]),
                    ctl.stiffness,
                    float(tel["delta_q"]),  # type: ignore[arg-type]
                    float(step.frame.motor_angle[0]),
                    float(bool(tel["armed"])),
                    float(np.linalg.norm(pad["thumb"])),
                    float(np.linalg.norm(pad["middle"])),
                    pad_speed,
                )
            )

    plant.start_segment("approach", duration=cfg.approach_time, dy=cfg.approach_dy)
    run("approach", cfg.approach_time + 0.2)
    ctl.set_mode(cfg.mode)
    run("grasp", cfg.grasp_time)
    if cfg.mode != "baseline":
        ctl.arm()
    ref[0] = rel_pos()
    for pt in pads.values():
        pt.start()
    started[0] = True
    plant.start_segment("lift", duration=cfg.lift_time, height=cfg.lift_height)
    run("lift", cfg.lift_time)

    def lost() -> bool:
        """The object is below the lifted height in the arm's still pose: it cannot be held in
        the air any more (``summarise``'s ``held_in_air`` is decided)."""
        return cfg.stop_when_lost and plant.monitor.height() < LIFTED_HEIGHT

    plant.start_segment("hold", duration=600.0)
    if not lost():
        run("hold", cfg.hold_time)
    if cfg.push_force > 0.0 and not lost():
        dist.apply_force(cfg.push_force, np.array(cfg.push_direction), cfg.push_time)
        run("push", cfg.push_time)
        run("after_push", cfg.after_push_time)
    if cfg.place and not lost():
        plant.start_segment("place", duration=cfg.place_time, height=cfg.lift_height)
        run("place", cfg.place_time)
    names = (
        "t phase height rel_disp rel_speed grip fn_thumb fn_middle f_slip s_w current_cmd "
        "current stiffness delta_q motor_q armed pad_thumb pad_middle pad_speed"
    ).split()
    arr = np.array(rows)
    trace = {n: arr[:, i] for i, n in enumerate(names)}
    st = plant.object_status()
    return TrialResult(cfg, tuple(phases), trace, true_mu, bool(st.dropped), float(st.height))


def slip_intervals(speed: np.ndarray, dt: float = TRACE_DT) -> list[tuple[int, int]]:
    """Sample ranges [first, last] of the intervals with the palm-frame speed above
    :data:`SLIP_SPEED` for at least :data:`SLIP_MIN_TIME` (`speed` (n,) [m/s] sampled every
    `dt` [s])."""
    fast = np.append(np.asarray(speed) > SLIP_SPEED, False)
    n_min = max(1, math.ceil(SLIP_MIN_TIME / dt))
    out: list[tuple[int, int]] = []
    start = -1
    for i, f in enumerate(fast):
        if f and start < 0:
            start = i
        elif not f and start >= 0:
            if i - start >= n_min:
                out.append((start, i - 1))
            start = -1
    return out


def slip_events(speed: np.ndarray, dt: float = TRACE_DT) -> int:
    """Number of :func:`slip_intervals` of `speed` (n,) [m/s] sampled every `dt` [s]."""
    return len(slip_intervals(speed, dt))


def _r(x: float, nd: int = 4) -> float | None:
    v = float(x)
    return round(v, nd) if math.isfinite(v) else None


def _pad_max(a: dict[str, np.ndarray], w: np.ndarray) -> dict[str, float | None]:
    """Largest slip against each sensed tip in window `w` [m] (None: no contact latched)."""
    out: dict[str, float | None] = {}
    for f in ("thumb", "middle"):
        x = a[f"pad_{f}"][w]
        out[f] = _r(float(np.max(x))) if x.size and np.all(np.isfinite(x)) else None
    return out


def summarise(res: TrialResult) -> dict[str, Any]:
    """JSON-ready metrics of a trial. Windows: ``lift`` = lift-off; ``held`` = lift, hold,
    push and after-push (the object in the air); ``lift_hold`` = lift and hold (000 Fig. 8's
    pick, before the push; the ``*_lift_hold*`` keys). ``pad_slip*``: the object's slip
    against the thumb and the middle tip (``pad_thumb``, ``pad_middle``) [m] and its events
    (``pad_speed``, the test of :func:`slip_events`)."""
    a = res.trace
    cfg = res.config
    held = res.window("lift", "hold", "push", "after_push")
    lift = res.window("lift")
    air = res.window("hold", "push", "after_push")
    hold = res.window("hold")
    lift_hold = res.window("lift", "hold")
    before_place = held & ~res.window("place")
    h_end = float(a["height"][before_place][-1]) if before_place.any() else 0.0
    lifted = bool(np.max(a["height"][held], initial=0.0) >= LIFTED_HEIGHT)
    kept = lifted and h_end >= LIFTED_HEIGHT
    grip = a["grip"]
    contact = held & (grip > 0.5)
    # safety margin of the sensed tips in the hold: F_n over the normal force eq 1 needs
    fn = a["fn_thumb"] + a["fn_middle"]
    fs = a["f_slip"]
    ok = hold & (fs > 0.2)
    margin = float(np.median(fn[ok] / fs[ok] - 1.0)) if ok.sum() > 10 else math.nan
    k0 = cfg.reflex_gains.get("k_impedance", SlipReflexParams().k_impedance)
    return {
        "object": cfg.object_name,
        "mode": cfg.mode,
        "i_ff_a": cfg.i_ff,
        "current_noise_a": cfg.current_noise,
        "seed": cfg.seed,
        "lifted": lifted,
        "held_in_air": kept,
        "dropped": res.dropped,
        "height_before_place_m": _r(h_end),
        "final_height_m": _r(res.final_height),
        "slip_events": slip_events(a["rel_speed"][held]) if held.any() else 0,
        "rel_disp_max_m": _r(np.max(a["rel_disp"][held], initial=0.0)),
        "rel_disp_lift_hold_max_m": _r(np.max(a["rel_disp"][lift_hold], initial=0.0)),
        "pad_slip_max_m": _pad_max(a, held),
        "pad_slip_lift_hold_max_m": _pad_max(a, lift_hold),
        "pad_slip_events": slip_events(a["pad_speed"][held]) if held.any() else 0,
        "slip_events_lift_hold": slip_events(a["rel_speed"][lift_hold]) if lift_hold.any() else 0,
        "pad_slip_lift_hold_events": slip_events(a["pad_speed"][lift_hold])
        if lift_hold.any()
        else 0,
        "rel_disp_end_m": _r(a["rel_disp"][before_place][-1]) if before_place.any() else None,
        "grip_peak_n": _r(np.max(grip[contact], initial=0.0), 3),
        "grip_mean_n": _r(np.mean(grip[contact]), 3) if contact.any() else None,
        "grip_mean_hold_n": _r(np.mean(grip[air]), 3) if air.any() else None,
        "tip_fn_peak_n": _r(np.max(fn[contact], initial=0.0), 3),
        "tip_fn_mean_n": _r(np.mean(fn[contact]), 3) if contact.any() else None,
        "s_w_peak_n": _r(np.max(a["s_w"][held], initial=0.0), 3),
        "s_w_mean_lift_n": _r(np.mean(a["s_w"][lift]), 3) if lift.any() else None,
        "current_cmd_peak_a": _r(np.max(a["current_cmd"][held], initial=0.0)),
        "stiffness_peak": _r(np.max(a["stiffness"][held], initial=0.0), 3),
        "delta_k_peak": _r(max(np.max(a["stiffness"][held], initial=0.0) - k0, 0.0), 3)
        if cfg.mode == "impedance"
        else 0.0,
        "delta_k_mean": _r(max(float(np.mean(a["stiffness"][held])) - k0, 0.0), 3)
        if cfg.mode == "impedance" and held.any()
        else 0.0,
        "delta_q_peak_rad": _r(np.max(a["delta_q"][held], initial=0.0)),
        "delta_q_mean_rad": _r(np.mean(a["delta_q"][held])) if held.any() else None,
        "safety_margin": _r(margin, 3),
    }
