"""One instrumented 004 §IV trial: what happened, per arm segment, to the object and the
controller (``python -m server.experiments.grasp_phases_probe OBJECT [CONTROLLER]``).

Prints, at the start and end of each arm segment and at the load phase's first 0.6 s: the
phase, PWM [%], f_Bar and target [mbar] per motor, per finger the Hall shear |(x, y)| and
normal [N] and the largest barometer [mbar], the total grip force [N] and the object's
height [m]; then the trial's verdicts. Used to find each failure's cause (docs/kit_hand.md,
"Why objects drop and get damaged").
"""

from __future__ import annotations

import sys

import numpy as np

from controllers.grasp_phases import PHASES
from server.experiments.grasp_phases import Trial, run_trial
from sim import kit_sensors


def _row(tr: dict, k: int) -> str:
    f = lambda v: " ".join(f"{x:5.0f}" for x in v)  # noqa: E731
    g = lambda v: " ".join(f"{x:4.1f}" for x in v)  # noqa: E731
    return (
        f"{tr['t'][k]:6.2f} {tr['seg'][k]:8s} {PHASES[int(tr['phase'][k])]:11s} "
        f"pwm {f(tr['pwm'][k])} | fbar {f(tr['f_bar'][k])} | tgt {f(tr['target'][k])} | "
        f"s {g(tr['hall_s'][k])} | n {g(tr['hall_n'][k])} | grip {tr['grip'][k]:5.1f} "
        f"h {tr['height'][k]:.3f}"
    )


def report(t: Trial) -> str:
    tr = t.trace
    lines = []
    seg = tr["seg"]
    phase = tr["phase"]
    marks = {0, len(seg) - 1}
    for k in range(1, len(seg)):
        if seg[k] != seg[k - 1]:
            marks |= {k - 1, k}
        if phase[k] != phase[k - 1]:
            marks.add(k)
    i_load = PHASES.index("load")
    t_load = next((tt for tt, ph in zip(tr["t"], phase, strict=True) if ph == i_load), None)
    if t_load is not None:
        for k, tt in enumerate(tr["t"]):
            if t_load <= tt <= t_load + 0.6 and k % 10 == 0:
                marks.add(k)
    k_peak = int(np.argmax(tr["grip"]))
    marks.add(k_peak)
    for k in sorted(marks):
        lines.append(_row(tr, k) + ("  <- peak grip" if k == k_peak else ""))
    d = t.as_dict()
    d.pop("phases")
    lines.append(str(d))
    return "\n".join(lines)


def _option(args: list[str], name: str) -> str | None:
    """Pop ``name VALUE`` from `args`; the value or None."""
    if name not in args:
        return None
    i = args.index(name)
    value = args[i + 1]
    del args[i : i + 2]
    return value


if __name__ == "__main__":
    args = sys.argv[1:]
    hall = _option(args, "--hall")  # the Hall model to probe (sim.kit_sensors.HALL_FRAMES)
    if hall is not None:
        kit_sensors.HALL_FRAME = hall
    dump = _option(args, "--dump")  # also write the whole trace as JSON to this path
    obj = args[0]
    ctrl = args[1] if len(args) > 1 else "grasp_phases"
    trial = run_trial(obj, ctrl, trace=True)
    print(report(trial))
    if dump is not None:
        import json

        with open(dump, "w", encoding="utf-8") as fh:
            json.dump(trial.trace, fh)
