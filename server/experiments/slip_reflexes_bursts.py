"""What the remaining slip of a pinch trial is: swing about the pinch or sliding through the
pads, burst by burst (docs/slip_reflex.md "What the remaining slip is").

``python -m server.experiments.slip_reflexes_bursts [mode ...] [--object block_tape]
[--i-ff 0.45] [--gains k=v,...] [--lift-time 2.0] [--pose dx,dy,dz]`` runs the quick Fig. 8
trial (pinch, its gain set, no place; ``--pose`` the object's pinch pose in place of
``PINCH_GRASPS[object]``; :func:`server.experiments.slip_trial.run_trial`) with a per-tick hook that
keeps the poses of the palm, the object and the two sensed tip bodies and the contact
centroids of the thumb tip and of the opposed finger tips (index, middle, ring, little), and
prints, per slip event (the experiment's own: palm-frame speed above ``SLIP_SPEED`` for
``SLIP_MIN_TIME``, sampled at ``TRACE_DT``) and over the whole lift and hold, the object's
displacement in the palm split into

* **slide**: the displacement of the object's material point at the pinch point (the middle
  of the thumb's and the fingers' contact centroids at the interval's start): the block
  sliding through the pads (and the fingers yielding);
* **swing**: the rest, (R_0 - R_1) b with b the pinch point in the object's frame: the
  rotation of the object about the pinch point; its angle about the pinch axis (thumb centroid
  to finger centroid, which runs along both contact normals) and the rest of the rotation;

and at each sensed tip the object's slip against the tip body itself (the material points at
the tip's contact centroid: **pad slide** [mm]; the relative rotation about the contact normal:
**pad spin** [deg]), so a swing the soft fingers follow (no slip at the pads) is told from a
slip. With it, what the reflex did over the burst: peak S_w, Δq_d and K at its start and end,
the grip.

Units: lengths [m] in the traces, [mm] and [deg] in the summaries; forces [N]; K paper Nm/rad.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from typing import Any, NamedTuple

import numpy as np

from controllers.rotations import axis_angle
from controllers.slip_reflex import SlipReflexController
from controllers.slip_reflex_params import SlipReflexParams
from server.experiments.slip_reflexes import I_FF_FIG8, PUSH, QUICK
from server.experiments.slip_trial import (
    TRACE_DT,
    TrialConfig,
    run_trial,
    slip_intervals,
)
from sim.control_loop import StepResult
from sim.hands.softhand import PINCH_GRASPS
from sim.objects import Grasp
from sim.plant import Plant

#: Phases of a probed trial, in order.
PHASES = ("approach", "grasp", "lift", "hold", "push", "after_push")
#: The fingers opposed to the thumb in the pinch (their tips' contacts make the finger
#: centroid).
OPPOSED = ("index", "middle", "ring", "little")
#: The sensed tips (000's ThimbleSenses).
SENSED = ("thumb", "middle")


class Pose(NamedTuple):
    """Rigid poses of one sample, world frame: positions (n, 3) [m], rotations (n, 3, 3)."""

    pos: np.ndarray
    rot: np.ndarray


def relative(base: Pose, body: Pose) -> Pose:
    """`body` in the frame of `base` (sample by sample): p = R_b^T (x - x_b), R = R_b^T R."""
    rt = np.transpose(base.rot, (0, 2, 1))
    return Pose(np.einsum("nij,nj->ni", rt, body.pos - base.pos), rt @ body.rot)


class Split(NamedTuple):
    """Displacement of an object between two samples, in the base frame.

    Attributes:
        total: Displacement of the object's origin (its centre of mass) (3,) [m].
        slide: Displacement of the object's material point at the pivot (3,) [m].
        swing: total - slide = (R_0 - R_1) b, the rotation about the pivot (3,) [m].
        angle_axis: Rotation about the given axis [rad] (signed, the axis' right hand).
        angle_other: Magnitude of the rest of the rotation [rad].
    """

    total: np.ndarray
    slide: np.ndarray
    swing: np.ndarray
    angle_axis: float
    angle_other: float


def split_motion(
    c0: np.ndarray,
    r0: np.ndarray,
    c1: np.ndarray,
    r1: np.ndarray,
    pivot: np.ndarray,
    axis: np.ndarray,
) -> Split:
    """Split the object's move from pose (c0, r0) to (c1, r1) (origin (3,) [m], rotation
    (3, 3), in one base frame) into the slide of its material point at `pivot` (3,) [m] (where
    it is at the first pose) and the swing about it; the rotation R_1 R_0^T as its angle about
    the unit `axis` (3,) and the rest."""
    b = r0.T @ (pivot - c0)  # the pivot in the object's frame
    slide = c1 + r1 @ b - pivot
    total = c1 - c0
    w = axis_angle(r1 @ r0.T)
    n = axis / np.linalg.norm(axis)
    along = float(w @ n)
    return Split(total, slide, total - slide, along, float(np.linalg.norm(w - along * n)))


def pad_slip(
    obj0: Pose, tip0: Pose, obj1: Pose, tip1: Pose, point: np.ndarray, normal: np.ndarray
) -> tuple[float, float]:
    """Slip of the object against a tip body between two samples (one-sample poses, world):
    the distance [m] between the object's and the tip's material points that coincide at
    `point` (3,) [m] at the first sample, and the relative rotation about the contact
    `normal` (3,) (world, at the first sample) [rad]."""
    bo = obj0.rot[0].T @ (point - obj0.pos[0])
    bt = tip0.rot[0].T @ (point - tip0.pos[0])
    xo = obj1.pos[0] + obj1.rot[0] @ bo
    xt = tip1.pos[0] + tip1.rot[0] @ bt
    rel0 = tip0.rot[0].T @ obj0.rot[0]
    rel1 = tip1.rot[0].T @ obj1.rot[0]
    w = axis_angle(rel1 @ rel0.T)  # tip frame
    n_tip = tip0.rot[0].T @ (normal / np.linalg.norm(normal))
    return float(np.linalg.norm(xo - xt)), float(w @ n_tip)


# ------------------------------------------------------------------ recording
#: Signals of a recording (each (n,) unless noted; every control tick from the grasp on).
SCALARS = (
    "t phase s_w delta_q stiffness current_cmd grip fn_thumb fn_middle height table_hand".split()
)
#: Bodies whose world pose is kept (``<name>_pos`` (n, 3), ``<name>_rot`` (n, 3, 3)).
BODIES = ("palm", "object", "thumb_tip", "middle_tip")
#: Contact centroids kept (``<name>_c`` (n, 3) world [m], NaN without contact;
#: ``<name>_n`` (n, 3) the force-weighted contact normal, from the object into the tip).
CENTROIDS = ("thumb", "fingers", "middle")


def record(cfg: TrialConfig) -> dict[str, np.ndarray]:
    """1 ms recording of `cfg` from the grasp on (:data:`SCALARS`, :data:`BODIES`,
    :data:`CENTROIDS`)."""
    rows: dict[str, list[Any]] = {k: [] for k in SCALARS}
    for b in BODIES:
        rows[f"{b}_pos"], rows[f"{b}_rot"] = [], []
    for c in CENTROIDS:
        rows[f"{c}_c"], rows[f"{c}_n"] = [], []
    ids: dict[str, Any] = {}

    def resolve(plant: Plant) -> None:
        m = plant.model
        tips = plant.monitor.tip_geoms
        ids["body"] = {
            "palm": m.body("hand_palm").id,
            "object": m.body("object").id,
            "thumb_tip": int(m.geom_bodyid[tips["thumb"]]),
            "middle_tip": int(m.geom_bodyid[tips["middle"]]),
        }
        geom_group = np.full(m.ngeom, -1)
        geom_group[tips["thumb"]] = 0
        for f in OPPOSED:
            if f in tips:
                geom_group[tips[f]] = 1
        ids["group"] = geom_group
        ids["middle"] = tips["middle"]
        ids["object"] = plant.monitor.is_object_geom
        ids["table"] = m.geom("table").id

    def hook(phase: str, plant: Plant, ctl: SlipReflexController, step: StepResult) -> None:
        if phase == "approach":
            return
        if not ids:
            resolve(plant)
        d = plant.data
        tel = ctl.telemetry()
        c = step.frame.tip_contact
        for k, v in (
            ("t", plant.time),
            ("phase", float(PHASES.index(phase))),
            ("s_w", ctl.s_w),
            ("delta_q", float(tel["delta_q"])),  # type: ignore[arg-type]
            ("stiffness", ctl.stiffness),
            ("current_cmd", float(step.command[0])),
            ("grip", plant.monitor.grip_force),
            ("fn_thumb", c["thumb"].fn if "thumb" in c else 0.0),
            ("fn_middle", c["middle"].fn if "middle" in c else 0.0),
            ("height", plant.monitor.height()),
            ("table_hand", float(_table_hand_contacts(d, ids["table"], ids["object"]))),
        ):
            rows[k].append(v)
        for name, bid in ids["body"].items():
            rows[f"{name}_pos"].append(d.xpos[bid].copy())
            rows[f"{name}_rot"].append(d.xmat[bid].reshape(3, 3).copy())
        acc = {k: np.zeros(7) for k in CENTROIDS}  # sum of F_n x, F_n n, F_n
        group, obj = ids["group"], ids["object"]
        for j in range(d.ncon):
            con = d.contact[j]
            g1, g2 = int(con.geom[0]), int(con.geom[1])
            if obj[g1] and group[g2] >= 0:
                tip, sign = g2, 1.0  # the frame's normal points g1 -> g2: object into tip
            elif obj[g2] and group[g1] >= 0:
                tip, sign = g1, -1.0
            else:
                continue
            if con.efc_address < 0:
                continue
            fn = abs(float(d.efc_force[con.efc_address]))
            keys = ["thumb" if group[tip] == 0 else "fingers"]
            if tip == ids["middle"]:
                keys.append("middle")
            for key in keys:
                a = acc[key]
                a[:3] += fn * con.pos
                a[3:6] += fn * sign * con.frame[:3]
                a[6] += fn
        for key, a in acc.items():
            ok = a[6] > 1e-6
            rows[f"{key}_c"].append(a[:3] / a[6] if ok else np.full(3, np.nan))
            rows[f"{key}_n"].append(a[3:6] / np.linalg.norm(a[3:6]) if ok else np.full(3, np.nan))

    run_trial(cfg, hook)
    return {k: np.array(v) for k, v in rows.items()}


def _table_hand_contacts(d: Any, table: int, is_object: np.ndarray) -> int:
    """Contacts of the table geom with anything but the object (the hand or the arm)."""
    n = 0
    for j in range(d.ncon):
        g1, g2 = int(d.contact[j].geom[0]), int(d.contact[j].geom[1])
        if table in (g1, g2) and not (is_object[g1] or is_object[g2]):
            n += 1
    return n


def _pose(rec: dict[str, np.ndarray], name: str, idx: Any = slice(None)) -> Pose:
    return Pose(np.atleast_2d(rec[f"{name}_pos"][idx]), rec[f"{name}_rot"][idx].reshape(-1, 3, 3))


def interval_split(rec: dict[str, np.ndarray], i0: int, i1: int) -> dict[str, Any]:
    """The object's move from sample `i0` to `i1` of `rec` (:func:`record`) in the palm frame
    (:func:`split_motion` about the pinch point at `i0`) and at each sensed tip
    (:func:`pad_slip`), and what the reflex did meanwhile; None entries where a contact is
    missing at `i0`."""
    palm, obj = _pose(rec, "palm"), _pose(rec, "object")
    rel = relative(palm, obj)
    out: dict[str, Any] = {}
    ct, cf = rec["thumb_c"][i0], rec["fingers_c"][i0]
    if np.all(np.isfinite(ct)) and np.all(np.isfinite(cf)):
        p_world = 0.5 * (ct + cf)
        pr = palm.rot[i0]
        pivot = pr.T @ (p_world - palm.pos[i0])
        axis = pr.T @ (cf - ct)
        s = split_motion(rel.pos[i0], rel.rot[i0], rel.pos[i1], rel.rot[i1], pivot, axis)
        out.update(
            total_mm=round(1e3 * float(np.linalg.norm(s.total)), 2),
            slide_mm=round(1e3 * float(np.linalg.norm(s.slide)), 2),
            swing_mm=round(1e3 * float(np.linalg.norm(s.swing)), 2),
            swing_pinch_axis_deg=round(float(np.degrees(s.angle_axis)), 2),
            rotation_other_deg=round(float(np.degrees(s.angle_other)), 2),
            pinch_to_com_mm=round(1e3 * float(np.linalg.norm(rel.pos[i0] - pivot)), 1),
            pinch_above_com_mm=round(
                1e3 * float((palm.rot[i0] @ (pivot - rel.pos[i0]))[2]), 1
            ),  # world z of the pinch point over the centre of mass
        )
    else:
        out.update(total_mm=round(1e3 * float(np.linalg.norm(rel.pos[i1] - rel.pos[i0])), 2))
    for f in SENSED:
        c, n = rec[f"{f}_c"][i0], rec[f"{f}_n"][i0]
        tip = f"{f}_tip"
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(n))):
            out[f"{f}_pad_slide_mm"] = out[f"{f}_pad_spin_deg"] = None
            continue
        d, spin = pad_slip(
            _pose(rec, "object", i0),
            _pose(rec, tip, i0),
            _pose(rec, "object", i1),
            _pose(rec, tip, i1),
            c,
            n,
        )
        out[f"{f}_pad_slide_mm"] = round(1e3 * d, 2)
        out[f"{f}_pad_spin_deg"] = round(float(np.degrees(spin)), 2)
        tp = relative(palm, _pose(rec, tip))
        out[f"{f}_tip_moved_mm"] = round(1e3 * float(np.linalg.norm(tp.pos[i1] - tp.pos[i0])), 2)
    sl = slice(i0, i1 + 1)
    out.update(
        s_w_peak=round(float(np.max(rec["s_w"][sl])), 3),
        delta_q=[round(float(rec["delta_q"][i]), 4) for i in (i0, i1)],
        stiffness=[round(float(rec["stiffness"][i]), 2) for i in (i0, i1)],
        grip=[round(float(rec["grip"][i]), 2) for i in (i0, i1)],
        current_peak=round(float(np.max(rec["current_cmd"][sl])), 3),
    )
    return out


def bursts(rec: dict[str, np.ndarray]) -> dict[str, Any]:
    """Every slip event of the lift, hold, push and after-push of `rec` (the experiment's
    test on the palm-frame speed of the centre of mass, sampled at ``TRACE_DT``) with
    :func:`interval_split`, and the same split over the whole window from the lift's start
    to its largest displacement (the claim's ``rel_disp_max``) and to its end."""
    t, ph = rec["t"], rec["phase"]
    held = np.isin(ph, [PHASES.index(p) for p in ("lift", "hold", "push", "after_push")])
    idx = np.flatnonzero(held)
    dt = float(np.median(np.diff(t)))
    every = max(1, round(TRACE_DT / dt))
    sub = idx[::every]
    rel = relative(_pose(rec, "palm"), _pose(rec, "object"))
    p = rel.pos[sub]
    speed = np.r_[0.0, np.linalg.norm(np.diff(p, axis=0), axis=1) / (every * dt)]
    t0 = float(t[idx[0]])
    out: list[dict[str, Any]] = []
    for a, b in slip_intervals(speed):
        i0, i1 = int(sub[max(a - 1, 0)]), int(sub[b])
        row = {
            "t_s": [round(float(t[i0] - t0), 3), round(float(t[i1] - t0), 3)],
            "phase": PHASES[int(ph[i0])],
        }
        row.update(interval_split(rec, i0, i1))
        out.append(row)
    disp = np.linalg.norm(rel.pos[idx] - rel.pos[idx[0]], axis=1)
    k_max = int(idx[int(np.argmax(disp))])
    return {
        "bursts": out,
        "to_max": {"t_s": round(float(t[k_max] - t0), 3), **interval_split(rec, idx[0], k_max)},
        "to_end": interval_split(rec, int(idx[0]), int(idx[-1])),
    }


#: Windows of :func:`windows`: name -> phases.
WINDOWS = {"lift_hold": ("lift", "hold"), "push": ("push", "after_push")}


def windows(rec: dict[str, np.ndarray], every: float = 0.01) -> dict[str, dict[str, float]]:
    """Per window of :data:`WINDOWS`, from the lift's start (sampled every `every` [s]): the
    largest displacement of the centre of mass in the palm [mm], the largest pad slide of each
    sensed tip (:func:`pad_slip` from the lift's start) [mm], the peak commanded current [A]
    and the peak and mean grip [N]."""
    ph = rec["phase"]
    i0 = int(np.flatnonzero(ph == PHASES.index("lift"))[0])
    dt = float(np.median(np.diff(rec["t"])))
    step = max(1, round(every / dt))
    rel = relative(_pose(rec, "palm"), _pose(rec, "object"))
    obj0 = _pose(rec, "object", i0)
    out: dict[str, dict[str, float]] = {}
    for name, phases in WINDOWS.items():
        w = np.flatnonzero(np.isin(ph, [PHASES.index(p) for p in phases]))
        if not w.size:
            continue
        row = {
            "palm_mm": round(
                1e3 * float(np.max(np.linalg.norm(rel.pos[w] - rel.pos[i0], axis=1))), 2
            )
        }
        for f in SENSED:
            c, n = rec[f"{f}_c"][i0], rec[f"{f}_n"][i0]
            if not (np.all(np.isfinite(c)) and np.all(np.isfinite(n))):
                continue
            tip0 = _pose(rec, f"{f}_tip", i0)
            worst = max(
                pad_slip(obj0, tip0, _pose(rec, "object", i), _pose(rec, f"{f}_tip", i), c, n)[0]
                for i in w[::step]
            )
            row[f"{f}_pad_mm"] = round(1e3 * worst, 2)
        row["current_peak"] = round(float(np.max(rec["current_cmd"][w])), 3)
        row["grip_peak"] = round(float(np.max(rec["grip"][w])), 2)
        row["grip_mean"] = round(float(np.mean(rec["grip"][w])), 2)
        out[name] = row
    return out


def lift_off(rec: dict[str, np.ndarray], k0: float) -> dict[str, Any]:
    """The swing of the lift-off and what the reflex did: the pinch point's height over the
    centre of mass [mm] (world z; at the first sample of the grasp, lift or hold with both the
    thumb and the fingers on the object), the object's largest rotation from its pose at the
    lift's start over lift and hold [deg], its tilt (body z from world z) at the lift's start
    and at most [deg], the largest displacement in the palm [mm], the mean ΔK over lift to
    the end (the experiment's ``delta_k_mean``, K - `k0`) and the ticks with the hand or arm
    on the table over the grasp and over the whole recording."""
    ph = rec["phase"]
    lift = PHASES.index("lift")
    i0 = int(np.flatnonzero(ph == lift)[0])
    lh = np.flatnonzero(np.isin(ph, [lift, PHASES.index("hold")]))
    held = np.flatnonzero(ph >= lift)
    palm, obj = _pose(rec, "palm"), _pose(rec, "object")
    both = np.flatnonzero(
        np.all(np.isfinite(rec["thumb_c"]), axis=1) & np.all(np.isfinite(rec["fingers_c"]), axis=1)
    )
    out: dict[str, Any] = {}
    if both.size:
        j = int(both[0])
        pinch = 0.5 * (rec["thumb_c"][j] + rec["fingers_c"][j])
        out["pinch_first_t_s"] = round(float(rec["t"][j] - rec["t"][i0]), 3)
        out["pinch_above_com_mm"] = round(1e3 * float(pinch[2] - obj.pos[j][2]), 1)
        b = obj.rot[j].T @ (pinch - obj.pos[j])  # object frame
        out["pinch_in_object_mm"] = [round(1e3 * float(x), 1) for x in b]
    rot = [np.linalg.norm(axis_angle(obj.rot[i] @ obj.rot[i0].T)) for i in lh]
    tilt = np.degrees(np.arccos(np.clip(obj.rot[lh][:, 2, 2], -1.0, 1.0)))
    rel = relative(palm, obj)
    grasp = ph == PHASES.index("grasp")
    out.update(
        rotation_max_deg=round(float(np.degrees(np.max(rot))), 1),
        tilt_start_deg=round(float(tilt[0]), 1),
        tilt_max_deg=round(float(np.max(tilt)), 1),
        palm_mm=round(1e3 * float(np.max(np.linalg.norm(rel.pos[lh] - rel.pos[i0], axis=1))), 1),
        delta_k_mean=round(max(float(np.mean(rec["stiffness"][held])) - k0, 0.0), 3),
        table_ticks_grasp=int(np.count_nonzero(rec["table_hand"][grasp])),
        table_ticks=int(np.count_nonzero(rec["table_hand"])),
    )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("modes", nargs="*", default=["pose", "impedance"])
    ap.add_argument("--object", default="block_tape")
    ap.add_argument("--i-ff", type=float, default=I_FF_FIG8)
    ap.add_argument("--gains", default="", help="flat overrides, e.g. c_p=0.2,dq_max=0.2")
    ap.add_argument("--lift-time", type=float, default=TrialConfig.lift_time)
    ap.add_argument("--pose", default="", help="pinch pose dx,dy,dz [m] for --object")
    a = ap.parse_args(argv)
    gains = {k: float(v) for k, v in (kv.split("=") for kv in a.gains.split(",") if kv)}
    if a.pose:
        dx, dy, dz = (float(v) for v in a.pose.split(","))
        PINCH_GRASPS[a.object] = Grasp("top", dx=dx, dy=dy, dz=dz)  # this process only
    for mode in a.modes:
        cfg = TrialConfig(
            object_name=a.object,
            mode=mode,
            i_ff=a.i_ff,
            gains=gains,
            push_force=PUSH[0],
            push_time=PUSH[1],
            lift_time=a.lift_time,
        )
        rec = record(dataclasses.replace(cfg, **QUICK))
        res = bursts(rec)
        for row in res["bursts"]:
            print(mode, "burst", row)
        print(mode, "to_max", res["to_max"])
        print(mode, "to_end", res["to_end"])
        print(mode, "windows", windows(rec))
        k0 = cfg.reflex_gains.get("k_impedance", SlipReflexParams().k_impedance)
        print(mode, "lift_off", lift_off(rec, k0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
