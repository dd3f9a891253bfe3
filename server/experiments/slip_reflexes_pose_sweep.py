"""A pinch whose closure presses the sensed tips into the block's face: the quick Fig. 8-10
trials on one grasp pose (docs/slip_reflex.md "A pinch that presses into the face", "Side
grasps and block size" for ``--kind side`` and ``--half-size``, and "Closure shares" for
``--thumb-share`` and ``--distal-share``).

``python -m server.experiments.slip_reflexes_pose_sweep [--kind top|side]
[--pose=dx,dy,dz[,roll[,pitch]]] ... [--half-size H ...] [--thumb-share S ...]
[--distal-share D ...] [--workers 2]`` runs, per ``--pose`` (default ``PINCH``), per
``--half-size`` and per closure share (every combination), the quick run's Fig. 8-10 trials
(``slip_reflexes_sources.VARIANT_KEYS`` of ``slip_reflexes.trial_plan(True)``, the pinch's gain
set and I_FF) with that grasp of kind ``--kind`` (``sim.objects.Grasp``: ``dx``, ``dy``, ``dz``
[m], ``roll``, ``pitch`` [rad], the last two top grasps only) for the three blocks and the tied
blocks alike (:data:`POSED_OBJECTS`: one pose, no per-surface poses) and, with
``--half-size H``, the three Fig. 10 blocks' common x/y half-size H [m] (their own 0.025 m;
height and mass unchanged, the tied blocks unchanged; :func:`block_half_size`, in the probe's
processes only), with ``--thumb-share S`` / ``--distal-share D`` a SoftHand whose synergy's
tendon moment arms are S times their own on the thumb's three joints and D times on the long
fingers' PIP and DIP (ligament stiffnesses unchanged; :func:`closure_shares`, the trials'
plants in the probe's processes only; the default hand is unchanged), and prints one JSON
line per pose, size and share: the experiment's Fig. 8-10 claims (``slip_reflexes.pick_claims``,
as ``slip_reflexes_sources.variant_claims``), the Fig. 8 / 9 / 10 numbers of
``slip_reflexes_sources.run_variant``, and, from the three Fig. 10 Impedance trials recorded
at 1 ms (``slip_reflexes_sources.record``'s signals, one run), the thumb's and middle tip's
hold ``use`` = (|F_t|/mu_T + |tau|/mu_R)/F_n, F_t/F_n and F_n per surface, each hand body's
mean force on the block over the hold in the block's frame (which tips carry the weight) and
the two sensed tips' share of it, and the middle tip's slide against the block
(``pad_slip_lift_hold_max_m``). Write
``--pose=-0.07,...`` (with ``=``: argparse reads a leading ``-`` as an option).
``--table FILE`` prints those JSON lines as the doc's markdown rows instead, and
``--tips-table FILE`` as the rows of its hold table (per surface: tips and their forces).

Importing it runs nothing. Units: lengths [m] (the table: [mm]); angles [rad]; forces [N];
use, F_t/F_n [-]; K paper Nm/rad.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import itertools
import json
import math
import sys
from collections.abc import Iterator, Mapping
from typing import Any

import mujoco
import numpy as np

from controllers.slip_reflex import SlipReflexController
from server.experiments import slip_trial
from server.experiments.slip_reflexes import SURFACES
from server.experiments.slip_reflexes_sources import (
    PHASES,
    SENSED,
    IndexSettings,
    record_run,
    variant_claims,
    variant_plan,
)
from server.experiments.slip_trial import TrialConfig, run_trial, summarise
from sim.control_loop import StepResult
from sim.errors import ConfigError
from sim.hand_spec import HandSpec
from sim.hands.softhand import PINCH
from sim.objects import GRASP_KINDS, OBJECTS, Grasp
from sim.plant import Plant
from sim.scene import SceneConfig
from sim.softhand import softhand_spec

#: Objects whose pinch the swept pose replaces: the three Fig. 10 blocks and the Fig. 9 tied
#: blocks, alike.
POSED_OBJECTS = ("block_tape", "block_wood", "block_sandpaper", "tied_blocks")
#: ``--pose`` fields, in order (``sim.objects.Grasp``'s; roll and pitch may be left off: 0).
POSE_FIELDS = ("dx", "dy", "dz", "roll", "pitch")
#: The three Fig. 10 blocks, whose common x/y half-size ``--half-size`` sets.
SIZED_OBJECTS = tuple(SURFACES.values())
#: ``--half-size`` range [m]: a block 3-9 cm across (the blocks' own 5 cm; the open hand's
#: reach across the pinch bounds it above).
HALF_SIZE_RANGE = (0.015, 0.045)
#: ``--thumb-share`` and ``--distal-share`` range [-]: the scaled joints' tendon moment arms
#: from half to twice their own (``sim/softhand.py`` ``_THUMB``, ``_FLEX``).
SHARE_RANGE = (0.5, 2.0)
#: The joints whose synergy coefficient ``--thumb-share`` scales: the thumb's three.
THUMB_JOINTS = ("thumb_cmc", "thumb_mcp", "thumb_ip")
#: The joints whose synergy coefficient ``--distal-share`` scales: the long fingers' PIP and
#: DIP (their MCP and ab/adduction keep theirs, so D is the distal joints' share relative
#: to the proximal one).
DISTAL_JOINTS = tuple(
    f"{f}_{j}" for f in ("index", "middle", "ring", "little") for j in ("pip", "dip")
)
#: The bodies of the two sensed (F/T) tips in :func:`object_forces`.
SENSED_BODIES = tuple(f"{f}_tip" for f in SENSED)
#: The Fig. 10 Impedance trial of each surface (tape's is Fig. 8's), recorded at 1 ms.
RECORDED = {
    "tape": "fig8/impedance",
    "wood": "surface/wood/impedance",
    "sandpaper": "surface/sandpaper/impedance",
}


@dataclasses.dataclass(frozen=True)
class PosedTrial(TrialConfig):
    """A :class:`TrialConfig` whose scene grasps have `poses` on top of the trial's own
    (``TrialConfig.grasps`` is a property, so it cannot be replaced as a field).

    Attributes:
        poses: Object name -> grasp that replaces its pinch (``sim.objects.Grasp``).
    """

    poses: Mapping[str, Grasp] = dataclasses.field(default_factory=dict)

    @property
    def grasps(self) -> dict[str, Grasp]:
        """The trial's grasps with :attr:`poses` on top."""
        return {**super().grasps, **dict(self.poses)}


