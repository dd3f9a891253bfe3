"""The grasp-phases controller's cheaper tick gives the same bits as before (issue 17).

The tick's internals were rewritten for cost (kit17i: plain floats instead of numpy on the
(5, 4) barometers and the 3 motors, the piece-wise-linear tables' last segment reused, no
TactileFrame built from ``frame.extra``). The reference is the outputs of the former code
(commit 4c68b09), recorded on the deterministic frame sequence of :func:`_frames`: every phase
(idle, reach & close with a contact, a stall and a closed end, load-lift-hold with fingers
leaving and regaining contact, zero shear, the PD clamp and both ends of the f_p / f_f tables,
about-to-place, table contact, unload, retreat, open, a second start and an ``open`` intent)
and barometers with -0.0 and ties, as the KIT sensors produce them. Per block of ticks, one
digest of the commands' bytes (duty and currents) and of the telemetry's ``repr`` (exact for
floats, -0.0 included); the events at the end. ``band_energy_max`` is compared apart, with a
relative 1e-12: it is a BLAS product (``band_energy``, unchanged), whose last bits may depend
on the CPU's kernel.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest

from controllers.grasp_phases import GraspPhasesController, _finger_maxima, _interp, _Table
from controllers.grasp_phases_params import GraspPhasesParams
from controllers.interfaces import ControlFrame, Intent

#: Ticks per digest block.
BLOCK = 200


def _q(x: np.ndarray) -> np.ndarray:
    """On the 12-bit encoder grid [rad]."""
    step = 2.0 * np.pi / 4096
    return np.round(x / step) * step


def _frames(seed: int = 0) -> list[ControlFrame]:
    """A scripted grasp, 1 ms ticks (3000), with KIT-like noise and quantisation."""
    rng = np.random.default_rng(seed)
    n = 3000
    frames: list[ControlFrame] = []
    q = np.array([0.3, 0.3, 3.5])
    g = np.array([0.0, 1000.0, 50.0])
    window = np.tile(g, (5, 32, 1))
    current = np.zeros(3)
    intent: Intent | None = None
    for i in range(n):
        t = i * 1e-3
        base = np.zeros((5, 4))
        hall = np.zeros((5, 3))
        prox = np.ones(5)
        vib = 0.0
        if i == 50:
            intent = Intent("close", None, t)
        if 50 <= i < 250:  # reach & close
            prox = np.clip(1.0 - (i - 50) / 150.0 + np.zeros(5), 0.0, 1.0)
            q = q + np.array([0.002, 0.002 if i < 150 else 0.0, 0.002])
            if i >= 130:
                base[0, 3] = 30.0  # the thumb touches
        elif 250 <= i < 1800:  # load-lift-hold
            k = i - 250
            ramp = min(k / 200.0, 1.0)
            base[:, 2] = [40.0, 60.0, 150.0, 70.0, 35.0]
            base[:, 3] = [100.0, 220.0, 50.0, 130.0, 140.0]
            base *= ramp
            if 600 <= k < 700:
                base[2:, 2:] = 0.0  # the mechanism's fingers let go of the object
            if 900 <= k < 960:
                base[1, 2:] = 2000.0  # an index spike: the PD clamps
            hall[:, 2] = [0.4, 0.8, 0.7, 0.6, 0.5]
            shear = 0.3 if k < 400 else (2.5 if k < 800 else 0.0)
            hall[:, 0] = shear
            q = _q(np.array([2.1, 1.8, 2.0]) + (0.8 if 1000 <= k < 1100 else 0.0))
            if 1200 <= k < 1250:
                q = np.array([-0.5, 9.0, 0.0])  # beyond both ends of f_p
            prox = np.full(5, 0.2)
            if i == 1700:
                intent = Intent("release", None, t)
            if i >= 1760:
                vib = 300.0  # the object touches the table
        elif 1800 <= i < 2400:  # unload: the pressure falls, finger by finger
            k = i - 1800
            fall = np.array([1.0, 0.6, 0.8, 0.8, 0.8]) * k
            base[:, 3] = np.maximum(np.array([100.0, 220.0, 50.0, 130.0, 140.0]) - fall, 0.0)
            vib = 300.0
            q = _q(np.array([2.1, 1.8, 2.0]) - 0.002 * k)
        elif 2400 <= i < 2700:  # retreat and open
            q = np.maximum(q - 0.008, np.array([0.05, 0.02, 0.0]))
        elif i == 2700:
            intent = Intent("close", None, t)  # a second start
        elif i == 2850:
            intent = Intent("open", None, t)
        if 2700 <= i:
            q = q + 0.001
        baro = np.clip(np.round((base + 0.3 * rng.standard_normal((5, 4))) / 0.1) * 0.1, 0, 4e3)
        baro[4, 0:2] = [-0.0, 0.0] if i % 3 else [0.0, -0.0]  # ties of signed zeros
        hall = np.round((hall + 0.03 * rng.standard_normal((5, 3))) / 0.01) * 0.01
        if 1100 <= i < 1110:
            hall[:, :2] = 0.0  # no shear at all
        new = g + 15.0 * rng.standard_normal((5, 3, 3))
        if vib:
            new[:3, :, 0] += vib * np.array([1.0, 0.0, -1.0]) * (1 if i % 2 else -1)
        window = np.concatenate((window[:, 3:], np.round(new)), axis=1)
        extra = {
            "barometer": baro,
            "hall": hall,
            "proximity": np.round(prox * 4096.0) / 4096.0,
            "accel_window": window,
            "joint_angle": np.zeros(15),
        }
        if i < 20:
            extra = {}  # a host without the KIT sensors: idle
        frames.append(ControlFrame(t, 1e-3, q.copy(), current, intent=intent, extra=extra))
    return frames


def _run(params: GraspPhasesParams) -> tuple[list[str], list[float], list[tuple[float, str]]]:
    """Digest per block, band_energy_max per tick, events."""
    ctl = GraspPhasesController(
        params,
        angle_range=np.array([[0.0, 4.0]] * 3),
        stall_current=np.array([1.2, 1.3, 1.4]),
    )
    digests, energy = [], []
    h = hashlib.blake2b(digest_size=16)
    for i, frame in enumerate(_frames()):
        cmd = ctl.tick(frame)
        tel = dict(ctl.telemetry())
        energy.append(float(tel.pop("band_energy_max")))  # type: ignore[arg-type]
        assert cmd.duty is not None
        h.update(cmd.duty.tobytes() + cmd.motor_current.tobytes() + repr(tel).encode())
        if (i + 1) % BLOCK == 0:
            digests.append(h.hexdigest())
            h = hashlib.blake2b(digest_size=16)
    return digests, energy, ctl.events


def _record() -> None:
    """Print the reference (run on the former code to record it)."""
    for name, params in CASES.items():
        d, e, ev = _run(params)
        print(name, d, [(i, v) for i, v in enumerate(e) if v], ev)


CASES = {
    "table_i": GraspPhasesParams(),
    "ramped_open_stiff_pd": GraspPhasesParams(open_ramp=0.2, kd_n=5.0, c_cl=30.0, mu=0.2),
}

#: Recorded on the former code (commit 4c68b09) with :func:`_record`.
EVENTS = [
    (0.049, "reach_close"),
    (0.13, "motor0:contact"),
    (0.209, "motor1:stalled"),
    (0.225, "motor2:stalled"),
    (0.225, "load"),
    (1.76, "unload"),
    (2.132, "retreat"),
    (2.5, "open"),
    (2.699, "reach_close"),
    (2.849, "retreat"),
]
DIGESTS = {
    "table_i": [
        "08e6066438d00e51e6cfccdf5cd8803f",
        "964d25254d30d3f355edc9b171ef72fd",
        "6e5af8f7526c0441c6e42afc9cdf19b3",
        "640d28ce273eafe0808d857492143f45",
        "aeb07b4a9eb538c4c0fb13f3dff61706",
        "eeacdcd5756fcd858be5180a9080896d",
        "2df12207d18741383c86b38e7ef99187",
        "b317db7f8f5f5ebf9c039f2c5f8473e2",
        "9818aa9a9662c9c3e0159e8b7d920629",
        "fc1e245f908665d7b9fff03c4c67c895",
        "5b9fb7bfb0b93921f303142f0323d202",
        "fbdb4be6eacc0564b30764bd8968440f",
        "ed9b5e1b90608266ed44f70979370822",
        "f3c7479cb6372f04a61cfedc06d5530c",
        "54c610a49884180f8d9836288a423ec5",
    ],
    "ramped_open_stiff_pd": [
        "08e6066438d00e51e6cfccdf5cd8803f",
        "01ae0d52f02976c727939c6f94798dd5",
        "24e14c00cf826aa0eb67a270b930dfbc",
        "2e234811c65459b4cea61408801609c8",
        "7ed5a42a50cf2a518fa03e1b8c7a2c63",
        "3fbbfd2071046420cba6bfafc1efeaf8",
        "288f9bb8751a51b29324fad22ff748ca",
        "75135d8f9a19d4d56ff8a35cf54f970a",
        "5c104459ffc6b495c3753a442e738b81",
        "9dc45eab3d2b72ac0c3ff0a567a2bc78",
        "537ca09cceb2122d89a8760efc8d7009",
        "1068282649bb8fd5a0e5fde215c3c481",
        "ed9b5e1b90608266ed44f70979370822",
        "f3c7479cb6372f04a61cfedc06d5530c",
        "fe95d1ae320b5d23d6af3d1d7564702b",
    ],
}
#: band_energy_max: its sum over the run [LSB^2], the first and last tick it changes value.
ENERGY_SUM, ENERGY_CHANGES = 74092661.9304043, (1700, 1760)


@pytest.mark.parametrize("case", sorted(CASES))
def test_tick_gives_the_former_codes_bits(case: str) -> None:
    digests, energy, events = _run(CASES[case])
    assert events == EVENTS  # every phase, in the former order and at the former ticks
    bad = [i for i, (a, b) in enumerate(zip(digests, DIGESTS[case], strict=True)) if a != b]
    assert not bad, f"outputs differ in ticks {[(i * BLOCK, (i + 1) * BLOCK) for i in bad]}"
    changes = [i for i in range(1, len(energy)) if energy[i] != energy[i - 1]]
    assert (changes[0], changes[-1]) == ENERGY_CHANGES
    assert math.fsum(energy) == pytest.approx(ENERGY_SUM, rel=1e-12)


if __name__ == "__main__":
    _record()


def test_finger_maxima_are_numpys_max_bit_for_bit() -> None:
    """Signed zeros (numpy keeps the last of equal values), NaN and inf on every position,
    against numpy's ``max(axis=1)`` of the rows and of the distal columns."""
    rng = np.random.default_rng(1)
    values = np.array([0.0, -0.0, 0.1, -0.1, 21.0, np.nan, np.inf, -np.inf])
    for _ in range(3000):
        b = values[rng.integers(0, len(values), (5, 4))]
        if rng.random() < 0.5:
            b = np.where(np.isfinite(b), b, 0.0)
        full, dist = _finger_maxima(b)
        assert np.array(full).tobytes() == b.max(axis=1).tobytes(), b
        assert np.array(dist).tobytes() == b[:, 2:].max(axis=1).tobytes(), b
    f32 = np.ones((5, 4), np.float32)
    assert _finger_maxima(f32) == ([1.0] * 5, [1.0] * 5)  # other dtypes: numpy itself


def test_table_with_its_last_segment_is_interp_bit_for_bit() -> None:
    """``_Table.at`` = ``_interp`` on a walk through every segment, the knots and both ends."""
    xs, ys = [0.0, 0.5, 1.2, 2.0, 3.1], [-0.0, 10.0, 14.0, 14.0, 30.0]
    table = _Table((xs, ys))
    rng = np.random.default_rng(2)
    walk = np.cumsum(0.05 * rng.standard_normal(4000)) + 1.5
    for x in [*walk.tolist(), *xs, -1.0, 5.0, 0.0, 0.25, 0.25, 3.1, 2.0]:
        assert math.copysign(1.0, table.at(x)) == math.copysign(1.0, _interp(x, (xs, ys)))
        assert table.at(x) == _interp(x, (xs, ys)), x
