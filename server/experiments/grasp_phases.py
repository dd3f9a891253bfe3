"""004 §IV on the simulated KIT hand: the grasp-phases controller vs the max-force baseline.

One trial per object and controller (004 §IV-A): the arm takes the object's pre-grasp and
grasp pose (``approach``), sends the start signal; once the controller is in
load-lift-hold-replace (the baseline: 3 s after its start, as 004) the arm lifts 15 cm, moves
15 cm to the right, rotates the hand 45° about its axis (pronation/supination) and back,
moves back above the grasp position and, if the object is still held, sends "about to
place" and lowers the object towards the table and 1 cm into it, stopping where the
grasp-phases controller enters its unload phase on its own table-contact detection
(accelerometers; 004 §IV-A (7): "the hand moves down until the grasp-phases controller enters
the unload phase"); if the controller misses the event within ``PLACE_TIMEOUT`` it is told to
open (a *missed placing event*); the baseline opens at the end of the lowering (004 placed it
on the wrist F/T's table contact). A dropped object
is not "placed": the hand opens where it is, so it is not lowered onto an object that fell
under it (that crushed the paper cup standing on the table after the grasp had lost it).
Then the arm retreats: from a side grasp first back out along -x (``RETREAT_BACK``), then
up.

Reported per object and controller: mean motor effort per motor (mean |PWM| from the start
signal to the end of open & retreat, 004 §IV-B a), dropped (not above 5 cm, or not held,
at the end of the transport), damaged (``ObjectSpec.fragility`` crush force exceeded,
``sim.object_monitor``), replaced (back within 3 cm of its start, upright within 20°), the
phase timeline, and the controller's CPU time per step (``time.perf_counter`` around
``step``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from controllers.grasp_phases import PHASES, GraspPhasesController
from controllers.grasp_phases import build as build_gp
from controllers.kit_tactile import TactileFrame
from controllers.max_force import MaxForceController
from controllers.max_force import build as build_mf
from server.experiments import claims_line
from server.experiments.pool import run_jobs
from server.experiments.progress import Progress
from sim.adapters import actuator_limits, control_frame, control_period
from sim.control_loop import apply_duties
from sim.hands import get_hand
from sim.objects_kit import KIT_OBJECTS, QUICK_OBJECTS
from sim.plant import Plant
from sim.scene import SceneConfig

NAME = "grasp-phases"
DESCRIPTION = "004 §IV: grasp-phases controller vs max-force baseline on the KIT hand"
HANDS = ("kit_soft",)
CONTROLLERS = ("grasp_phases", "max_force")
#: Longest wait for the load phase after the start signal [s]; the baseline's lift delay [s].
LOAD_TIMEOUT, BASELINE_DELAY = 3.0, 3.0
#: Longest wait for the unload phase once the object is down [s].
PLACE_TIMEOUT = 1.5
#: A side grasp's retreat first backs the open hand out along -x by this [m] (the reverse of
#: the approach's run-in, ``sim.segments.SIDE_RUN_IN``; 004 §IV-A (8): the arm moves back to
#: its starting position), then rises; lifting the open hand straight up dragged its fingers
#: and opposed thumb up along a tall light object and tipped it over.
RETREAT_BACK = 0.1
#: Object above this at the end of the transport counts as held [m].
HELD_HEIGHT = 0.05
#: Replaced: within this of its start on the table [m] and upright within this [deg].
REPLACED_XY, REPLACED_TILT = 0.03, 20.0
#: Signals of a traced trial (every 5th tick): time [s], PWM [%] and f_Bar / target [mbar]
#: per motor, phase index, object height [m], per finger Hall shear |(x, y)| / normal [N] and
#: largest barometer [mbar], total grip force [N], object position [m], arm segment.
TRACE_KEYS = (
    "t", "pwm", "f_bar", "target", "phase", "height",
    "hall_s", "hall_n", "baro", "grip", "obj", "seg",
)  # fmt: skip
#: The object whose trials are traced for the Fig. 3-like figure (if in the run).
TRACE_OBJECT = "paper_cup"
#: The paper's numbers (004 §IV-B).
PAPER = {"effort_pct": 35.64, "baseline_damaged": 9, "controller_damaged": 1, "dropped": 2}


@dataclass
class Trial:
    object: str
    controller: str
    effort: list[float]
    dropped: bool
    damaged: bool
    replaced: bool
    missed_place: bool
    peak_grip_n: float
    phases: list[tuple[float, str]]
    tick_us_median: float
    tick_us_p99: float
    sim_s: float
    wall_s: float
    trace: dict[str, list[float]] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {
            "object": self.object,
            "controller": self.controller,
            "effort_pct": [round(v, 2) for v in self.effort],
            "effort_mean_pct": round(float(np.mean(self.effort)), 2),
            "dropped": self.dropped,
            "damaged": self.damaged,
            "replaced": self.replaced,
            "missed_place": self.missed_place,
            "peak_grip_n": round(self.peak_grip_n, 2),
            "phases": [[round(t, 3), p] for t, p in self.phases],
            "tick_us_median": round(self.tick_us_median, 1),
            "tick_us_p99": round(self.tick_us_p99, 1),
            "sim_s": round(self.sim_s, 2),
            "wall_s": round(self.wall_s, 2),
        }


class _Loop:
    """Plant (with the KIT hand's sensors and PWM drive, registered by ``sim.hands.kit``) +
    one controller, stepped one control period."""

    def __init__(
        self,
        obj: str,
        controller: str,
        seed: int,
        trace: bool,
        params: dict[str, float] | None = None,
    ) -> None:
        hand = get_hand("kit_soft")
        cfg = SceneConfig(object_name=obj, hand=hand.spec, seed=seed, grasps=hand.grasps)
        self.plant = Plant(cfg)
        self.plant.reset()
        lim = actuator_limits(self.plant)
        dt = control_period(self.plant)
        self.ctrl: GraspPhasesController | MaxForceController = (
            build_gp(lim, None, dt) if controller == "grasp_phases" else build_mf(lim, None, dt)
        )
        if params and isinstance(self.ctrl, GraspPhasesController):
            self.ctrl.set_params(None, **params)  # validated: a bad name or value raises
        self.started: float | None = None
        self.finished: float | None = None
        self.pwm_sum = np.zeros(3)
        self.n_eff = 0
        self.cost: list[float] = []
        self.trace: dict[str, list[Any]] = {k: [] for k in TRACE_KEYS}
        self.seg = "start"
        self.tracing = trace
        self._k = 0

    def tick(self) -> None:
        p = self.plant
        frame = control_frame(p, p.read_sensors())
        tac = TactileFrame.from_extra(frame.extra)
        self.tac = tac
        t0 = time.perf_counter()
        pwm = self.ctrl.step(frame.t, frame.motor_angle, tac)
        self.cost.append(time.perf_counter() - t0)
        apply_duties(p, pwm / 100.0)
        p.step(p.substeps)
        if self.started is not None and self.finished is None:
            self.pwm_sum += np.abs(pwm)
            self.n_eff += 1
            if self.ctrl.phase == "open":
                self.finished = frame.t
        self._k += 1
        if self.tracing and self._k % 5 == 0:
            tr = self.trace
            tr["t"].append(frame.t)
            tr["pwm"].append([float(v) for v in pwm])  # type: ignore[arg-type]
            tel = self.ctrl.telemetry()
            tr["f_bar"].append(tel.get("f_bar", [0.0] * 3))  # type: ignore[arg-type]
            tr["target"].append(tel.get("target", [0.0] * 3))  # type: ignore[arg-type]
            ph = self.ctrl.phase
            tr["phase"].append(float(PHASES.index(ph)) if ph in PHASES else 0.0)
            tr["height"].append(float(p.monitor.height()))
            h = self.tac.hall
            tr["hall_s"].append([float(v) for v in np.hypot(h[:, 0], h[:, 1])])
            tr["hall_n"].append([float(v) for v in h[:, 2]])
            tr["baro"].append([float(v) for v in self.tac.barometer.max(axis=1)])
            tr["grip"].append(float(p.monitor.grip_force))
            tr["obj"].append([float(v) for v in p.monitor.object_position])
            tr["seg"].append(self.seg)

    def run_for(self, seconds: float, until: Any = None) -> bool:
        """Tick for `seconds` [s] or until `until()` is true; returns whether it became true."""
        n = int(round(seconds / control_period(self.plant)))
        for _ in range(n):
            self.tick()
            if until is not None and until():
                return True
        return until is None

    def segment(self, name: str, **params: float) -> None:
        self.seg = name
        self.plant.start_segment(name, **params)
        while self.plant.segment_active:
            self.tick()


def run_trial(
    obj: str,
    controller: str,
    seed: int = 0,
    trace: bool = False,
    params: dict[str, float] | None = None,
) -> Trial:
    """One 004 §IV trial of `controller` on `obj`; `params` change the grasp-phases
    controller's declared parameters (``GraspPhasesParams`` names, e.g. ``open_ramp``)."""
    w0 = time.perf_counter()
    L = _Loop(obj, controller, seed, trace, params)
    p, c = L.plant, L.ctrl
    L.run_for(0.2)
    x0 = p.monitor.object_position.copy()
    L.segment("approach")
    c.start()
    L.seg = "close"
    L.started = p.time
    if isinstance(c, GraspPhasesController):
        L.run_for(LOAD_TIMEOUT, lambda: c.phase == "load")
    else:
        L.run_for(BASELINE_DELAY)
    L.segment("lift", height=0.15)
    here = p.target
    L.seg = "carry"
    p.move_to(here.p + [0.0, -0.15, 0.0], here.R, 1.5)  # to the right of the robot
    while p.segment_active:
        L.tick()
    L.run_for(0.5)
    L.segment("rotate", angle_deg=45.0, duration=1.0)
    L.segment("rotate", angle_deg=-45.0, duration=1.0)
    L.seg = "back"
    p.move_to(here.p, here.R, 1.5)
    while p.segment_active:
        L.tick()
    held = p.monitor.height() > HELD_HEIGHT and p.monitor.grip_force > 0.0
    dropped = not held
    missed = False
    if dropped:  # nothing to place: open and retreat here, above the grasp position
        L.seg = "open"
        if isinstance(c, GraspPhasesController):
            c.retreat()
        else:
            c.release()
        L.run_for(3.0, lambda: c.phase == "open")
    elif isinstance(c, GraspPhasesController):
        c.about_to_place()
        unloading = lambda: c.phase in ("unload", "retreat", "open")  # noqa: E731
        L.seg = "place"
        p.start_segment("place", height=0.16, duration=2.2)
        while p.segment_active and not unloading():
            L.tick()
        if p.segment_active:  # 004 §IV-A (7): down until the controller unloads, then stay
            p.move_to(p.target.p.copy(), p.target.R.copy(), 0.05)
        if not L.run_for(PLACE_TIMEOUT, unloading):
            missed = c.phase == "load"
            c.retreat()
        L.run_for(3.0, lambda: c.phase == "open")
    else:
        L.segment("place", height=0.15, duration=2.0)
        c.release()
        L.run_for(3.0, lambda: c.phase == "open")
    spec = p.monitor.spec
    if spec is not None and spec.grasp.kind == "side":  # out the way the approach came in
        L.seg = "retreat"
        p.move_to(p.target.p - [RETREAT_BACK, 0.0, 0.0], p.target.R, 1.0)
        while p.segment_active:
            L.tick()
    L.segment("retreat", height=0.10, duration=1.0)
    L.run_for(0.5)
    status = p.object_status()
    x1 = p.monitor.object_position
    R = p.data.xmat[p.model.body("object").id].reshape(3, 3)
    tilt = math.degrees(math.acos(min(max(float(R[2, 2]), -1.0), 1.0)))
    replaced = (
        not dropped
        and float(np.linalg.norm(x1[:2] - x0[:2])) < REPLACED_XY
        and abs(float(x1[2] - x0[2])) < 0.01
        and tilt < REPLACED_TILT
    )
    cost = np.array(L.cost) * 1e6
    effort = L.pwm_sum / max(L.n_eff, 1)
    return Trial(
        object=obj,
        controller=controller,
        effort=[float(v) for v in effort],
        dropped=dropped,
        damaged=bool(status.damaged),
        replaced=bool(replaced),
        missed_place=missed,
        peak_grip_n=float(status.peak_grip_force),
        phases=list(c.events),
        tick_us_median=float(np.median(cost)),
        tick_us_p99=float(np.percentile(cost, 99)),
        sim_s=p.time,
        wall_s=time.perf_counter() - w0,
        trace=L.trace if trace else {},
    )


def _run_one(args: tuple[str, str, int, bool]) -> Trial:
    return run_trial(*args)


@dataclass
class GraspPhasesResult:
    summary: dict[str, Any]
    trials: list[Trial]


def run(
    quick: bool = False,
    progress: Progress | None = None,
    workers: int = 2,
    objects: tuple[str, ...] | None = None,
) -> GraspPhasesResult:
    """Both controllers on `objects` (default: the 33 grasps, or ``QUICK_OBJECTS`` with
    `quick`), `workers` trials in parallel."""
    if objects is None:
        objects = QUICK_OBJECTS if quick else tuple(KIT_OBJECTS)
    unknown = sorted(set(objects) - set(KIT_OBJECTS))
    if unknown or not objects:
        raise ValueError(f"objects: {unknown or 'none'}; choose from {list(KIT_OBJECTS)}")
    traced = TRACE_OBJECT if TRACE_OBJECT in objects else objects[0]
    jobs = [(o, c, 0, o == traced) for o in objects for c in CONTROLLERS]
    if progress is not None:
        progress.total = len(jobs)
    w0 = time.perf_counter()
    done = run_jobs(_run_one, jobs, workers, progress, [f"{j[0]}/{j[1]}" for j in jobs])
    return GraspPhasesResult(_summary(done, quick, time.perf_counter() - w0, workers), done)


def _summary(trials: list[Trial], quick: bool, wall: float, workers: int) -> dict[str, Any]:
    by = {c: [t for t in trials if t.controller == c] for c in CONTROLLERS}
    per: dict[str, Any] = {}
    for c, ts in by.items():
        eff = np.array([t.effort for t in ts])
        per[c] = {
            "effort_mean_pct": round(float(eff.mean()), 2),
            "effort_per_motor_pct": [round(float(v), 2) for v in eff.mean(axis=0)],
            "dropped": [t.object for t in ts if t.dropped],
            "damaged": [t.object for t in ts if t.damaged],
            "replaced": sum(t.replaced for t in ts),
            "missed_place": [t.object for t in ts if t.missed_place],
        }
    gp = by["grasp_phases"]
    cost = np.array([t.tick_us_median for t in gp])
    claims = {
        "effort_lower_than_baseline": per["grasp_phases"]["effort_mean_pct"]
        < per["max_force"]["effort_mean_pct"],
        "fewer_damaged_than_baseline": len(per["grasp_phases"]["damaged"])
        < len(per["max_force"]["damaged"]),
    }
    names = [t.object for t in gp]
    return {
        "experiment": NAME,
        "quick": quick,
        "objects": len(gp),
        "subset": None if len(names) == len(KIT_OBJECTS) else names,
        "controllers": per,
        "tick_us_median": round(float(np.median(cost)), 1),
        "tick_us_p99_max": round(float(max(t.tick_us_p99 for t in gp)), 1),
        "paper": PAPER,
        "wall_s": round(wall, 1),
        "workers": workers,
        "trials": [t.as_dict() for t in trials],
        "claims": claims,
    }


def write_outputs(res: GraspPhasesResult, out_dir: Path) -> list[Path]:
    """``effort.png`` (Fig. 6-like), ``trace.png`` (Fig. 3-like) and README.md."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    gp = [t for t in res.trials if t.controller == "grasp_phases"]
    names = [t.object for t in gp]
    eff = np.array([t.effort for t in gp])
    fig, ax = plt.subplots(figsize=(max(8, 0.45 * len(gp)), 4.5))
    x = np.arange(len(gp))
    for m, label in enumerate(("thumb", "index", "middle+ring+little")):
        ax.bar(x + (m - 1) * 0.27, eff[:, m], 0.27, label=label)
    ax.axhline(100.0, color="k", lw=0.8, ls="--", label="max-force baseline")
    ax.axhline(eff.mean(), color="r", lw=0.8, label=f"mean {eff.mean():.1f} % (004: 35.64 %)")
    ax.set_xticks(x, names, rotation=60, ha="right", fontsize=8)
    ax.set_ylabel("motor effort [% PWM]")
    ax.set_title("Grasp-phases controller: mean motor effort per object and motor (cf. 004 Fig. 6)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    p1 = out_dir / "effort.png"
    fig.savefig(p1, dpi=100)
    plt.close(fig)
    outs = [p1]
    tr = next((t for t in gp if t.trace), None)
    if tr is not None:
        a = tr.trace
        t = np.array(a["t"])
        fig, axs = plt.subplots(4, 1, figsize=(9, 8), sharex=True)
        pwm, fb, tg = np.array(a["pwm"]), np.array(a["f_bar"]), np.array(a["target"])
        for m, label in enumerate(("thumb", "index", "mrl")):
            axs[0].plot(t, pwm[:, m], color=f"C{m}", label=label)
            axs[1].plot(t, fb[:, m], color=f"C{m}", label=f"f_Bar {label}")
            axs[1].plot(t, tg[:, m], color=f"C{m}", ls="--", lw=0.8)
        axs[0].set_ylabel("PWM [%]")
        axs[1].set_ylabel("f_Bar (—), target (--) [mbar]")
        axs[2].step(t, a["phase"], where="post")
        axs[2].set_yticks(range(len(PHASES)), PHASES, fontsize=7)
        axs[3].plot(t, a["height"])
        axs[3].set_ylabel("object height [m]")
        axs[3].set_xlabel("time [s]")
        for x_ in axs[:2]:
            x_.legend(fontsize=7)
        fig.suptitle(f"Grasp phases on the {tr.object} (cf. 004 Fig. 3)")
        fig.tight_layout()
        p2 = out_dir / "trace.png"
        fig.savefig(p2, dpi=100)
        plt.close(fig)
        outs.append(p2)
    s = res.summary
    rows = []
    for t_gp in gp:
        b = next(t for t in res.trials if t.object == t_gp.object and t.controller == "max_force")

        def flags(t: Trial) -> str:
            f = [k for k in ("dropped", "damaged", "missed_place") if getattr(t, k)]
            return (", ".join(f) or "ok") + (", replaced" if t.replaced else "")

        e = ", ".join(f"{v:.0f}" for v in t_gp.effort)
        rows.append(
            f"| {t_gp.object} | {e} | {flags(t_gp)} | {t_gp.peak_grip_n:.1f} | "
            f"{flags(b)} | {b.peak_grip_n:.1f} |"
        )
    c, b = s["controllers"]["grasp_phases"], s["controllers"]["max_force"]
    text = (
        f"# {NAME}: {DESCRIPTION}\n\n"
        "`teleimpedance experiment grasp-phases` (trial protocol: "
        "`server/experiments/grasp_phases.py`; hand, sensors and controller: "
        "[docs/kit_hand.md](../../kit_hand.md)).\n\n"
        + (
            f"**A subset of {s['objects']} of the {len(KIT_OBJECTS)} grasps** "
            f"({', '.join(s['subset'])}); the numbers below are over these only.\n\n"
            if s.get("subset")
            else ""
        )
        + "| object | effort thumb, index, mrl [%] | grasp-phases | peak grip [N] | "
        "max-force | peak grip [N] |\n|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n\n"
        f"| | grasp-phases | max-force | 004 |\n|---|---|---|---|\n"
        f"| mean motor effort [%] | {c['effort_mean_pct']} "
        f"({', '.join(map(str, c['effort_per_motor_pct']))}) | {b['effort_mean_pct']} | "
        f"35.64 vs 100 |\n"
        f"| dropped | {len(c['dropped'])} {c['dropped']} | {len(b['dropped'])} {b['dropped']} "
        f"| 2 vs 1 |\n"
        f"| damaged | {len(c['damaged'])} {c['damaged']} | {len(b['damaged'])} {b['damaged']} "
        f"| ~1 vs 9 |\n"
        f"| replaced | {c['replaced']} / {s['objects']} | {b['replaced']} / {s['objects']} "
        f"| 22 vs 23 / 31 |\n"
        f"| missed placing event | {len(c['missed_place'])} {c['missed_place']} | - | - |\n\n"
        f"Controller CPU time per step: median {s['tick_us_median']} µs over the trials' "
        f"medians, worst p99 {s['tick_us_p99_max']} µs (004: 75 µs on an i7-6700). "
        f"Wall time {s['wall_s']} s on {s['workers']} workers.\n\n"
        "![effort](effort.png)\n\n![trace](trace.png)\n\n" + claims_line(s["claims"])
    )
    p3 = out_dir / "README.md"
    p3.write_text(text, encoding="utf-8")
    outs.append(p3)
    return outs