def parse_pose(text: str, kind: str = "top") -> Grasp:
    """``dx,dy,dz[,roll[,pitch]]`` ([m], [rad]) as a :class:`Grasp` of `kind` (``top`` or
    ``side``); ValueError naming the field for a missing, extra or non-finite number
    (``Grasp`` checks the ranges and that roll and pitch are 0 for a side grasp:
    ``sim.errors.ConfigError``)."""
    parts = [p.strip() for p in text.split(",")]
    if not 3 <= len(parts) <= len(POSE_FIELDS):
        raise ValueError(
            f"--pose: got {text!r}; expected {','.join(POSE_FIELDS[:3])}[,roll[,pitch]] (m, rad)"
        )
    values: dict[str, float] = {}
    for name, p in zip(POSE_FIELDS, parts, strict=False):
        try:
            v = float(p)
        except ValueError:
            raise ValueError(f"--pose: {name} must be a number, got {p!r}") from None
        if not math.isfinite(v):
            raise ValueError(f"--pose: {name} must be finite, got {p!r}")
        values[name] = v
    return Grasp(kind, **values)


def check_in_range(
    v: float, given: object, option: str, bounds: tuple[float, float], unit: str = ""
) -> float:
    """`v` as a float if it is a finite number in `bounds` (closed), else ValueError naming
    `option`, the range (in `unit`) and what was `given`."""
    lo, hi = bounds
    if not (isinstance(v, int | float) and math.isfinite(v) and lo <= v <= hi):
        raise ValueError(f"{option} must be a number in [{lo}, {hi}]{unit}, got {given!r}")
    return float(v)


def _number(text: str) -> float:
    """`text` as Python's ``float`` reads it; NaN (refused by :func:`check_in_range`) if it
    is not a number."""
    try:
        return float(text)
    except ValueError:
        return math.nan


