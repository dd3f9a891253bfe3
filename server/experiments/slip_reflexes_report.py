"""Figures and README of the ``slip-reflexes`` experiment (``server/experiments/slip_reflexes.py``):
the tables of Figs. 7-10 and, per claim, what it says when it holds and why it does not when
it fails (the plant's physics)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from server.experiments import claims_line
from server.experiments.slip_reflexes import (
    HUMAN_MARGIN,
    I_FF_FIG8,
    I_FF_STEP,
    I_FF_SURFACES,
    I_FF_TIED,
    MODES,
    NAME,
    PUSH,
    SURFACES,
    SlipReflexesResult,
    surface_trial,
)
from server.experiments.slip_trial import TrialResult

#: What each claim says when it holds and, when it does not, why (the plant's physics).
READING: dict[str, tuple[str, str]] = {
    "fig8_baseline_loses_tape_block": (
        "as 000: with I_FF alone the tape block slides out during the lift.",
        "the baseline keeps the tape block at this I_FF: no reflex is needed.",
    ),
    "fig8_all_reflexes_hold_tape_block": (
        "as 000: Current, Pose and Impedance all keep it through lift, hold and push.",
        "a reflex lost the tape block (see the table).",
    ),
    "fig8_pose_and_impedance_stop_slip": (
        "as 000 Fig. 8: no slip event, the block moves < 5 mm in the palm.",
        "Pose or Impedance let the block slip (see the table).",
    ),
    "fig8_pose_and_impedance_stop_slip_in_lift_and_hold": (
        "as 000 Fig. 8 (the pick: lift-off and hold; its push is Fig. 9's): no slip event, "
        "the block moves < 5 mm in the palm.",
        "Pose or Impedance let the block slip in the lift or the hold (see the table).",
    ),
    "fig8_no_slip_at_the_sensed_tips_in_lift_and_hold": (
        "and where 000 measures slip (at the sensed tips' contacts): the object slips < 5 mm "
        "against each sensed tip in lift and hold, with no slip event there.",
        "Pose or Impedance let the block slip against a sensed tip in the lift or the hold "
        "(see the table).",
    ),
    "fig8_impedance_lower_peak_force": (
        "as 000 Fig. 8 (footnote 8): Impedance reaches the hold with a lower peak grip.",
        "Impedance peaked above Pose.",
    ),
    "fig8_impedance_lower_mean_force": (
        "as 000 Fig. 8: and a lower mean grip.",
        "Impedance held with more mean grip than Pose.",
    ),
    "fig10_i_ff_just_enough_for_sandpaper": (
        "I_FF is the smallest 0.05 A step at which the baseline keeps the sandpaper block.",
        "the baseline does not separate the sandpaper block at these two currents.",
    ),
    "fig10_baseline_loses_tape_and_wood": (
        "as 000: without the reflex the tape and wood blocks are lost.",
        "not as 000: the baseline keeps the wood block at the sandpaper's I_FF. On this "
        "plant the lift threshold is set by the hand closing against its own ligaments, not "
        "by friction: at 0.40 A every surface is lost (the fingers barely press: grip "
        "< 1 N), at 0.45 A wood and sandpaper are held, and on a finer grid the outcome near "
        "the threshold is not ordered by mu (0.44 A lifts wood, not sandpaper; "
        "docs/slip_reflex.md). The grasp is carried mostly by palm and finger contacts the "
        "two ThimbleSenses do not see (tip F_n ~2 N of a ~15 N grip).",
    ),
    "fig10_impedance_holds_all_surfaces": (
        "as 000: Impedance keeps all three blocks.",
        "Impedance lost a block (see the table).",
    ),
    "fig10_reflex_only_for_slippery": (
        "as 000 Fig. 10: K and q_d rise most for tape, less for wood, hardly for sandpaper "
        "(mean dK < 1 Nm/rad).",
        "the increments of K and q_d are not ordered by the surfaces' friction.",
    ),
    "fig10_normal_force_tape_wood_sandpaper": (
        "as 000 §II and Fig. 10: the lower the friction, the higher the grip.",
        "the grip is not ordered tape > wood > sandpaper.",
    ),
    "fig10_safety_margin_in_human_range": (
        "every surface's tip margin lies in the human 16-42 %.",
        "not as the humans of 000 §II: only sandpaper's tip margin is in 16-42 %. On tape "
        "and wood the proportional reflex (000 eq 11 as written) needs S_w > 0 to sustain "
        "its increments, so it settles with the sensed tips at about their slip limit "
        "(margins near 0), and the tips creep there (docs/model.md, Grasp creep); on "
        "sandpaper the reflex hardly acts and I_FF alone leaves the margin shown.",
    ),
    "fig9_impedance_holds_tied_blocks": (
        "as 000 Fig. 9: Impedance keeps the tied blocks through the growing load and the push.",
        "Impedance lost the tied blocks.",
    ),
    "fig9_baseline_loses_tied_blocks": (
        "as 000: without the reflex the tied blocks are lost.",
        "not as 000: at this I_FF the baseline keeps the tied blocks too (with less grip, "
        "see the table). No I_FF separates them on this plant: one-off runs at 0.47 and "
        "0.48 A lose the blocks in both modes, and Impedance hardly acts there (mean dK "
        "~0.03 Nm/rad): the top block slides on palm and finger contacts the two sensed tips "
        "do not see, so S_w stays near 0 while it slips (docs/slip_reflex.md).",
    ),
    "fig9_impedance_raises_k_with_the_load": (
        "as 000 Fig. 9: K and q_d rise as the blocks leave the table and at the push.",
        "K hardly moves with the load.",
    ),
    "fig7_current_oscillates_clean_loop": (
        "as 000 Fig. 7: the Current reflex's grip force oscillates on the plant's loop.",
        "not as 000 Fig. 7 at the default c_F (0.2 A/N): the plant's current loop is clean "
        "(its 0.01 A sensor noise is only on the reading), so the Current reflex's "
        "grip-force residual stays at the baseline's, which is the jerk of the strings going "
        "taut (a higher c_F: below).",
    ),
    "fig7_current_oscillates_with_sensor_noise": (
        "in-loop current-sensor noise of the sigma reported makes the grip force oscillate.",
        "no noise level of the sweep makes the grip force oscillate: the noise reaches the "
        "drive current (its residual grows with sigma behind the 200 Hz loop) but the "
        "tendon, the soft fingers and the contacts filter it out of the grip force; instead "
        "some noisy lifts lose the blocks (column 'held'), the grasp failure 000 warns of.",
    ),
    "fig7_current_oscillates_at_higher_gain": (
        "as 000 Fig. 7, with a higher gain: at the c_F reported (within the declared "
        "0-10 A/N) the Current reflex's grip force and current oscillate during the lift "
        "(rows current_cf). It is the stick-slip limit cycle of the proportional law: a slip "
        "raises the current by c_F S_w, the grip stops the slip, S_w drops to 0, so does the "
        "increment, and the block slips again. The cycle runs at the hand's mechanics (the "
        "rows' dominant frequency, a few Hz), not at the loop's delays (1 ms control period, "
        "200 Hz current loop: a few degrees at 10 Hz). On the side grasp the tips' creep adds "
        "a standing S_w that grows ~2.4 N per A of grip, so above c_F ~0.4 A/N the law also "
        "feeds itself: the grip runs far above the default's (docs/slip_reflex.md).",
        "no c_F of the sweep makes the grip force oscillate.",
    ),
}

#: The pinch's readings where they differ from the side grasp's (the default ``--grasp
#: pinch``, its gain set ``GAIN_SETS["pinch"]``, docs/slip_reflex.md "Gains on the pinch").
PINCH_READING: dict[str, tuple[str, str]] = {
    "fig8_pose_and_impedance_stop_slip": (
        "as 000 Fig. 8: no slip event, the block moves < 5 mm in the palm.",
        "not through the push: in lift and hold the block stays within 5 mm of where it "
        "was in the palm with no slip event (the next claim), but the 1 N push (000's Fig. 9 "
        "disturbance, not in its Fig. 8) makes a few short bursts. It is not a swing (the "
        "pinch line passes within 5 mm of the centre of mass: < 0.1 mm of the motion is "
        "rotation about the pinch). In the lift the block moves with the thumb tip, whose "
        "distal joint yields ~4 mm under the load and the fingers' squeeze, and slips ~1 mm "
        "against either sensed tip; at the push S_w takes the reflex's closure to its cap "
        "(dq_max 0.2 rad), the fingers curl with the thumb at its arc's end and the middle "
        "tip sweeps 8-10 mm along the block's face. A smaller cap or gain loses the block at "
        "the push or lets it slide 2 cm, a larger cap (0.3 rad) runs the current to its "
        'limit and sweeps the tips 3 cm (docs/slip_reflex.md "What the remaining slip is").',
    ),
    "fig8_no_slip_at_the_sensed_tips_in_lift_and_hold": (
        "and where 000 measures slip (at the sensed tips' contacts): the object slips < 5 mm "
        "against each sensed tip in lift and hold, with no slip event there.",
        "not quite: in lift and hold the block slips at most ~1 mm against either sensed "
        "tip, but under Pose once faster than 2 cm/s for 10 ms at the middle tip (see the "
        "table; Impedance has no such event).",
    ),
    "fig8_impedance_lower_peak_force": (
        "as 000 Fig. 8 (footnote 8): Impedance reaches the hold with a lower peak grip, with "
        "both modes below the current limit: K is capped at Pose's (k_max = K_pose, "
        "footnote 8's preset) and the push is bounded (dq_max, q_0 fixed while acting).",
        "not as 000: Impedance peaked above Pose.",
    ),
    "fig8_impedance_lower_mean_force": (
        "as 000 Fig. 8: and a lower mean grip.",
        "not as 000: Impedance held with more mean grip than Pose.",
    ),
    "fig10_baseline_loses_tape_and_wood": (
        "as 000: without the reflex the tape and wood blocks are lost at the sandpaper's "
        "I_FF. With the pinch the sensed tips carry the grip, so the lift threshold is set "
        "by friction (it was set by the hand closing against its own ligaments in the side "
        "grasp, where palm and finger contacts carried it).",
        "not as 000: the baseline keeps the wood block at the sandpaper's I_FF.",
    ),
    "fig10_reflex_only_for_slippery": (
        "as 000 Fig. 10: K and q_d rise most for tape, less for wood, hardly for sandpaper "
        "(mean dK < 1 Nm/rad).",
        "not as 000: K and q_d rise alike on the three blocks (see the table): the reflex "
        "reads the same slip on every surface. Under Impedance the middle tip, the worst tip "
        "in 65-85 % of the ticks, sits at its friction limit on all three blocks (hold use "
        "(|F_t|/mu_T + |tau|/mu_R)/F_n 1.06-1.08) and slides along the face, so S_w is about "
        '0.27 F_n whatever mu is (docs/slip_reflex.md "Where S_w comes from", slip15j): the '
        "synergy's closure drags the three fingertips up the block's face at their friction "
        "limit (their pull 0.94 / 1.47 / 2.25 N on tape / wood / sandpaper against "
        "mu sum F_n 1.03 / 1.63 / 2.50 N) while the thumb carries the rest of the weight or "
        'pushes the block down ("A pinch that presses into the face", slip15k), so the tips\' '
        "shear is the grasp's internal force, not the load. It is not the caps (dq_d at its cap "
        "in 6-10 % of the ticks), the push, the torsional friction, the index's margin, the "
        "arming or the law (16 controller variants), nor the pose (79 pinch poses, roll and "
        "pitch included) or a wooden base under the blocks (the sandpaper block's swing at "
        "lift-off is a roll of the same closure).",
    ),
    "fig10_normal_force_tape_wood_sandpaper": (
        "as 000 §II and Fig. 10: the lower the friction, the higher the grip.",
        "not as 000: sandpaper's hold grip is the lowest, but tape's and wood's are alike "
        "(see the table): the reflex acts alike on both (the claim above: the fingertips' "
        "internal shear, not the load, sets S_w).",
    ),
    "fig10_safety_margin_in_human_range": (
        "as 000 §II: every surface's tip margin lies in the human 16-42 %.",
        "not as the humans of 000 §II: only tape's tips lie in the range (the reflex holds "
        "them not far above the slippage index's own margin m = 0.2), wood's and "
        "sandpaper's well inside their cones (see the table). The 18-20 % on all three "
        "before the bounded law were the runaway's: the squeeze kept every tip at the "
        "index's margin.",
    ),
    "fig9_baseline_loses_tied_blocks": (
        "as 000: without the reflex the tied blocks are lost. On the pinch Fig. 9 runs at the "
        "Fig. 10 I_FF (0.45 A; the baseline keeps them at 0.5 A, the Fig. 7 lifts').",
        "not as 000: at this I_FF the baseline keeps the tied blocks too.",
    ),
    "fig7_current_oscillates_clean_loop": (
        "as 000 Fig. 7: the Current reflex's grip force oscillates on the plant's loop at "
        "the pinch's c_F (0.4 A/N, the smallest of the sweep that stops the tape block's "
        "lift-off slip): the stick-slip limit cycle of the proportional law (below).",
        "not as 000 Fig. 7 at the default c_F: the Current reflex's grip-force residual "
        "stays at the baseline's, which is the jerk of the strings going taut.",
    ),
    "fig7_current_oscillates_with_sensor_noise": (
        "in-loop current-sensor noise of the sigma reported makes the grip force oscillate.",
        "in-loop noise adds no oscillation of its own: the residual with noise stays near "
        "(quick run: below) the clean loop's limit cycle, because the tendon, the soft "
        "fingers and the contacts filter the noise out of the grip force.",
    ),
    "fig7_current_oscillates_at_higher_gain": (
        "as 000 Fig. 7, with a higher gain: at the c_F reported (within the declared "
        "0-10 A/N) the Current reflex's grip force and current oscillate during the lift "
        "(rows current_cf). It is the stick-slip limit cycle of the proportional law: a slip "
        "raises the current by c_F S_w, the grip stops the slip, S_w drops to 0, so does the "
        "increment, and the block slips again. The cycle runs at the hand's mechanical "
        "bandwidth (~10 Hz); the loop's delays (1 ms control period, 200 Hz current loop: "
        "3-4 deg each at 10 Hz) are not what sets it (docs/slip_reflex.md).",
        "no c_F of the sweep makes the grip force oscillate.",
    ),
}


def _fmt(v: Any, nd: int = 2) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return str(v)


def _pads(t: dict[str, Any]) -> str:
    """'thumb / middle; thumb / middle (events)' of a trial summary's slip against the
    sensed tips [mm] (lift and hold; lift to after the push)."""

    def mm(d: dict[str, float | None]) -> str:
        return " / ".join("–" if v is None else f"{1e3 * v:.1f}" for v in d.values())

    return (
        f"{mm(t['pad_slip_lift_hold_max_m'])} ({t['pad_slip_lift_hold_events']}); "
        f"{mm(t['pad_slip_max_m'])} ({t['pad_slip_events']})"
    )


def _plot_runs(ax: Any, runs: dict[str, TrialResult], keys: tuple[str, ...], lift0: bool) -> None:
    """Columns of `ax` (rows: grip, S_w, height) for the labelled trials."""
    for label, r in runs.items():
        a = r.trace
        t = a["t"] - (r.phase_start("lift") if lift0 else 0.0)
        for row, k in zip(ax, keys, strict=True):
            row.plot(t, a[k], lw=0.9, label=label)


def _grasp_text(s: dict[str, Any]) -> str:
    """The README's sentence on the trials' grasp (``set_up.grasp``)."""
    g = s["set_up"]["grasp"]
    if g["grasp"] == "pinch":
        return (
            "The SoftHand's pinch from above (sim/hands/softhand.py `PINCH`: the thumb tip "
            "against the index, middle and ring tips; the default; the pinch's gain set "
            + ", ".join(f"{k} {v:g}" for k, v in s["set_up"]["gains"].items())
            + ")"
        )
    return (
        f"The SoftHand's side grasp with the palm {100 * g['dy_m']:+.0f} cm along y, the thumb "
        "tip on the object, palm and fingers wrapped round it"
    )


def write_report(res: SlipReflexesResult, out_dir: Path) -> list[Path]:
    """``fig8_modes.png``, ``fig10_surfaces.png``, ``fig7_tied_blocks.png`` and README.md."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    T = res.trials
    s = res.summary
    paths: list[Path] = []
    # Fig. 8: modes on the tape block
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    rows = ("grip", "s_w", "rel_disp", "height")
    _plot_runs(ax, {m: T[f"fig8/{m}"] for m in MODES}, rows, True)
    for a, lab in zip(
        ax,
        ("grip force [N]", "S_w [N]", "object in palm: displacement [m]", "object height [m]"),
        strict=True,
    ):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    ax[-1].set_xlabel("time since lift-off [s] (lift 2 s, hold 1 s, push 1 N 0.3 s, hold, place)")
    fig.suptitle(f"000 Fig. 8: block_tape, I_FF {I_FF_FIG8} A")
    fig.tight_layout()
    paths.append(out_dir / "fig8_modes.png")
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)
    # Fig. 10: Impedance on three surfaces
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    runs = {sf: surface_trial(T, sf, "impedance") for sf in SURFACES}
    _plot_runs(ax, runs, ("s_w", "delta_q", "stiffness", "grip"), True)
    for a, lab in zip(
        ax, ("S_w [N]", "Δq_d [rad]", "K [paper Nm/rad]", "grip force [N]"), strict=True
    ):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    ax[-1].set_xlabel("time since lift-off [s]")
    fig.suptitle(f"000 Fig. 10: Impedance reflex, I_FF {I_FF_SURFACES} A")
    fig.tight_layout()
    paths.append(out_dir / "fig10_surfaces.png")
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)
    # Fig. 7: tied blocks
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    tied = {k.removeprefix("tied/"): r for k, r in T.items() if k.startswith("tied/")}
    _plot_runs(ax, tied, ("grip", "current", "height"), True)
    labels = ("grip force [N]", "drive current [A]", "top block height [m]")
    for a, lab in zip(ax, labels, strict=True):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7, title="mode/σ [A] or current_cf/c_F [A/N]")
    ax[-1].set_xlabel("time since lift-off [s]")
    fig.suptitle(f"000 Fig. 7: tied blocks, Current reflex, I_FF {I_FF_TIED} A")
    fig.tight_layout()
    paths.append(out_dir / "fig7_tied_blocks.png")
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)
    # README
    f8 = s["fig8"]
    grasp = s["set_up"]["grasp"]["grasp"]
    reading = {**READING, **PINCH_READING} if grasp == "pinch" else READING
    L = [
        f"# {NAME}: 000 slip-prevention reflexes (Figs. 7-10) on the plant\n",
        "Generated by `teleimpedance experiment slip-reflexes` "
        "(`server/experiments/slip_reflexes.py`, trials `server/experiments/slip_trial.py`); "
        "figures `fig8_modes.png`, `fig10_surfaces.png`, `fig7_tied_blocks.png`. "
        f"{_grasp_text(s)} (`--grasp {grasp}`; the two sensed tips carry "
        f"{100 * s['tip_share']['median']:.0f} % of the grip, median over the trials' "
        f"holds), lift {100 * s['set_up']['lift_m']:.0f} cm, hold 1 s, push "
        f"{PUSH[0]:g} N down for {PUSH[1]:g} s, hold 1 s, place; the grasp's gain set "
        "(docs/slip_reflex.md). Grip = total normal force of the hand on the object; tip F_n = "
        "the two sensed tips. One seed (0).\n",
        f"## Fig. 8: modes on block_tape, I_FF {I_FF_FIG8} A\n",
        "| mode | held in air | slip events (lift and hold) | max displacement in palm "
        "(lift and hold) [mm] | slip against thumb / middle tip, lift and hold; through the "
        "push [mm] (events) | grip mean / peak [N] | tip F_n mean / peak [N] | peak S_w [N] "
        "| peak current [A] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for m in MODES:
        t = f8[m]
        L.append(
            f"| {m} | {_fmt(t['held_in_air'])} | {t['slip_events']} "
            f"({t['slip_events_lift_hold']}) | {1e3 * t['rel_disp_max_m']:.1f} "
            f"({1e3 * t['rel_disp_lift_hold_max_m']:.1f}) | {_pads(t)} | "
            f"{_fmt(t['grip_mean_n'], 1)} / "
            f"{_fmt(t['grip_peak_n'], 1)} | {_fmt(t['tip_fn_mean_n'])} / "
            f"{_fmt(t['tip_fn_peak_n'])} | {_fmt(t['s_w_peak_n'])} | "
            f"{_fmt(t['current_cmd_peak_a'])} |"
        )
    L += [
        "",
        f"## Fig. 10: three surfaces, I_FF {I_FF_SURFACES} A (baseline at "
        f"{I_FF_SURFACES - I_FF_STEP:.2f} A on sandpaper: held "
        f"{_fmt(s['trials']['ifloor/sandpaper']['held_in_air'])})\n",
        "| surface | baseline held | Impedance held | mean ΔK [Nm/rad] | mean Δq_d [rad] | "
        "grip in hold [N] | tip F_n mean [N] | safety margin (tips) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for sf in SURFACES:
        i, b = s["surfaces"]["impedance"][sf], s["surfaces"]["baseline"][sf]
        m = i["safety_margin"]
        L.append(
            f"| {sf} | {_fmt(b['held_in_air'])} | {_fmt(i['held_in_air'])} | "
            f"{_fmt(i['delta_k_mean'])} | {_fmt(i['delta_q_mean_rad'], 3)} | "
            f"{_fmt(i['grip_mean_hold_n'], 1)} | {_fmt(i['tip_fn_mean_n'])} | "
            f"{'–' if m is None else f'{100 * m:.0f} %'} |"
        )
    L += [
        "",
        f"Human safety margin (000 §II): {100 * HUMAN_MARGIN[0]:.0f}–"
        f"{100 * HUMAN_MARGIN[1]:.0f} %.\n",
        f"## Fig. 9: tied blocks, I_FF {s['set_up']['i_ff_fig9_a']} A, lift, hold, push "
        f"{PUSH[0]:g} N\n",
        "| mode | held in air | slip events | max displacement in palm [mm] | grip mean / peak "
        "[N] | mean ΔK [Nm/rad] | mean Δq_d [rad] | peak S_w [N] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for m in ("baseline", "impedance"):
        t = s["fig9"][m]
        L.append(
            f"| {m} | {_fmt(t['held_in_air'])} | {t['slip_events']} | "
            f"{1e3 * t['rel_disp_max_m']:.1f} | {_fmt(t['grip_mean_n'], 1)} / "
            f"{_fmt(t['grip_peak_n'], 1)} | {_fmt(t['delta_k_mean'])} | "
            f"{_fmt(t['delta_q_mean_rad'], 3)} | {_fmt(t['s_w_peak_n'])} |"
        )
    L += [
        "",
        f"## Fig. 7: tied blocks, I_FF {I_FF_TIED} A, grip-force oscillation during lift-off\n",
        "| trial (mode/σ [A], or current_cf/c_F [A/N]) | held | grip mean [N] | residual RMS "
        "[N] | p-p [N] | dominant [Hz] | ratio to baseline | drive-current residual RMS [A] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, o in s["oscillation"].items():
        name = k.removeprefix("tied/")
        r = s["oscillation_ratio"].get(k)
        L.append(
            f"| {name} | {_fmt(s['trials'][k]['held_in_air'])} | {_fmt(o.get('grip_mean'), 1)} | "
            f"{_fmt(o.get('grip_rms'), 3)} | {_fmt(o.get('grip_p2p'))} | "
            f"{_fmt(o.get('grip_freq_hz'), 1)} | {_fmt(r)} | {_fmt(o.get('current_rms'), 3)} |"
        )
    L += ["", "## Against 000\n"]
    c = s["claims"]
    for key, (ok_text, bad_text) in reading.items():
        L.append(f"- `{key}`: " + (ok_text if c[key] else bad_text))
    L += ["", claims_line(s["claims"])]
    p = out_dir / "README.md"
    p.write_text("\n".join(L))
    paths.append(p)
    return paths
