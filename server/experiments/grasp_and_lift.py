"""Headless grasp-and-lift of one object on an unpaced :class:`~server.session.Session`.

``teleimpedance run`` and the grasp experiments drive the same core the real-time engine
paces (plant + EMG input + teleimpedance controller + haptics), as fast as the CPU allows,
with no network and no viewer. One run::

    t = 0            approach   arm to the object's grasp (sim/objects.py Grasp), EMG at rest:
                                 the synergy keeps the hand open
    t = t_grasp      grasp      EMG (fds, edc) applied: the postural synergy closes the hand,
                                 the mode sets the stiffness (stiff 40, compliant 10,
                                 teleimpedance from the co-contraction, 001 eq 5)
    t = t_lift       lift       15 cm, minimum jerk (sim/segments.py)
    t = t_hold       hold       until ``duration``

The operator's activations reach the controller as processed envelopes, one
:class:`~wire.commands.EmgActivations` sample per 1 ms tick (``emg_source="envelope"``:
what a Zenoh EMG client streams), or as the session's synthetic raw EMG through the causal
processing chain (``emg_source="raw"``; calibrated at start-up, the processed level
averages the slider value). For a given configuration and seed a run is deterministic.

Units: torques are the output-shaft interaction torques of docs/model.md [Nm] (observer
estimate ``tau_int`` and the plant's ground truth ``tau_int_true``), stiffness K is the paper's
"Nm/rad", currents [A], forces [N], heights [m], times [s].
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from controllers.registry import get_controller
from server.experiments.pool import run_jobs
from server.session import Session
from sim.hands import DEFAULT_HAND, get_hand, hand_names
from sim.objects import object_names
from wire.commands import ArmCommand, ControllerCommand, EmgActivations

#: Hand modes a grasp-and-lift can use.
GRASP_MODES = ("stiff", "compliant", "teleimpedance")
#: EMG sources of a run.
EMG_SOURCES = ("envelope", "raw")
#: Longest run [s].
MAX_DURATION = 600.0
#: Trace sampling period [s].
TRACE_DT = 0.005


class RunConfigError(ValueError):
    """A bad run configuration.

    Attributes:
        field: Name of the offending field (as on the command line).
        allowed: The allowed values or range.
    """

    def __init__(self, field: str, value: Any, allowed: str) -> None:
        super().__init__(f"{field}: got {value!r}; allowed {allowed}")
        self.field, self.value, self.allowed = field, value, allowed


def _in(name: str, v: float, lo: float, hi: float, unit: str = "") -> None:
    ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    if not (ok and lo <= v <= hi):
        raise RunConfigError(name, v, f"[{lo}, {hi}]{' ' + unit if unit else ''}")


@dataclass(frozen=True)
class RunConfig:
    """One grasp-and-lift run.

    Attributes:
        object: Library object (``sim.objects.object_names()``).
        mode: Hand mode, one of :data:`GRASP_MODES`.
        fds: Flexor activation during the grasp [0-1] (normalised envelope).
        edc: Extensor activation during the grasp [0-1].
        duration: Simulated time of the whole run [s] (approach included); phases that do not
            fit are cut.
        seed: Seed of sensor noise and synthetic EMG.
        approach_time: Duration of the approach segment [s] (sim/segments.py: 0.5-20).
        settle_time: Time after the approach before the EMG closes the hand [s].
        grasp_time: Time from the grasp command to the lift [s].
        lift_time: Duration of the 15 cm lift [s] (0.2-20).
        lift_height: Lift height [m] (0-0.4).
        emg_source: ``envelope`` (processed activations streamed at 1 kHz) or ``raw``
            (synthetic raw EMG through the session's processing chain).
        haptics: Haptic feedback mode of the session (``off``, ``mech``, ``half``, ``full``).
        hand: Registered hand (``sim.hands``); it brings its default controller, whose modes
            a run may use (teleimpedance: :data:`GRASP_MODES`; others: their declared modes
            except ``open`` and ``hold``).
    """

    object: str = "mug"
    mode: str = "teleimpedance"
    fds: float = 0.6
    edc: float = 0.2
    duration: float = 8.0
    seed: int = 0
    approach_time: float = 3.0
    settle_time: float = 0.2
    grasp_time: float = 1.5
    lift_time: float = 2.0
    lift_height: float = 0.15
    emg_source: str = "envelope"
    haptics: str = "mech"
    hand: str = DEFAULT_HAND

    def validate(self) -> None:
        """Raise :class:`RunConfigError` naming the field and its allowed range."""
        names = object_names()
        if self.object not in names:
            raise RunConfigError("object", self.object, f"one of {list(names)}")
        if self.hand not in hand_names():
            raise RunConfigError("hand", self.hand, f"one of {list(hand_names())}")
        modes = run_modes(self.hand)
        if self.mode not in modes:
            raise RunConfigError("mode", self.mode, f"one of {list(modes)}")
        _in("emg.fds", self.fds, 0.0, 1.0)
        _in("emg.edc", self.edc, 0.0, 1.0)
        if not (isinstance(self.duration, int | float) and self.duration > 0):
            raise RunConfigError("duration", self.duration, f"(0, {MAX_DURATION}] s")
        _in("duration", self.duration, 1e-3, MAX_DURATION, "s")
        if not (isinstance(self.seed, int) and 0 <= self.seed < 2**32):
            raise RunConfigError("seed", self.seed, "an integer in [0, 2**32)")
        _in("approach_time", self.approach_time, 0.5, 20.0, "s")
        _in("settle_time", self.settle_time, 0.0, 10.0, "s")
        _in("grasp_time", self.grasp_time, 0.05, 60.0, "s")
        _in("lift_time", self.lift_time, 0.2, 20.0, "s")
        _in("lift_height", self.lift_height, 0.0, 0.4, "m")
        if self.emg_source not in EMG_SOURCES:
            raise RunConfigError("emg_source", self.emg_source, f"one of {list(EMG_SOURCES)}")
        if self.haptics not in ("off", "mech", "half", "full"):
            raise RunConfigError("haptics", self.haptics, "one of ['off', 'mech', 'half', 'full']")

    @property
    def t_grasp(self) -> float:
        """Start of the grasp [s]."""
        return self.approach_time + self.settle_time

    @property
    def t_lift(self) -> float:
        """Start of the lift [s]."""
        return self.t_grasp + self.grasp_time

    @property
    def t_hold(self) -> float:
        """Start of the hold [s]."""
        return self.t_lift + self.lift_time


@dataclass
class RunTrace:
    """Signals of a run every :data:`TRACE_DT`, each (n,) after :meth:`arrays`."""

    t: list[float] = field(default_factory=list)
    tau_int: list[float] = field(default_factory=list)
    tau_int_true: list[float] = field(default_factory=list)
    stiffness: list[float] = field(default_factory=list)
    synergy_ref: list[float] = field(default_factory=list)
    motor_q: list[float] = field(default_factory=list)
    motor_ref: list[float] = field(default_factory=list)
    current: list[float] = field(default_factory=list)
    fds: list[float] = field(default_factory=list)
    edc: list[float] = field(default_factory=list)
    height: list[float] = field(default_factory=list)
    grip_force: list[float] = field(default_factory=list)
    cuff_force: list[float] = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=float) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class RunResult:
    """Summary (JSON-ready dict, :func:`summarise`) and traces of one run."""

    summary: dict[str, Any]
    trace: dict[str, np.ndarray]


def run_modes(hand: str) -> tuple[str, ...]:
    """Modes a grasp-and-lift of `hand` may use (those of its default controller)."""
    spec = get_controller(get_hand(hand).default_controller)
    if spec.name == "teleimpedance":
        return GRASP_MODES
    return tuple(m for m in spec.modes if m not in ("open", "hold"))


def default_mode(hand: str) -> str:
    """The default mode of `hand`'s controller for a run."""
    return get_controller(get_hand(hand).default_controller).default_mode


def _num(x: Any) -> float:
    """A float of a state value (NaN for None; motor 0 of a per-motor list)."""
    if isinstance(x, list | tuple):
        x = x[0] if x else None
    return float(x) if x is not None else math.nan


def _stats(x: np.ndarray, nd: int = 4) -> dict[str, float | None]:
    if x.size == 0 or not np.any(np.isfinite(x)):
        return {"peak": None, "mean": None}
    return {"peak": _r(np.nanmax(x), nd), "mean": _r(np.nanmean(x), nd)}


def _r(x: Any, nd: int = 4) -> float | None:
    v = float(x)
    return round(v, nd) if math.isfinite(v) else None


def run_grasp(
    cfg: RunConfig, progress: Callable[[float], None] | None = None, trace: bool = True
) -> RunResult:
    """Run one grasp-and-lift; `progress(fraction)` is called every ~0.1 s of sim time.

    Raises:
        RunConfigError: bad configuration (nothing is simulated).
    """
    cfg.validate()
    wall0 = time.perf_counter()
    s = Session(cfg.object, seed=cfg.seed, hand=cfg.hand)
    s.apply(ControllerCommand(mode=cfg.mode, haptics=cfg.haptics))  # type: ignore[arg-type]
    dt = s.control_dt
    n = int(round(cfg.duration / dt))
    every = max(1, int(round(TRACE_DT / dt)))
    rest = EmgActivations(fds=0.0, edc=0.0)
    grip = EmgActivations(fds=cfg.fds, edc=cfg.edc)
    if cfg.emg_source == "raw":
        s.apply(EmgActivations(fds=0.0, edc=0.0, source="synthetic"))
    schedule = [
        (
            0,
            "approach",
            lambda: s.apply(ArmCommand(segment="approach", params={"duration": cfg.approach_time})),
        ),
        (round(cfg.t_grasp / dt), "grasp", lambda: None),
        (
            round(cfg.t_lift / dt),
            "lift",
            lambda: s.apply(
                ArmCommand(
                    segment="lift", params={"duration": cfg.lift_time, "height": cfg.lift_height}
                )
            ),
        ),
        (
            round(cfg.t_hold / dt),
            "hold",
            lambda: s.apply(
                ArmCommand(
                    segment="hold", params={"duration": max(cfg.duration - cfg.t_hold, 0.01)}
                )
            ),
        ),
    ]
    phases: list[dict[str, Any]] = []
    phase = "approach"
    tr = RunTrace()
    i_grasp = round(cfg.t_grasp / dt)
    report_every = max(1, int(round(0.1 / dt)))
    for i in range(n):
        for tick, name, action in schedule:
            if i == tick:
                action()
                phase = name
                phases.append({"name": name, "t": _r(s.time, 3)})
                if name == "grasp" and cfg.emg_source == "raw":
                    s.apply(EmgActivations(fds=cfg.fds, edc=cfg.edc, source="synthetic"))
        if cfg.emg_source == "envelope":
            s.apply(grip if i >= i_grasp else rest)
        s.tick()
        if i % every == 0 or i == n - 1:
            _sample(s, tr)
        if progress is not None and i % report_every == 0:
            progress(i / n)
    wall = time.perf_counter() - wall0
    if progress is not None:
        progress(1.0)
    arr = tr.arrays()
    summary = summarise(cfg, s, arr, phases, phase, wall)
    return RunResult(summary, arr if trace else {})


def _sample(s: Session, tr: RunTrace) -> None:
    snap = s.snapshot()
    ctl = snap["controller"]
    tel = ctl["telemetry"]
    tr.t.append(_num(snap["t"]))
    tr.tau_int.append(_num(snap["observer"]["tau_int"]))
    tr.tau_int_true.append(_num(snap["observer"]["tau_int_true"]))
    tr.stiffness.append(_num(ctl["stiffness"]))
    tr.synergy_ref.append(_num(ctl["synergy_ref"]))
    tr.motor_q.append(_num(snap["motor"]["q"][0]))
    tr.motor_ref.append(_num(tel.get("motor_ref")))
    tr.current.append(_num(snap["motor"]["current"][0]))
    tr.fds.append(_num(snap["emg"]["fds"]))
    tr.edc.append(_num(snap["emg"]["edc"]))
    tr.height.append(_num(snap["object"]["height"]))
    tr.grip_force.append(_num(snap["object"]["grip_force"]))
    tr.cuff_force.append(_num(snap["haptics"]["cuff"]["force"]))


def summarise(
    cfg: RunConfig,
    s: Session,
    arr: dict[str, np.ndarray],
    phases: list[dict[str, Any]],
    last_phase: str,
    wall: float,
) -> dict[str, Any]:
    """The JSON summary of a run (see :func:`run_grasp`)."""
    t = arr["t"]
    grasp = t >= cfg.t_grasp
    hold = t >= cfg.t_hold
    st = s.plant.object_status()
    k = arr["stiffness"][grasp]
    sim_t = float(s.time)
    return {
        "object": cfg.object,
        "hand": cfg.hand,
        "mode": cfg.mode,
        "emg": {
            "fds": cfg.fds,
            "edc": cfg.edc,
            "source": cfg.emg_source,
            "mean_fds": _r(np.mean(arr["fds"][grasp])) if grasp.any() else None,
            "mean_edc": _r(np.mean(arr["edc"][grasp])) if grasp.any() else None,
        },
        "seed": cfg.seed,
        "duration_s": cfg.duration,
        "phases": phases,
        "last_phase": last_phase,
        "tau_int_nm": {
            "estimated": _stats(arr["tau_int"][grasp]),
            "true": _stats(arr["tau_int_true"][grasp]),
            "estimated_hold_mean": _r(np.mean(arr["tau_int"][hold])) if hold.any() else None,
            "true_hold_mean": _r(np.mean(arr["tau_int_true"][hold])) if hold.any() else None,
            "window": "grasp onset to end (peak, mean); hold phase (hold_mean)",
        },
        "object_status": {
            "lifted": bool(st.lifted),
            "dropped": bool(st.dropped),
            "damaged": bool(st.damaged),
            "held_at_end": bool(st.lifted and not st.dropped),
            "height_m": _r(st.height),
            "peak_grip_force_n": _r(st.peak_grip_force, 3),
        },
        "stiffness": {
            "min": _r(np.min(k)) if k.size else None,
            "max": _r(np.max(k)) if k.size else None,
            "mean": _r(np.mean(k)) if k.size else None,
            "std": _r(np.std(k)) if k.size else None,
            "final": _r(k[-1]) if k.size else None,
            "unit": "paper Nm/rad (output stiffness 0.084 K Nm/rad, docs/model.md)",
        },
        "current_a": _stats(np.abs(arr["current"][grasp])),
        "cuff_force_n": _stats(arr["cuff_force"][grasp]),
        "timing": {
            "sim_s": _r(sim_t, 3),
            "wall_s": _r(wall, 3),
            "sim_per_wall": _r(sim_t / wall, 3) if wall > 0 else None,
            "ticks": s.seq,
        },
        "resets": s.resets,
    }


def _run_one(cfg: RunConfig) -> RunResult:
    return run_grasp(cfg)


def run_many(
    configs: list[RunConfig],
    workers: int = 2,
    progress: Any = None,
    trace: bool = True,
) -> list[RunResult]:
    """Run `configs` (in that order of results) on up to `workers` processes (``spawn``: the
    parent may hold Zenoh or viser threads). `progress` is a :class:`Progress` (one step per
    finished run) or None."""
    for c in configs:
        c.validate()
    sub = progress.sub if progress is not None else None
    out = run_jobs(
        _run_one,
        configs,
        workers,
        progress,
        [f"{c.object}/{c.mode}" for c in configs],
        local=lambda c: run_grasp(c, sub, trace),
    )
    if not trace:
        out = [RunResult(r.summary, {}) for r in out]
    return out
