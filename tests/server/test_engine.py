"""The real-time engine as a subprocess on a real Zenoh loopback bus: EMG injection and the
eq 5 stiffness, raw blocks, info and liveliness, bad input, the watchdog, disturbances,
scenarios, divergence recovery and a loose real-time check."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from server_helpers import (
    ROOT,
    START_TIMEOUT,
    EngineProc,
    assert_rt,
    start_engine,
    stop_engine,
    wait_event,
)

from controllers.emg import SyntheticEmg
from controllers.synergy import SynergyParams, stiffness_command
from server.pacing import RT_SPIN_S, SPIN_S
from server.scheduling import CPU_DMA_LATENCY
from wire.protocol import SCHEMA, decode

K_MIN = SynergyParams().k_min


def stream(engine: EngineProc, fds: float, edc: float, seconds: float, hz: float = 500.0) -> None:
    """Inject external activations at `hz` for `seconds`."""
    period = 1.0 / hz
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        engine.client.put("emg", {"fds": fds, "edc": edc, "stamp": time.perf_counter()})
        time.sleep(period)


def test_info_and_liveliness(engine: EngineProc) -> None:
    info = engine.client.info()
    assert info is not None
    assert info["schema"] == SCHEMA and info["instance"] == engine.instance
    assert info["keys"]["state"] == f"teleimpedance/{engine.instance}/state"
    assert info["keys"]["cmd/emg"].endswith("/cmd/emg")
    assert info["model"]["timestep"] == 0.0005 and info["model"]["control_period"] == 0.001
    assert info["model"]["xml"].startswith("<mujoco")
    assert engine.client.engine_alive


def test_state_has_the_documented_fields(engine: EngineProc) -> None:
    s = engine.client.wait_state(lambda s: "rtf" in s.get("timing", {}), timeout=5)
    assert s is not None
    for path in [
        "schema", "t", "seq", "controller.mode", "controller.stiffness", "controller.synergy_ref",
        "emg.fds", "emg.edc", "emg.source", "emg.stale", "motor.q", "motor.current",
        "observer.tau_int", "observer.tau_int_true", "haptics.cuff.force", "haptics.cuff.pressure",
        "haptics.vibro.volts", "object.name", "object.lifted", "object.dropped", "object.damaged",
        "timing.rtf", "timing.tick_cost_p99_ms", "timing.lateness_p99_ms", "timing.overruns",
    ]:  # fmt: skip
        node = s
        for part in path.split("."):
            assert part in node, f"state lacks {path}"
            node = node[part]
    assert len(s["haptics"]["vibro"]["volts"]) == 4
    assert s["schema"] == SCHEMA


def test_haptics_streams_and_rates(engine: EngineProc) -> None:
    c = engine.client
    first = {k: c.latest(k) for k in ("state", "haptics/cuff", "haptics/vibro")}
    time.sleep(1.0)
    last = {k: c.latest(k) for k in first}
    rates = {}
    for k in first:
        assert first[k] is not None and last[k] is not None, k
        rates[k] = (last[k][1]["seq"] - first[k][1]["seq"]) / (last[k][1]["t"] - first[k][1]["t"])
    # per sim second: state 100 Hz, cuff 250 Hz, vibro blocks 100 Hz
    assert rates["state"] == pytest.approx(100, rel=0.05)
    assert rates["haptics/cuff"] == pytest.approx(250, rel=0.05)
    vib = last["haptics/vibro"][1]
    assert vib["fs"] == 2000.0
    assert np.asarray(vib["volts"]).shape == (4, 20)  # every 2 kHz sample, 10 ms blocks
    assert np.all(np.abs(vib["volts"]) <= 1.8)
    cuff = last["haptics/cuff"][1]
    assert set(cuff) >= {"force", "pressure", "current", "t", "seq"}


@pytest.mark.parametrize(("fds", "edc"), [(0.8, 0.6), (0.3, 0.1)])
def test_injected_activations_drive_eq5_stiffness(
    fresh: EngineProc, fds: float, edc: float
) -> None:
    stream(fresh, fds, edc, 0.4)
    # the timing statistics are refreshed in stages (server/engine_loop.py), so the first
    # states after the stream starts may carry timing from before its first sample: keep
    # streaming (bounded) until a state's timing has counted the samples' latency
    t_end = time.monotonic() + 10.0
    s = fresh.client.state()
    while (s is None or "emg_latency_n" not in s["timing"]) and time.monotonic() < t_end:
        stream(fresh, fds, edc, 0.1)
        s = fresh.client.state()
    assert s is not None
    assert s["emg"]["source"] == "external" and not s["emg"]["stale"]
    assert s["emg"]["fds"] == pytest.approx(fds) and s["emg"]["edc"] == pytest.approx(edc)
    assert s["controller"]["mode"] == "teleimpedance"
    expected = stiffness_command(fds, edc, SynergyParams())
    assert s["controller"]["stiffness"] == pytest.approx(expected, abs=0.5)
    timing = s["timing"]
    assert timing["emg_latency_n"] > 0 and timing["emg_latency_p50_ms"] < 50


def test_raw_blocks_are_processed(fresh: EngineProc) -> None:
    src = SyntheticEmg(fs=2000.0, seed=3)
    src.set_activation(0.7, 0.1)
    t_settle, t_end = time.monotonic() + 1.5, time.monotonic() + 4.0
    s = None
    while time.monotonic() < t_end:  # 1.5 s of stream, then until a state shows it fresh
        raw = src.generate(20)
        fresh.client.put("emg", {"fs": 2000, "fds": raw[0].tolist(), "edc": raw[1].tolist()})
        time.sleep(0.01)
        s = fresh.client.state()
        if time.monotonic() > t_settle and s is not None and not s["emg"]["stale"]:
            break  # (a loaded host may stall this sender past the 50 ms watchdog once)
    assert s is not None
    assert s["emg"]["source"] == "external" and not s["emg"]["stale"]
    assert s["emg"]["fds"] > 0.3 > s["emg"]["edc"]
    expected = stiffness_command(s["emg"]["fds"], s["emg"]["edc"], SynergyParams())
    assert s["controller"]["stiffness"] == pytest.approx(expected, abs=3.0)


def test_watchdog_goes_safe_within_200ms_and_resumes(fresh: EngineProc) -> None:
    stream(fresh, 0.9, 0.9, 0.3)
    s = fresh.client.state()
    assert s["controller"]["stiffness"] > 40
    t_stop = time.monotonic()
    safe = fresh.client.wait_state(
        lambda s: s["emg"]["stale"] and s["controller"]["stiffness"] <= K_MIN + 0.5, timeout=2.0
    )
    elapsed = time.monotonic() - t_stop
    assert safe is not None, "no safe state after the stream stopped"
    # measured in the engine from the newest sample's arrival to k_min (watchdog 100 ms +
    # the controller's bumpless ramp <= 90 ms)
    ev = wait_event(fresh.client, lambda e: e["type"] == "emg_safe")
    assert ev is not None
    assert_rt(ev["since_last_sample_s"] < 0.2, f"safe after {ev['since_last_sample_s']} s")
    # seen by this client: + bus latency, the 10 ms state period and polling
    assert_rt(elapsed < 0.3, f"safe state seen after {elapsed * 1e3:.0f} ms")
    assert wait_event(fresh.client, lambda e: e["type"] == "emg_stale") is not None
    stream(fresh, 0.5, 0.5, 0.2)
    s = fresh.client.state()
    assert not s["emg"]["stale"] and s["emg"]["fds"] == pytest.approx(0.5)


def _alive_and_ticking(engine: EngineProc) -> None:
    s0 = engine.client.state()
    time.sleep(0.2)
    s1 = engine.client.state()
    assert engine.proc.poll() is None
    assert s1 is not None and s1["seq"] > s0["seq"]


def test_bad_commands_are_rejected_and_engine_survives(fresh: EngineProc) -> None:
    c = fresh.client
    bad = [
        ("emg", b'{"fds": 3, "edc": 0}', "fds"),
        ("emg", b"\xff\xfe garbage", ""),
        ("controller", b'{"mode": "warp"}', "mode"),
        ("disturbance", b'{"kind": "force", "magnitude": NaN}', "magnitude"),
        ("arm", b'{"segment": "lift", "params": {"height": 5}}', "params"),
        ("scenario", b'{"object": 42}', "object"),
        ("reset", b'{"x": 1}', "x"),
    ]
    for command, payload, _ in bad:
        c.put(command, payload)
    for command, _, field in bad:
        ev = wait_event(
            c, lambda e, cm=command, f=field: e["type"] == "rejected" and e["command"] == cm
            and e["field"] == f,
        )  # fmt: skip
        assert ev is not None, f"no rejected event for {command}.{field}"
        assert ev["key"].endswith(f"/cmd/{command}") and ev["reason"]
    _alive_and_ticking(fresh)


def test_arm_config_error_at_runtime_is_rejected(engine: EngineProc) -> None:
    c = engine.client
    c.put("scenario", {"object": "none", "id": "s-none"})
    assert wait_event(c, lambda e: e.get("id") == "s-none", timeout=10) is not None
    c.put("arm", {"segment": "approach", "id": "a-none"})
    ev = wait_event(c, lambda e: e.get("id") == "a-none")
    assert ev is not None and ev["type"] == "rejected" and "no object" in ev["reason"]
    c.put("scenario", {"object": "mug", "id": "s-mug"})
    assert wait_event(c, lambda e: e.get("id") == "s-mug", timeout=10) is not None
    s = c.wait_state(lambda s: s["object"]["name"] == "mug")
    assert s is not None
    _alive_and_ticking(engine)


def _rtf_over(engine: EngineProc, seconds: float) -> float:
    c = engine.client
    s0, w0 = c.state(), time.monotonic()
    time.sleep(seconds)
    s1, w1 = c.state(), time.monotonic()
    return (s1["t"] - s0["t"]) / (w1 - w0)


def test_flood_of_malformed_commands_keeps_real_time(fresh: EngineProc) -> None:
    c = fresh.client
    baseline = _rtf_over(fresh, 1.0)
    s0, w0 = c.state(), time.monotonic()
    for i in range(3000):
        c.put("emg" if i % 2 else "disturbance", b'{"kind": 1, "fds": "x"}')
    time.sleep(1.0)
    s1, w1 = c.state(), time.monotonic()
    _alive_and_ticking(fresh)
    assert s1["timing"]["rejected"] > s0["timing"]["rejected"] + 100
    # the drain is bounded per tick: the flood does not stop the clock
    rtf = (s1["t"] - s0["t"]) / (w1 - w0)
    assert_rt(rtf > baseline - 0.15, f"RTF {rtf:.2f} during the flood, {baseline:.2f} before")
    ev = wait_event(c, lambda e: e["type"] == "rejected" and e["command"] == "disturbance")
    assert ev is not None and ev["field"] == "kind"


def test_disturbances_change_the_object(fresh: EngineProc) -> None:
    c = fresh.client
    c.put("disturbance", {"kind": "mass", "add": 0.2, "id": "m1"})
    c.put("disturbance", {"kind": "friction", "mu": 1.2, "id": "f1"})
    c.put("disturbance", {"kind": "force", "magnitude": 2.0, "duration": 1.0, "id": "p1"})
    c.put("disturbance", {"kind": "emg_noise", "std": 0.05, "duration": 0.5, "id": "n1"})
    for ident in ("m1", "f1", "p1", "n1"):
        ev = wait_event(c, lambda e, i=ident: e.get("id") == i)
        assert ev is not None and ev["type"] == "accepted", ev
    s = c.wait_state(lambda s: s["disturbances"]["force"] is not None)
    assert s["disturbances"]["added_mass"] == pytest.approx(0.2)
    assert s["disturbances"]["friction"] == pytest.approx(1.2)
    assert np.linalg.norm(s["disturbances"]["force"]) == pytest.approx(2.0)
    c.put("reset", {"id": "r1"})
    assert wait_event(c, lambda e: e.get("id") == "r1") is not None
    s = c.wait_state(lambda s: s["disturbances"]["added_mass"] == 0.0)
    assert s is not None and s["disturbances"]["friction"] is None


def test_absurd_impulse_diverges_resets_and_engine_lives(fresh: EngineProc) -> None:
    c = fresh.client
    resets = c.state()["resets"]
    c.put("disturbance", {"kind": "force", "magnitude": 10000.0, "duration": 0.5})
    ev = wait_event(c, lambda e: e["type"] == "diverged", timeout=3)
    assert ev is not None
    ev = wait_event(c, lambda e: e["type"] == "reset" and e["reason"] == "physics diverged")
    assert ev is not None
    s = c.wait_state(lambda s: s["resets"] > resets and s["disturbances"]["force"] is None)
    assert s is not None
    _alive_and_ticking(fresh)


def test_dropout_trips_the_watchdog(fresh: EngineProc) -> None:
    c = fresh.client
    stream(fresh, 0.6, 0.2, 0.2)
    assert c.state()["emg"]["source"] == "external"
    c.put("disturbance", {"kind": "emg_dropout", "duration": 2.0, "id": "drop"})
    assert wait_event(c, lambda e: e.get("id") == "drop") is not None
    stream(fresh, 0.6, 0.2, 0.4)
    s = c.state()
    assert s["emg"]["stale"], "samples during a dropout must not count as fresh"


def test_no_state_loss_and_the_reported_real_time_factor_is_true(fresh: EngineProc) -> None:
    """No state or cuff message lost on loopback (every sequence number arrives, in order),
    and the engine's own ``timing.rtf`` and overrun count tell the truth about how fast it
    ran: its RTF agrees with the one measured from outside over 5 s, and an engine below
    real time counts the late ticks. Whether the engine *reaches* real time is a
    performance target, measured by ``make bench`` (bench/engine.py, docs/benchmarks.md):
    the CI host has run this engine at RTF 0.64 (tick 1.3 ms against a 1 ms period)."""
    c = fresh.client
    got: dict[str, list[int]] = {"state": [], "cuff": []}

    def collect(name: str):
        return lambda sample: got[name].append(decode(sample.payload.to_bytes())["seq"])

    subs = [
        c.session.declare_subscriber(c.keys.state, collect("state")),
        c.session.declare_subscriber(c.keys.cuff, collect("cuff")),
    ]
    try:
        time.sleep(0.3)
        w0, s0 = time.monotonic(), c.state()
        time.sleep(5.0)
        w1, s1 = time.monotonic(), c.state()
    finally:
        for sub in subs:
            sub.undeclare()
    rtf = (s1["t"] - s0["t"]) / (w1 - w0)
    timing = s1["timing"]
    print(f"RTF {rtf:.3f}, engine timing {timing}")
    for name, seqs in got.items():
        assert len(seqs) > 100, name
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs))), f"{name}: gap or reorder"
    # timing.rtf is over the last 2000 ticks (2 s at RTF 1), the outside one over 5 s
    assert timing["rtf"] == pytest.approx(rtf, abs=0.15), (timing["rtf"], rtf)
    if rtf < 0.95:  # below real time: no tick loses time without starting a period late
        assert timing["overruns"] > s0["timing"]["overruns"], (timing, s0["timing"])


def _allowed_cpus(pid: int, tid: int) -> set[int]:
    """CPUs thread `tid` of process `pid` may run on (/proc/<pid>/task/<tid>/status)."""
    status = Path(f"/proc/{pid}/task/{tid}/status").read_text()
    spec = next(ln.split(":", 1)[1].strip() for ln in status.splitlines() if
                ln.startswith("Cpus_allowed_list"))  # fmt: skip
    cpus: set[int] = set()
    for part in spec.split(","):
        lo, _, hi = part.partition("-")
        cpus.update(range(int(lo), int(hi or lo) + 1))
    return cpus


@pytest.mark.skipif(
    not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2,
    reason="CPU pinning needs Linux and at least 2 CPUs",
)
def test_cpu_pins_the_loop_thread_and_keeps_the_others_off_it(tmp_path: Path) -> None:
    last = max(os.sched_getaffinity(0))
    e = start_engine(tmp_path, "--cpu", "-1", record=False)
    try:
        pid = e.proc.pid
        assert _allowed_cpus(pid, pid) == {last}  # the main thread runs the loop
        others = [int(t) for t in os.listdir(f"/proc/{pid}/task") if int(t) != pid]
        assert others, "Zenoh runs threads of its own"
        for tid in others:
            assert last not in _allowed_cpus(pid, tid), f"thread {tid} may preempt the loop"
        assert e.client.wait_state(lambda s: s["timing"].get("ticks", 0) > 500) is not None
    finally:
        assert stop_engine(e) == 0


def test_bad_cpu_is_refused_naming_the_option() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "server.engine", "--cpu", "4096", "--duration", "0"],
        cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert out.returncode == 2
    assert "--cpu must be -1 or one of" in out.stderr


def _fifo_permitted() -> bool:
    """Whether this process may switch a thread to SCHED_FIFO (tried on a throwaway one)."""
    if not hasattr(os, "sched_setscheduler"):
        return False
    out = subprocess.run(
        [sys.executable, "-c",
         "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))"],
        capture_output=True, timeout=30,
    )  # fmt: skip
    return out.returncode == 0


def test_rt_priority_runs_the_loop_under_sched_fifo_or_says_why_not(tmp_path: Path) -> None:
    """Permitted: the loop thread (the main one) is SCHED_FIFO at the requested priority, the
    other threads are not, and the short RT spin is in use. Not permitted: a warning, and the
    engine runs with normal scheduling."""
    permitted = _fifo_permitted()
    # the engine's own spin policy (not the tests' --spin-us 0): what is under test here
    e = start_engine(
        tmp_path, "--rt-priority", "5", record=False, stderr=subprocess.PIPE, default_spin=True
    )
    try:
        st = e.client.wait_state(lambda s: "scheduling" in s["timing"], timeout=START_TIMEOUT)
        assert st is not None, "engine did not publish its timing"
        sched = st["timing"]["scheduling"]
        if permitted:
            pid = e.proc.pid
            assert os.sched_getscheduler(pid) & ~os.SCHED_RESET_ON_FORK == os.SCHED_FIFO
            assert os.sched_getparam(pid).sched_priority == 5
            others = [int(t) for t in os.listdir(f"/proc/{pid}/task") if int(t) != pid]
            assert all(os.sched_getscheduler(t) != os.SCHED_FIFO for t in others)
            lat = sched.pop("cpu_latency")  # --cpu-latency auto under FIFO (docs/engine.md)
            if os.access(CPU_DMA_LATENCY, os.W_OK):
                assert lat == f"auto: 0 us held ({CPU_DMA_LATENCY})"
            else:
                assert lat.startswith("auto: not held (")
            assert sched == {"policy": "fifo 5", "requested": "5", "reason": "--rt-priority 5",
                             "cpu": None, "spin_us": RT_SPIN_S * 1e6}  # fmt: skip
        else:
            assert sched["policy"] == "normal" and sched["spin_us"] == SPIN_S * 1e6
            assert sched["cpu_latency"] == "auto: not held (the loop is not SCHED_FIFO)"
        assert e.client.wait_state(lambda s: s["timing"]["ticks"] > 1000) is not None
    finally:
        e.client.close()
        e.proc.send_signal(signal.SIGTERM)
        _, err = e.proc.communicate(timeout=20)
    assert e.proc.returncode == 0
    assert permitted or b"SCHED_FIFO not available" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--rt-priority", "100"], "--rt-priority must be in [0, 99]"),
        (["--spin-us", "5000"], "--spin-us must be in [0, 1000] us"),
    ],
)
def test_bad_scheduling_options_are_refused_naming_them(args: list[str], message: str) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "server.engine", *args, "--duration", "0"],
        cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert out.returncode == 2
    assert message in out.stderr
