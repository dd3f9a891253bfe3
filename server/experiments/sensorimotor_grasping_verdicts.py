"""The verdicts of 003 §V's pick-lift-replace trials and of Fig. 6-7's held cup, from a
trial's measured values: pure functions, no plant (tested on known traces).

003 §V counts a trial a success when the object is grasped, lifted, replaced, neither
dropped nor broken "and without large deformation". Ours:

- **crushed**: the object monitor's low-passed total hand normal force (``sim.object_monitor``)
  exceeded the object's crush force (``ObjectSpec.fragility``) [N]: 003's broken egg, the
  crumpled paper cup.
- **large deformation**: the deepest hand-object contact penetration of the trial (MuJoCo's
  soft contact: the object's surface pressed in) exceeded :data:`DENT_SHARE` of the object's
  smallest width [m]. 003 gives no number; 5 % of the width (3.6 mm on the 72 mm cup, 2.2 mm
  on the 44 mm egg) is a dent one sees, where a paper cup's rim goes oval.
- **dropped**: not above :data:`HELD_HEIGHT` at the end of the hold [m].
- **replaced**: set down on the table: its centre within :data:`REPLACED_Z` [m] of its start
  height, within :data:`REPLACED_XY` [m] of where it stood (003 §V Experiment II: "set down at
  a different location" counts; the place segment lowers the hand where it lifted, so the
  object is off only by what it moved in the hand), and (a standing cup only) upright within
  :data:`REPLACED_TILT` [deg].
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

#: A large deformation: a dent deeper than this share of the object's smallest width [-].
DENT_SHARE = 0.05
#: Held at the end of the hold: the object above this over its start height [m].
HELD_HEIGHT = 0.05
#: Replaced: within this of its start on the table [m] (003 Experiment II: set down anywhere;
#: a hand's width), its height within this [m] and, a standing object, upright within this
#: [deg] (the last two 004's experiment's, grasp_phases.py).
REPLACED_XY, REPLACED_Z, REPLACED_TILT = 0.10, 0.01, 20.0


class PickVerdict(NamedTuple):
    """One pick-lift-replace trial judged (003 §V).

    Attributes:
        lifted: Above HELD_HEIGHT at some time of the hold.
        dropped: Not above HELD_HEIGHT at the end of the hold.
        crushed: Peak total hand normal force over the crush force.
        deformed: Deepest dent over DENT_SHARE of the smallest width.
        replaced: Back where it stood (REPLACED_*).
        success: Lifted, not dropped, not crushed, not deformed, replaced.
        reason: "ok" or the first failure ("not lifted", "dropped", "crushed", "deformed",
            "not replaced").
    """

    lifted: bool
    dropped: bool
    crushed: bool
    deformed: bool
    replaced: bool
    success: bool
    reason: str


def _finite(name: str, v: float, lo: float = 0.0) -> float:
    v = float(v)
    if not (math.isfinite(v) and v >= lo):
        raise ValueError(f"{name}: must be finite and >= {lo}, got {v}")
    return v


def crushed(peak_grip: float, fragility: float) -> bool:
    """Whether the peak low-passed total hand normal force `peak_grip` [N] exceeds the crush
    force `fragility` [N] (``math.inf``: unbreakable)."""
    peak = _finite("peak_grip", peak_grip)
    if not (fragility > 0.0):  # inf passes
        raise ValueError(f"fragility: must be > 0 N (inf: unbreakable), got {fragility}")
    return peak > fragility


def deformed(dent: float, width: float) -> bool:
    """Whether the deepest dent `dent` [m] exceeds DENT_SHARE of the object's smallest width
    `width` [m]."""
    w = _finite("width", width)
    if w <= 0.0:
        raise ValueError(f"width: must be > 0 m, got {w}")
    return _finite("dent", dent) > DENT_SHARE * w


def replaced(start: np.ndarray, end: np.ndarray, tilt_deg: float, standing: bool) -> bool:
    """Whether the object moved from `start` to `end` (3,) [m] is back where it stood; a
    `standing` object (a cup) must also be upright within REPLACED_TILT of `tilt_deg` [deg]."""
    s, e = np.asarray(start, float), np.asarray(end, float)
    if s.shape != (3,) or e.shape != (3,) or not (np.isfinite(s).all() and np.isfinite(e).all()):
        raise ValueError(f"start, end: must be finite (3,) positions [m], got {s}, {e}")
    ok = float(np.linalg.norm(e[:2] - s[:2])) < REPLACED_XY and abs(float(e[2] - s[2])) < REPLACED_Z
    return bool(ok and (not standing or _finite("tilt_deg", tilt_deg) < REPLACED_TILT))


def pick_verdict(
    heights: np.ndarray,
    peak_grip: float,
    fragility: float,
    dent: float,
    width: float,
    start: np.ndarray,
    end: np.ndarray,
    tilt_deg: float,
    standing: bool,
) -> PickVerdict:
    """Judge a trial from the object's height over its start through the hold `heights` (n,)
    [m] (the last: the end of the hold), its peak grip [N], crush force [N], deepest dent [m],
    smallest width [m], start and end positions (3,) [m] and end tilt [deg]."""
    h = np.asarray(heights, float)
    if h.ndim != 1 or h.size == 0 or not np.isfinite(h).all():
        raise ValueError(f"heights: must be a non-empty finite (n,) series [m], got {h.shape}")
    lifted = bool(h.max() > HELD_HEIGHT)
    dropped = bool(h[-1] <= HELD_HEIGHT)
    c = crushed(peak_grip, fragility)
    d = deformed(dent, width)
    r = (not dropped) and replaced(start, end, tilt_deg, standing)
    checks = (
        ("not lifted", not lifted),
        ("dropped", dropped),
        ("crushed", c),
        ("deformed", d),
        ("not replaced", not r),
    )
    reason = next((name for name, failed in checks if failed), "ok")
    return PickVerdict(lifted, dropped, c, d, r, reason == "ok", reason)


def success_rate(successes: list[bool]) -> float:
    """Share of successful trials [%] (0 for none)."""
    return 100.0 * sum(successes) / len(successes) if successes else 0.0


def follows_shear(normal: np.ndarray, shear: np.ndarray, target: float) -> tuple[float, float]:
    """How the grip followed the load (Fig. 6): the correlation of the total normal and shear
    forces `normal`, `shear` (n,) [N] over the pour, and the median ratio shear/normal [-]
    minus the `target` ratio μ_s ζ_p [-] over the samples in contact (normal > 0.05 N);
    (nan, nan) without two contact samples."""
    n, s = np.asarray(normal, float), np.asarray(shear, float)
    if n.shape != s.shape or n.ndim != 1:
        raise ValueError(
            f"normal, shear: must be (n,) series of one length, got {n.shape}, {s.shape}"
        )
    on = n > 0.05
    if on.sum() < 2 or np.std(n[on]) == 0.0 or np.std(s[on]) == 0.0:
        return math.nan, math.nan
    corr = float(np.corrcoef(n[on], s[on])[0, 1])
    return corr, float(np.median(s[on] / n[on]) - target)
