"""Slippage index (000 eq 1-3) against hand-computed values, gates and bad parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.errors import ParameterError
from controllers.slippage import (
    SlippageMonitor,
    SlippageParams,
    TipContact,
    contact_from_force,
    slippage_index,
    worst_slippage,
)

EQ2 = SlippageParams(mu_t=0.5, mu_r=0.004, safety_margin=0.0, contact_force=0.2)


def test_index_is_eq_2_by_hand() -> None:
    # ||Ft|| / mu_T + ||tau|| / mu_R - ||Fn|| = 1 / 0.5 + 0.002 / 0.004 - 4 = -1.5 N
    assert slippage_index(TipContact(4.0, 1.0, 0.002), EQ2) == pytest.approx(-1.5)
    # the torsion enters by magnitude
    assert slippage_index(TipContact(4.0, 1.0, -0.002), EQ2) == pytest.approx(-1.5)
    # 3 / 0.5 + 0 - 4 = +2 N: slipping
    assert slippage_index(TipContact(4.0, 3.0), EQ2) == pytest.approx(2.0)


def test_safety_margin_scales_the_friction_load() -> None:
    p = SlippageParams(mu_t=0.5, mu_r=0.004, safety_margin=0.2)
    # 1.2 (2 + 0.5) - 4 = -1 N
    assert slippage_index(TipContact(4.0, 1.0, 0.002), p) == pytest.approx(-1.0)
    # on the friction cone eq 2 reads 0; with the margin it reads m Fn
    on_cone = TipContact(5.0, 0.5 * 5.0)
    assert slippage_index(on_cone, EQ2) == pytest.approx(0.0, abs=1e-12)
    assert slippage_index(on_cone, p) == pytest.approx(0.2 * 5.0)
    # and it is zero at 1 / (1 + m) of the limit
    assert slippage_index(TipContact(6.0, 0.5 * 6.0 / 1.2), p) == pytest.approx(0.0, abs=1e-12)


def test_elliptic_limit_surface_matches_the_simulators_cone() -> None:
    p = SlippageParams(mu_t=0.5, mu_r=0.004, safety_margin=0.0, limit_surface="elliptic")
    # translational 3/0.5 = 6 N, torsional 0.032/0.004 = 8 N: sqrt(36 + 64) - 10 = 0
    assert slippage_index(TipContact(10.0, 3.0, 0.032), p) == pytest.approx(0.0, abs=1e-12)
    assert slippage_index(TipContact(10.0, 3.0, 0.032), EQ2) == pytest.approx(4.0)  # linear
    # with one load alone the two surfaces agree
    assert slippage_index(TipContact(4.0, 3.0), p) == slippage_index(TipContact(4.0, 3.0), EQ2)


def test_worst_case_is_eq_3() -> None:
    assert worst_slippage((-1.0, 2.0)) == 2.0
    assert worst_slippage((-1.0, -3.0)) == 0.0
    assert worst_slippage({"thumb": 0.5, "middle": 0.7}) == 0.7
    assert worst_slippage(()) == 0.0


def test_no_contact_reads_no_slip() -> None:
    # 0.1 N normal with 1 N of "tangential" noise: below the contact gate, S = 0
    assert slippage_index(TipContact(0.1, 1.0), EQ2) == 0.0
    ungated = SlippageParams(mu_t=0.5, mu_r=0.004, safety_margin=0.0, contact_force=0.0)
    assert slippage_index(TipContact(0.1, 1.0), ungated) == pytest.approx(1.9)


def test_monitor_per_finger_and_worst_case() -> None:
    m = SlippageMonitor(EQ2)
    s_w = m.update({"thumb": TipContact(4.0, 1.0, 0.002), "middle": TipContact(4.0, 3.0)})
    assert m.indices == pytest.approx({"thumb": -1.5, "middle": 2.0})
    assert s_w == pytest.approx(2.0) and m.s_w == s_w
    assert m.in_contact
    # a missing finger and a non-finite reading count as not touching
    s_w = m.update({"thumb": TipContact(math.nan, 1.0)})
    assert s_w == 0.0 and m.indices == {"thumb": 0.0, "middle": 0.0}
    assert not m.in_contact
    # both firm: S_w = 0
    assert m.update({"thumb": TipContact(4.0, 0.1), "middle": TipContact(5.0, 0.2)}) == 0.0


def test_contact_from_force_uses_the_pad_normal() -> None:
    c = contact_from_force(np.array([0.3, -0.4, -2.0]))  # object pushes into the pad (-z)
    assert (c.fn, c.ft, c.tau) == pytest.approx((2.0, 0.5, 0.0))
    assert contact_from_force(np.array([0.0, 0.0, 1.0])).fn == 0.0  # pulling: no contact


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("mu_t", 0.0, "mu_t must be finite and in [0.01, 5.0]"),
        ("mu_r", -1.0, "mu_r must be finite and in [1e-05, 0.1] m"),
        ("safety_margin", math.nan, "safety_margin must be finite and in [0.0, 2.0]"),
        ("contact_force", 100.0, "contact_force must be finite and in [0.0, 50.0] N"),
        ("limit_surface", "round", "limit_surface must be one of ('linear', 'elliptic')"),
    ],
)
def test_bad_params_name_the_field_and_range(field: str, value: float, message: str) -> None:
    pattern = (
        message.replace("[", r"\[").replace("]", r"\]").replace("(", r"\(").replace(")", r"\)")
    )
    with pytest.raises(ParameterError, match=pattern):
        SlippageMonitor(SlippageParams(**{field: value}))
    m = SlippageMonitor()
    with pytest.raises(ParameterError):
        m.set_params(SlippageParams(**{field: value}))
    assert m.params == SlippageParams()  # unchanged
