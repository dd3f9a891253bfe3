"""001 §5.3 texture drag on the real plant (sim/experiments/texture.py), shortened run.

Known failure (docs/experiments/texture/README.md): the slide segment does not hold a steady
5 N sliding contact on the index tip. On sandpaper the compliant index sticks and lags (texture
at ~45 Hz instead of ~116 Hz, force 4-13 N); on the smooth bar it chatters at < 1 N while the
other digits carry the load on the table. The paper-level assertions are therefore strict
xfail: it starts passing (and then fails the suite as XPASS) once the contact is fixed; the
ratio checks are non-strict xfails because they pass or fail with the unsteady contact.
"""

from __future__ import annotations

import pytest

from sim.experiments.texture import TextureConfig, run_trial

SHORT = TextureConfig(distance=0.03, settle=0.5)


@pytest.fixture(scope="module")
def trials():
    return {s: run_trial(s, SHORT) for s in ("sandpaper", "smooth")}


def test_chain_outputs_are_physical_on_the_plant(trials):
    for r in trials.values():
        assert r.voltage.size > 500
        assert abs(r.voltage).max() <= 1.8
        assert r.bar_travel < 0.005  # the bar stays put on the table


def test_index_tip_touches_sandpaper(trials):
    assert trials["sandpaper"].mean_force > 2.0


@pytest.mark.xfail(strict=True, reason="no steady 5 N sliding contact (see module doc)")
def test_steady_5n_contact(trials):
    for r in trials.values():
        assert 4.0 < r.min_force and r.max_force < 6.0


RATIO_XFAIL = pytest.mark.xfail(
    strict=False,
    reason="ratio depends on the unsteady contact: passes on this 3 cm run (index force high), "
    "fails on the 6 cm run of docs/experiments/texture (ratio 1.1)",
)


@RATIO_XFAIL
def test_band_limited_accel_ratio_at_least_2(trials):
    assert trials["sandpaper"].band_rms_accel / trials["smooth"].band_rms_accel >= 2.0


@RATIO_XFAIL
def test_output_rms_ratio_like_001(trials):
    s, m = trials["sandpaper"].rms_voltage, trials["smooth"].rms_voltage
    assert s > m and 1.6 <= s / m <= 3.2
