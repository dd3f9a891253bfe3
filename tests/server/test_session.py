"""The unpaced session core in-process (simulation-time watchdog): determinism, watchdog
edges and ramp, disturbances and their undo, scenario rebuild, divergence reset, limits."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from controllers.emg import SyntheticEmg
from controllers.synergy import stiffness_command
from server.emg_input import WatchdogConfig
from server.session import Session
from wire.commands import CommandError, parse_command


def cmd(name: str, **payload):
    return parse_command(name, payload)


def ticks(s: Session, n: int) -> None:
    for _ in range(n):
        s.tick()


def kinds(s: Session) -> list[str]:
    return [e["type"] for e in s.pop_events()]


def test_same_seed_same_commands_same_run() -> None:
    runs = []
    for _ in range(2):
        s = Session("mug", seed=3)
        s.apply(cmd("emg", fds=0.6, edc=0.3, source="synthetic"))
        ticks(s, 200)
        s.apply(cmd("arm", segment="lift", params={"height": 0.05}))
        ticks(s, 200)
        runs.append(s.snapshot())
    assert runs[0] == runs[1]
    assert runs[0]["t"] == pytest.approx(0.4)


def test_watchdog_trips_after_timeout_and_reaches_k_min_within_ramp() -> None:
    wd = WatchdogConfig(timeout=0.1, ramp=0.05)
    s = Session("mug", watchdog=wd)
    k_rate = s.controller.params.k_rate
    for _ in range(300):  # a 1 kHz external stream
        s.apply(cmd("emg", fds=0.9, edc=0.9))
        s.tick()
    assert s.snapshot()["controller"]["stiffness"] > 40
    s.pop_events()
    ticks(s, 98)  # < 100 ms without samples: not yet stale
    assert not s.snapshot()["emg"]["stale"]
    ticks(s, 4)
    snap = s.snapshot()
    assert snap["emg"]["stale"] and snap["emg"]["fds"] == 0.0
    assert "emg_stale" in kinds(s)
    ticks(s, 50)  # the ramp
    snap = s.snapshot()
    assert snap["controller"]["stiffness"] == pytest.approx(s.controller.params.synergy.k_min)
    assert "emg_safe" in kinds(s)
    s.apply(cmd("emg", fds=0.5, edc=0.5))
    s.tick()
    assert not s.snapshot()["emg"]["stale"]
    assert "emg_fresh" in kinds(s)
    assert s.controller.params.k_rate == k_rate  # the watchdog's ramp rate is undone


MODE_K = {"stiff": 40.0, "compliant": 10.0}


@pytest.mark.parametrize("action", ["min_stiffness", "hold", "open"])
@pytest.mark.parametrize("mode", ["stiff", "compliant", "teleimpedance"])
def test_watchdog_safe_action_in_every_mode(mode: str, action: str) -> None:
    """Stale EMG in any mode: K ramps to k_min within the watchdog ramp (``emg_safe`` with
    it), ``hold`` keeps the angle at entry, ``open`` drives the reference to q_open and the
    hand opens; fresh EMG ramps K back at the controller's k_rate to the mode's K."""
    wd = WatchdogConfig(timeout=0.1, ramp=0.05, action=action)
    s = Session("mug", watchdog=wd)
    p = s.controller.params
    k_min, dt = p.synergy.k_min, s.control_dt
    s.apply(cmd("controller", mode=mode))
    for _ in range(400):  # a 1 kHz stream that closes the hand part-way
        s.apply(cmd("emg", fds=0.7, edc=0.4))
        s.tick()
    k_mode = MODE_K.get(mode, stiffness_command(0.7, 0.4, p.synergy))
    assert s.snapshot()["controller"]["stiffness"] == pytest.approx(k_mode)
    s.pop_events()
    n = 0
    while not s.events and n < 200:  # until the watchdog trips; the held angle is the last read
        q_entry = s.snapshot()["controller"]["telemetry"]["motor_q"]
        s.tick()
        n += 1
    assert n == pytest.approx(wd.timeout / dt, abs=1)
    assert [e["type"] for e in s.pop_events()] == ["emg_stale"]
    ticks(s, round(wd.ramp / dt) + 2)  # + the tick that sees the reference stopped
    c = s.snapshot()["controller"]
    assert c["stiffness"] == pytest.approx(k_min, abs=1e-9)
    safe = [e for e in s.pop_events() if e["type"] == "emg_safe"]
    assert len(safe) == 1 and safe[0]["stiffness"] == k_min
    # reached within timeout + ramp of the last sample (+ the detection ticks), sim clock
    assert safe[0]["since_last_sample_s"] <= wd.timeout + wd.ramp + 3 * dt
    assert c["mode"] == {"min_stiffness": "teleimpedance"}.get(action, action)
    assert c["requested_mode"] == mode
    refs, qs = [], []
    for _ in range(300):
        s.tick()
        tel = s.snapshot()["controller"]["telemetry"]
        refs.append(tel["motor_ref"])
        qs.append(tel["motor_q"])
        assert s.snapshot()["controller"]["stiffness"] == pytest.approx(k_min, abs=1e-9)
    if action == "hold":
        assert np.ptp(refs) == 0.0 and refs[0] == pytest.approx(q_entry, abs=1e-6)
        assert abs(qs[-1] - q_entry) < 0.1  # K = 5 holds the angle against the hand's spring
    elif action == "open":
        assert refs[0] == p.q_open and refs[-1] == p.q_open
        assert qs[-1] < p.q_open + 0.05 < q_entry - 2.0  # the hand opened
    # recovery: fresh samples, K back to the mode's at the (restored) k_rate
    ks = []
    for _ in range(200):
        s.apply(cmd("emg", fds=0.7, edc=0.4))
        s.tick()
        ks.append(s.snapshot()["controller"]["stiffness"])
    assert "emg_fresh" in kinds(s)
    assert s.snapshot()["controller"]["mode"] == mode
    assert s.controller.params.k_rate == p.k_rate
    assert np.max(np.diff([k_min, *ks])) <= p.k_rate * dt + 1e-9  # bumpless
    assert ks[-1] == pytest.approx(k_mode)


def test_reset_while_safe_restores_the_controllers_rates() -> None:
    """A reset during a stale episode must not leave the watchdog's fast ramp (k_rate 900 /s,
    safe_time = ramp) in the controller: K would then jump at 900 /s ever after."""
    s = Session("mug", watchdog=WatchdogConfig(timeout=0.1, ramp=0.05))
    p0 = s.controller.params
    s.apply(cmd("emg", fds=0.9, edc=0.9))
    ticks(s, 150)
    assert s.snapshot()["emg"]["stale"] and s.controller.params.k_rate > p0.k_rate
    s.apply(cmd("reset"))
    assert (s.controller.params.k_rate, s.controller.params.safe_time) == (
        p0.k_rate,
        p0.safe_time,
    )


def test_synthetic_slider_takes_control_back() -> None:
    s = Session("mug")
    s.apply(cmd("emg", fds=0.4, edc=0.1))
    ticks(s, 200)
    assert s.snapshot()["emg"]["stale"]
    s.apply(cmd("emg", fds=0.0, edc=0.0, source="synthetic"))
    s.tick()
    snap = s.snapshot()
    assert snap["emg"]["source"] == "synthetic" and not snap["emg"]["stale"]


def test_mass_and_friction_are_undone_by_reset() -> None:
    s = Session("mug")
    ticks(s, 50)
    m = s.plant.model
    b = m.body("object").id
    mass0, sub0, mu0 = m.body_mass[b], m.body_subtreemass[b], m.geom_friction[:, 0].copy()
    q0 = s.plant.data.qpos.copy()
    s.apply(cmd("disturbance", kind="mass", add=0.5))
    assert m.body_mass[b] == pytest.approx(mass0 + 0.5)
    assert m.body_subtreemass[b] == pytest.approx(sub0 + 0.5)  # mj_setConst ran
    np.testing.assert_array_equal(s.plant.data.qpos, q0)  # state kept across mj_setConst
    s.apply(cmd("disturbance", kind="friction", mu=1.5))
    assert np.all(m.geom_friction[s.disturbances.geoms, 0] == 1.5)
    s.apply(cmd("reset"))
    assert m.body_mass[b] == pytest.approx(mass0)
    assert m.body_subtreemass[b] == pytest.approx(sub0)
    np.testing.assert_array_equal(m.geom_friction[:, 0], mu0)


def test_force_pushes_the_object_for_its_duration() -> None:
    s = Session("mug")
    ticks(s, 100)
    z0 = s.snapshot()["object"]["height"]
    s.apply(cmd("disturbance", kind="force", magnitude=8.0, direction=[0, 0, 1], duration=0.1))
    ticks(s, 100)
    assert s.snapshot()["object"]["height"] > z0 + 0.002  # 8 N > mug weight 3.4 N
    ticks(s, 5)
    assert s.snapshot()["disturbances"]["force"] is None
    assert not s.plant.data.xfrc_applied.any()


def test_scenario_rebuilds_the_plant() -> None:
    s = Session("mug")
    old = s.plant
    s.apply(cmd("scenario", object="egg", protocol="lift_and_hold"))
    assert s.plant is not old and s.snapshot()["object"]["name"] == "egg"
    assert {"scenario_loading", "scenario_loaded", "protocol"} <= set(kinds(s))
    ticks(s, 10)
    assert s.snapshot()["arm"] == {"segment": "approach", "protocol": "lift_and_hold"}
    s.apply(cmd("scenario", object="none"))
    assert s.snapshot()["object"]["name"] is None
    with pytest.raises(CommandError, match="no object"):
        s.apply(cmd("arm", segment="approach"))
    with pytest.raises(CommandError, match="no object"):
        s.apply(cmd("disturbance", kind="mass", add=0.1))


def test_absurd_force_diverges_and_resets() -> None:
    s = Session("mug")
    ticks(s, 20)
    s.apply(cmd("disturbance", kind="force", magnitude=1.0e4, duration=1.0))
    for _ in range(400):
        s.tick()
        if s.resets:
            break
    assert s.resets == 1
    events = s.pop_events()
    assert any(e["type"] == "diverged" for e in events)
    assert any(e["type"] == "reset" and e["reason"] == "physics diverged" for e in events)
    ticks(s, 20)
    assert np.all(np.isfinite(s.plant.data.qpos)) and s.plant.time < 0.05


def test_commands_never_drive_the_motor_past_its_limit() -> None:
    """Close hard on the mug in mode stiff: the command saturates at the current limit."""
    s = Session("mug")
    limit = float(s.plant.motor.current_limit)
    s.apply(cmd("arm", segment="approach", params={"duration": 0.8}))
    ticks(s, 900)
    s.apply(cmd("controller", mode="stiff", params={"k_stiff": 50.0}))
    seen = []
    for _ in range(700):
        s.apply(cmd("emg", fds=1.0, edc=0.0))
        s.tick()
        seen.append(s.snapshot()["motor"]["current_cmd"][0])
    assert max(abs(x) for x in seen) <= limit + 1e-12
    assert max(abs(x) for x in seen) > 0.9 * limit, "the test must push against the limit"


@pytest.mark.parametrize("seed", [0, 1])
def test_slider_value_is_the_processed_activation(seed: int) -> None:
    """The synthetic source is calibrated at start-up: slider 0.8 gives a processed activation
    of 0.8 +- 0.02 (mean over 4 s; the 3 Hz envelope ripples by ~0.05 around it, and drift
    removal takes off the 0.01 noise floor) and the eq 5 stiffness of it (K = 40.5 at
    FDS = EDC = 0.8; slope ~22 per unit FDS + EDC, so +-1)."""
    s = Session("mug", seed=seed)
    ticks(s, 1000)
    s.apply(cmd("emg", fds=0.8, edc=0.8, source="synthetic"))
    ticks(s, 1000)  # the envelope settles (~0.3 s)
    act, ks = [], []
    for _ in range(4000):
        s.tick()
        act.append((s.emg.last.fds, s.emg.last.edc))
        ks.append(s.controller.stiffness)
    mean = np.mean(act, axis=0)
    assert mean == pytest.approx([0.8, 0.8], abs=0.02)
    syn = s.controller.params.synergy
    assert np.mean(ks) == pytest.approx(stiffness_command(0.8, 0.8, syn), abs=1.0)
    assert np.mean(ks) == pytest.approx(stiffness_command(*mean, syn), abs=0.5)


def test_external_raw_stream_calibrates_on_command_only() -> None:
    """A raw external stream is not calibrated at start-up (1 mV = activation 1 until the
    operator's 5 s co-contraction): the same synthetic signal at 0.8 reads ~0.61 (0.76 mV of
    envelope per unit); after ``calibrate_emg`` on it, its level is the new maximum (~1)."""
    s = Session("mug")
    src = SyntheticEmg(fs=2000.0, seed=5)
    src.set_activation(0.8, 0.8)

    def stream(blocks: int) -> list[float]:
        """10 ms raw blocks (a 100 Hz client), one per 10 ticks; processed fds per tick."""
        out = []
        for _ in range(blocks):
            raw = src.generate(20)
            s.apply(cmd("emg", fs=2000, fds=raw[0].tolist(), edc=raw[1].tolist()))
            for _ in range(10):
                s.tick()
                out.append(s.emg.last.fds)
        return out

    before = float(np.mean(stream(150)[500:]))
    assert before == pytest.approx(0.8 * 0.762, abs=0.05)
    s.apply(cmd("controller", calibrate_emg=True))
    assert "emg_calibration" in kinds(s)
    stream(510)  # 5 s of the same level: it becomes the maximum
    after = float(np.mean(stream(100)))
    assert after == pytest.approx(1.0, abs=0.12) and after > before + 0.25


def test_emg_calibration_rescales_the_synthetic_activation() -> None:
    s = Session("mug")
    s.apply(cmd("emg", fds=0.5, edc=0.5, source="synthetic"))
    ticks(s, 800)
    before = s.snapshot()["emg"]["fds"]
    s.apply(cmd("controller", calibrate_emg=True))
    assert "emg_calibration" in kinds(s)
    ticks(s, 5200)  # 5 s of co-contraction at 0.5: that becomes the new maximum
    after = s.snapshot()["emg"]["fds"]
    assert after > before + 0.2 and after == pytest.approx(1.0, abs=0.25)


def test_tau_int_true_comes_from_the_ground_truth() -> None:
    s = Session("mug")
    ticks(s, 10)
    v = s.snapshot()["observer"]["tau_int_true"]
    assert v == pytest.approx(float(s.plant.truth().interaction_torque[0]), abs=1e-6)


def test_haptic_gains_change_the_chain_and_show_in_the_state() -> None:
    s = Session("mug")
    h = s.snapshot()["haptics"]
    assert h["mode"] == "full" and h["gains"]["vibro_gain"] == pytest.approx(2.0)
    s.apply(cmd("controller", haptics="half", haptic_gains={"vibro_gain": 3.5, "cuff_gain": 2.0}))
    assert "haptic_gains" in kinds(s)
    ticks(s, 5)
    h = s.snapshot()["haptics"]
    assert h["mode"] == "half"
    assert h["gains"] == {"vibro_gain": 3.5, "vibro_amplification": 3.0, "cuff_gain": 2.0}
    assert s.haptics.params.vibro.gain == 3.5 and s.haptics.params.cuff.a_cuff == 2.0
    # the session's chain acts on them: 1 Nm held for 2 s -> a_cuff k_t / (k_t + K_el) N
    chain = s.haptics
    chain.reset()
    chain.update(0.0, 0.0, np.zeros((4, chain.n_substeps)))
    for _ in range(2000):
        chain.update(1.0, 0.0, np.zeros((4, chain.n_substeps)))
    ratio = chain.params.cuff.steady_state_ratio
    assert chain.outputs().cuff_force == pytest.approx(2.0 * ratio, rel=0.005)
    with pytest.raises(CommandError, match=r"vibro_gain"):
        cmd("controller", haptic_gains={"vibro_gain": 4.5})
    with pytest.raises(CommandError, match=r"haptic_gains"):
        cmd("controller", haptic_gains={"volume": 1.0})


def test_state_carries_per_fingertip_forces() -> None:
    s = Session("mug")
    ticks(s, 3)
    tips = s.snapshot()["object"]["tip_forces"]
    assert set(tips) == {"thumb", "index", "middle", "ring", "little"}
    truth = s.plant.truth().tip_normal_force
    assert all(tips[k] == pytest.approx(truth[k], abs=1e-6) for k in tips)


def test_mass_change_keeps_mujoco_consistent() -> None:
    s = Session("mug")
    s.apply(cmd("disturbance", kind="mass", add=1.0))
    ticks(s, 200)
    d = s.plant.data
    assert np.all(np.isfinite(d.qacc))
    assert d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0