def check_half_size(v: float, given: object) -> float:
    """`v` [m] if it is a finite number in :data:`HALF_SIZE_RANGE`, else ValueError naming
    ``--half-size``, the range and what was `given`."""
    return check_in_range(v, given, "--half-size", HALF_SIZE_RANGE, " m")


def parse_half_size(text: str) -> float:
    """``--half-size`` [m] as a float (:func:`check_half_size`)."""
    return check_half_size(_number(text), text)


@contextlib.contextmanager
def block_half_size(half: float | None) -> Iterator[None]:
    """Within the block, the three Fig. 10 blocks (:data:`SIZED_OBJECTS`) of the object
    catalogue (``sim.objects.OBJECTS``, this process only) have the x/y half-size `half` [m]
    (height, mass, surface unchanged); None: their own. Restored on exit."""
    if half is None:
        yield
        return
    check_half_size(half, half)
    saved = {n: OBJECTS[n] for n in SIZED_OBJECTS}
    try:
        for name, spec in saved.items():
            (g,) = spec.geoms
            sized = dataclasses.replace(g, size=(half, half, *g.size[2:]))
            OBJECTS[name] = dataclasses.replace(spec, geoms=(sized,))
        yield
    finally:
        OBJECTS.update(saved)


def check_share(v: float, given: object, option: str) -> float:
    """`v` [-] if it is a finite number in :data:`SHARE_RANGE`, else ValueError naming
    `option` (``--thumb-share`` or ``--distal-share``), the range and what was `given`."""
    return check_in_range(v, given, option, SHARE_RANGE)


def _share_parser(option: str) -> Any:
    def parse(text: str) -> float:
        try:
            return check_share(_number(text), text, option)
        except ValueError as exc:  # argparse prints this one's message as it is
            raise argparse.ArgumentTypeError(str(exc)) from None

    return parse


#: ``--thumb-share`` and ``--distal-share`` as floats (:func:`check_share`;
#: ``argparse.ArgumentTypeError`` with its message).
parse_thumb_share = _share_parser("--thumb-share")
parse_distal_share = _share_parser("--distal-share")


def shared_spec(thumb: float = 1.0, distal: float = 1.0) -> HandSpec:
    """The SoftHand (``sim.softhand.softhand_spec``) whose synergy's tendon moment arms
    (``ActuationGroupSpec.coefficients``) are `thumb` times their own on the thumb's joints
    (:data:`THUMB_JOINTS`) and `distal` times on the long fingers' PIP and DIP
    (:data:`DISTAL_JOINTS`), each in :data:`SHARE_RANGE` (ValueError naming the option).
    The ligament stiffnesses stay, so a scaled joint's free angle c T / K scales too: it
    reaches its limit at its own tension over the share."""
    thumb = check_share(thumb, thumb, "--thumb-share")
    distal = check_share(distal, distal, "--distal-share")
    scale = {j: thumb for j in THUMB_JOINTS} | {j: distal for j in DISTAL_JOINTS}
    spec = softhand_spec()
    (group,) = spec.actuation
    coefficients = {j: c * scale.get(j, 1.0) for j, c in group.coefficients.items()}
    shared = dataclasses.replace(
        spec, actuation=(dataclasses.replace(group, coefficients=coefficients),)
    )
    shared.validate()
    return shared


@contextlib.contextmanager
def closure_shares(thumb: float = 1.0, distal: float = 1.0) -> Iterator[None]:
    """Within the block, every trial's plant (``slip_trial.run_trial``'s ``SceneConfig``, this
    process only) is built on :func:`shared_spec` (`thumb`, `distal`) instead of the default
    SoftHand; both 1: unchanged. Restored on exit. ``sim/softhand.py``, the hand registry
    and every other ``SceneConfig`` keep the default hand."""
    spec = shared_spec(thumb, distal)
    if thumb == 1.0 and distal == 1.0:
        yield
        return

    @dataclasses.dataclass(frozen=True)
    class SharedScene(SceneConfig):
        hand: HandSpec = dataclasses.field(default_factory=lambda: spec)

    saved = slip_trial.SceneConfig
    slip_trial.SceneConfig = SharedScene  # type: ignore[misc]
    try:
        yield
    finally:
        slip_trial.SceneConfig = saved  # type: ignore[misc]


def pose_plan(pose: Grasp) -> dict[str, PosedTrial]:
    """The quick Fig. 8-10 trials (``slip_reflexes_sources.variant_plan`` without extra
    gains) with `pose` for every object of :data:`POSED_OBJECTS`."""
    out: dict[str, PosedTrial] = {}
    for key, cfg in variant_plan({}).items():
        fields = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}
        poses = {o: pose for o in POSED_OBJECTS if o == cfg.object_name}
        out[key] = PosedTrial(**fields, poses=poses)
    return out


def object_forces(plant: Plant) -> dict[str, np.ndarray]:
    """Per body touching the object, the total contact force it exerts on the object now, in
    the object's frame (3,) [N] (for the blocks: x, y across the faces, z along the height;
    ``mujoco.mj_contactForce``)."""
    m, d = plant.model, plant.data
    obj = m.body("object").id
    r_world_obj = d.xmat[obj].reshape(3, 3)
    f6 = np.zeros(6)
    out: dict[str, np.ndarray] = {}
    for j in range(d.ncon):
        con = d.contact[j]
        b1, b2 = (int(m.geom_bodyid[g]) for g in con.geom)
        if obj not in (b1, b2) or b1 == b2:
            continue
        mujoco.mj_contactForce(m, d, j, f6)
        # contact frame -> world: the force on geom2 by geom1
        f_world = con.frame.reshape(3, 3).T @ f6[:3]
        name = m.body(b1 if b2 == obj else b2).name
        f_obj = r_world_obj.T @ (f_world if b2 == obj else -f_world)
        out[name] = out.get(name, np.zeros(3)) + f_obj
    return out


def record_trial(
    cfg: TrialConfig,
) -> tuple[dict[str, Any], dict[str, np.ndarray], IndexSettings, dict[str, list[float]]]:
    """`cfg`'s summary (``slip_trial.summarise``), its 1 ms recording from the grasp on
    (``slip_reflexes_sources.SIGNALS``, as its ``record``) with the controller's index
    settings, and the hold's mean :func:`object_forces` per body [N] (object frame), from one
    run."""
    forces: dict[str, np.ndarray] = {}
    n_hold = [0]

    def hold_forces(phase: str, plant: Plant, ctl: SlipReflexController, step: StepResult) -> None:
        if phase == "hold":
            n_hold[0] += 1
            for name, force in object_forces(plant).items():
                forces[name] = forces.get(name, np.zeros(3)) + force

    rec, settings, res = record_run(cfg, hold_forces)
    mean = {k: [round(float(x), 3) for x in v / max(1, n_hold[0])] for k, v in forces.items()}
    return summarise(res), rec, settings, mean


def hold_tips(
    rec: Mapping[str, np.ndarray], ix: IndexSettings, phase: str = "hold"
) -> dict[str, dict[str, float | None]]:
    """Per sensed tip, means over the `phase` ticks it is in contact (F_n at least
    ``ix.contact_force``): ``use`` = (|F_t|/mu_T + |tau|/mu_R)/F_n [-] (1: on eq 1's limit),
    ``ft_fn`` = |F_t|/F_n [-], ``fn`` [N], and ``contact`` (share of the phase's ticks) [-];
    None without contact."""
    w = np.asarray(rec["phase"]) == PHASES.index(phase)
    out: dict[str, dict[str, float | None]] = {}
    for f in SENSED:
        fn = np.asarray(rec[f"fn_{f}"])
        ft = np.asarray(rec[f"ft_{f}"])
        tau = np.abs(np.asarray(rec[f"tau_{f}"]))
        on = w & (fn >= ix.contact_force)
        if not on.any():
            out[f] = {"use": None, "ft_fn": None, "fn": None, "contact": 0.0}
            continue
        use = (ft[on] / ix.mu_t + tau[on] / ix.mu_r) / fn[on]
        out[f] = {
            "use": round(float(np.mean(use)), 3),
            "ft_fn": round(float(np.mean(ft[on] / fn[on])), 3),
            "fn": round(float(np.mean(fn[on])), 3),
            "contact": round(float(on.sum() / max(1, int(w.sum()))), 3),
        }
    return out


#: One job of :func:`run_pose`: trial key, its config, the blocks' half-size [m] (None: their
#: own) and the thumb and distal closure shares (:func:`closure_shares`).
Job = tuple[str, TrialConfig, float | None, float, float]


def _job(item: Job) -> tuple[str, dict[str, Any], dict[str, Any] | None]:
    key, cfg, half, thumb, distal = item
    with block_half_size(half), closure_shares(thumb, distal):
        if key not in RECORDED.values():
            return key, summarise(run_trial(cfg)), None
        summary, rec, ix, forces = record_trial(cfg)
    return key, summary, {**hold_tips(rec, ix), "forces": forces}


def sensed_share(forces: Mapping[str, Any]) -> float:
    """The two sensed tips' (:data:`SENSED_BODIES`) share of the summed |force| [-] of every
    hand body on the block (`forces`: body -> force (3,) [N], :func:`object_forces`' means);
    0 when no hand body touches it."""
    norms = {b: float(np.linalg.norm(f)) for b, f in forces.items()}
    total = sum(norms.values())
    return sum(norms.get(b, 0.0) for b in SENSED_BODIES) / total if total > 0 else 0.0


def run_pose(
    pose: Grasp,
    workers: int = 2,
    half_size: float | None = None,
    thumb_share: float = 1.0,
    distal_share: float = 1.0,
) -> dict[str, Any]:
    """:func:`pose_plan` of `pose` on `workers` processes, the blocks' half-size `half_size`
    [m] (:func:`block_half_size`; None: their own) and the hand's closure shares
    `thumb_share`, `distal_share` (:func:`closure_shares`; 1: the SoftHand's own): the pose,
    its kind, the half-size, the shares, the claims (``variant_claims``) and their count, the
    Fig. 8 / 9 / 10 numbers, per surface the hold's tips (:func:`hold_tips`) and, under
    ``forces``, each hand body's mean force on the block in the hold (:func:`object_forces`,
    block frame) [N] and, under ``sensed_share``, the sensed tips' share of it
    (:func:`sensed_share`), and the middle tip's slide in lift and hold and to the end [m]."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    plan = pose_plan(pose)
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max(1, workers), mp_context=ctx) as ex:
        jobs = [(k, c, half_size, thumb_share, distal_share) for k, c in plan.items()]
        done = list(ex.map(_job, jobs))
    trials = {k: s for k, s, _ in done}
    tips = {s: next(t for k, _, t in done if k == RECORDED[s]) for s in SURFACES}
    for t in tips.values():
        if t is not None:
            t["sensed_share"] = round(sensed_share(t["forces"]), 3)
    claims = variant_claims(trials)
    sur = {s: trials[RECORDED[s]] for s in SURFACES}
    fig10 = {
        key: [sur[s][key] for s in SURFACES]
        for key in (
            "held_in_air",
            "delta_k_mean",
            "delta_q_mean_rad",
            "grip_mean_hold_n",
            "safety_margin",
        )
    }
    fig10["middle_slide_lift_hold_m"] = [
        sur[s]["pad_slip_lift_hold_max_m"].get("middle") for s in SURFACES
    ]
    fig10["middle_slide_m"] = [sur[s]["pad_slip_max_m"].get("middle") for s in SURFACES]
    fig8 = {
        m: {
            k: trials[f"fig8/{m}"][k]
            for k in (
                "held_in_air",
                "rel_disp_lift_hold_max_m",
                "slip_events_lift_hold",
                "pad_slip_lift_hold_max_m",
                "pad_slip_lift_hold_events",
                "grip_peak_n",
                "grip_mean_n",
            )
        }
        for m in ("baseline", "current", "pose", "impedance")
    }
    fig9 = {m: trials[f"fig9/{m}"]["held_in_air"] for m in ("baseline", "impedance")}
    fig9["delta_k_mean"] = trials["fig9/impedance"]["delta_k_mean"]
    return {
        "pose": {f: getattr(pose, f) for f in POSE_FIELDS},
        "kind": pose.kind,
        "half_size": half_size,
        "thumb_share": thumb_share,
        "distal_share": distal_share,
        "n_claims": sum(claims.values()),
        "claims": claims,
        "tips": tips,
        "fig8": fig8,
        "fig9": fig9,
        "fig10": fig10,
        "baseline_held": {
            "ifloor_sandpaper": trials["ifloor/sandpaper"]["held_in_air"],
            **{s: trials[f"surface/{s}/baseline"]["held_in_air"] for s in ("wood", "sandpaper")},
        },
    }


#: Short names of the Fig. 8-10 claims (``slip_reflexes.pick_claims``) in the doc's tables.
CLAIM_ABBREV = {
    "fig8_baseline_loses_tape_block": "8 base",
    "fig8_all_reflexes_hold_tape_block": "8 all hold",
    "fig8_pose_and_impedance_stop_slip": "8 stop",
    "fig8_pose_and_impedance_stop_slip_in_lift_and_hold": "8 stop l+h",
    "fig8_no_slip_at_the_sensed_tips_in_lift_and_hold": "8 tips",
    "fig8_impedance_lower_peak_force": "8 peak",
    "fig8_impedance_lower_mean_force": "8 mean",
    "fig10_i_ff_just_enough_for_sandpaper": "10 I_FF",
    "fig10_baseline_loses_tape_and_wood": "10 base",
    "fig10_impedance_holds_all_surfaces": "10 holds",
    "fig10_reflex_only_for_slippery": "10 ΔK",
    "fig10_normal_force_tape_wood_sandpaper": "10 grip",
    "fig10_safety_margin_in_human_range": "10 margin",
    "fig9_impedance_holds_tied_blocks": "9 holds",
    "fig9_baseline_loses_tied_blocks": "9 base",
    "fig9_impedance_raises_k_with_the_load": "9 ΔK",
}


def _f(x: Any, scale: float = 1.0, nd: int = 2) -> str:
    return "—" if x is None else f"{float(x) * scale:.{nd}f}"


def pose_label(r: Mapping[str, Any]) -> str:
    """The first column of the doc's tables: a :func:`run_pose` result's pose (``side`` first
    for a side grasp), its blocks' half-size and its closure shares where not their own."""
    p = r["pose"]
    kind = r.get("kind", "top")
    pose = ", ".join(f"{p[f]:+.3g}" for f in (POSE_FIELDS if kind == "top" else POSE_FIELDS[:3]))
    if kind != "top":
        pose = f"{kind} {pose}"
    if r.get("half_size") is not None:
        pose += f"; h {r['half_size'] * 1e3:.1f} mm"
    for key, name in (("thumb_share", "thumb"), ("distal_share", "distal")):
        if r.get(key, 1.0) != 1.0:
            pose += f"; {name} ×{r[key]:g}"
    return pose


def table_row(r: Mapping[str, Any], ref: Mapping[str, bool] | None = None) -> str:
    """One markdown row of docs/slip_reflex.md's pose table from a :func:`run_pose` result;
    the claims won and lost against `ref` (claim -> holds; None: none listed) by
    :data:`CLAIM_ABBREV`."""
    pose = pose_label(r)
    tips = r["tips"]

    def tip(f: str) -> str:
        return " / ".join(
            "—"
            if tips[s][f]["use"] is None
            else f"{tips[s][f]['use']:.2f}, {tips[s][f]['ft_fn']:.2f}"
            for s in SURFACES
        )

    t10 = r["fig10"]
    held = ["" if h else " lost" for h in t10["held_in_air"]]
    f8 = r["fig8"]

    def f8m(m: str) -> str:
        s = f8[m]
        lost = "" if s["held_in_air"] else " lost"
        return f"{_f(s['rel_disp_lift_hold_max_m'], 1e3, 1)} ({s['slip_events_lift_hold']}){lost}"

    cols = [
        pose,
        f"**{r['n_claims']}**",
        tip("middle"),
        tip("thumb"),
        " / ".join(_f(x, 1e3, 1) for x in t10["middle_slide_lift_hold_m"]),
        " / ".join(_f(x) + h for x, h in zip(t10["delta_k_mean"], held, strict=True)),
        " / ".join(_f(x, nd=3) for x in t10["delta_q_mean_rad"]),
        " / ".join(_f(x, nd=1) for x in t10["grip_mean_hold_n"]),
        " / ".join(_f(x, 100, 0) for x in t10["safety_margin"]) + " %",
        " / ".join(_f(tips[s].get("sensed_share"), 100, 0) for s in SURFACES) + " %",
        f"{f8m('pose')} / {f8m('impedance')}",
        f"{'held' if r['fig9']['impedance'] else 'lost'}, {_f(r['fig9']['delta_k_mean'])}",
    ]
    claims: Mapping[str, bool] = r["claims"]
    if ref is not None:
        for holds in (True, False):
            diff = [
                CLAIM_ABBREV[k] for k, v in claims.items() if v is holds and ref[k] is not holds
            ]
            cols.append(", ".join(diff) or "—")
    return "| " + " | ".join(cols) + " |"


def tips_rows(r: Mapping[str, Any]) -> list[str]:
    """Per surface, one markdown row of the doc's hold table from a :func:`run_pose` result
    (Fig. 10 Impedance): pose label, block, held, mean ΔK, hold grip [N], the middle and thumb
    tips' use, F_t/F_n and F_n [N] (:func:`hold_tips`), their mean force on the block
    (x, y, z [N], block frame) and the sensed tips' share of the hand's force."""

    def tip(t: Mapping[str, Any]) -> str:
        return "—" if t["use"] is None else f"{t['use']:.2f}, {t['ft_fn']:.2f}, {t['fn']:.2f}"

    def force(f: list[float] | None) -> str:
        return "—" if f is None else ", ".join(f"{x:+.2f}" for x in f)

    t10 = r["fig10"]
    rows = []
    for i, s in enumerate(SURFACES):
        t = r["tips"][s]
        cols = [
            pose_label(r) if i == 0 else "",
            s,
            "held" if t10["held_in_air"][i] else "lost",
            _f(t10["delta_k_mean"][i]),
            _f(t10["grip_mean_hold_n"][i], nd=1),
            tip(t["middle"]),
            tip(t["thumb"]),
            force(t["forces"].get("middle_tip")),
            force(t["forces"].get("thumb_tip")),
            _f(t.get("sensed_share"), 100, 0) + " %",
        ]
        rows.append("| " + " | ".join(cols) + " |")
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--kind",
        choices=GRASP_KINDS,
        default="top",
        help="grasp kind of every --pose (side: dx,dy,dz only)",
    )
    ap.add_argument(
        "--pose",
        action="append",
        help="dx,dy,dz[,roll[,pitch]] [m, rad] of the grasp (repeatable; default PINCH)",
    )
    ap.add_argument(
        "--half-size",
        action="append",
        type=parse_half_size,
        help=f"the three blocks' x/y half-size [m] in {list(HALF_SIZE_RANGE)} (repeatable; "
        "default their own 0.025)",
    )
    lo, hi = SHARE_RANGE
    ap.add_argument(
        "--thumb-share",
        action="append",
        type=parse_thumb_share,
        help=f"scale of the thumb joints' tendon moment arms in [{lo}, {hi}] (repeatable; "
        "default 1: the SoftHand's own)",
    )
    ap.add_argument(
        "--distal-share",
        action="append",
        type=parse_distal_share,
        help=f"scale of the long fingers' PIP and DIP tendon moment arms in [{lo}, {hi}] "
        "(repeatable; default 1: the SoftHand's own)",
    )
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--table",
        help="print the markdown rows of this file's JSON lines (claims against the first)",
    )
    ap.add_argument(
        "--tips-table",
        help="print the hold table's markdown rows (per surface: tips, forces, sensed share) "
        "of this file's JSON lines",
    )
    a = ap.parse_args(argv)
    if a.table:
        with open(a.table) as fh:
            results = [json.loads(line) for line in fh if line.strip()]
        for r in results:
            print(table_row(r, results[0]["claims"]))
        return 0
    if a.tips_table:
        with open(a.tips_table) as fh:
            for line in fh:
                if line.strip():
                    print("\n".join(tips_rows(json.loads(line))))
        return 0
    try:
        poses = [parse_pose(p, a.kind) for p in a.pose] if a.pose else [PINCH]
    except (ValueError, ConfigError) as exc:
        ap.error(str(exc))
    if a.kind != "top" and not a.pose:
        ap.error(f"--kind {a.kind} needs --pose (the default PINCH is a top grasp)")
    grid = itertools.product(
        poses, a.half_size or [None], a.thumb_share or [1.0], a.distal_share or [1.0]
    )
    for pose, half, thumb, distal in grid:
        print(json.dumps(run_pose(pose, a.workers, half, thumb, distal)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
