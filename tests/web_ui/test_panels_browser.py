"""The issue-18 panels in real headless Chromium against ``teleimpedance serve`` (supervised
engine + REST + viser; the session's ``served``, tests/web_ui/conftest.py): typed numbers parsed like Python's ``float``
reach the engine, bad text is refused with a message, a gain set over REST shows in a second
browser, the Record tab starts and stops a recording, and a slider held at 0.8 is processed
as 0.8 (drift removal leaves the sliders alone).

Needs the engine's issue-18 fields (``state.controller.params``, ``cmd/record``,
``timing.recording.bytes``; docs/protocol.md)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import httpx
import numpy as np
import pytest
from browser_helpers import PAGE_TIMEOUT_MS, Serve, known_state
from browser_helpers import launch as _launch
from console_helpers import wait_for
from scipy import signal
from test_console_browser import Page

from controllers.emg import EmgProcessingParams, SyntheticEmgParams, bandpass_sos
from wire.bus import BusClient, BusConfig
from wire.protocol import decode

pytestmark = pytest.mark.browser
sync_api = pytest.importorskip("playwright.sync_api")

#: Per-action timeout [ms]: a click took 46 s with the host at load 25 (RTF 0.08).
TIMEOUT_MS = 3 * PAGE_TIMEOUT_MS
OBSERVER = "observer cut-off λ [rad/s]"
K_STIFF = "K stiff [paper Nm/rad]"


def text_input(page: Page, label: str):
    """The text box of the viser control labelled `label` (its whole text: viser splits a
    label into text nodes after ``_-/.``)."""
    return page.page.locator(
        f'xpath=//label[normalize-space(.)="{label}"]'
        '/ancestor::div[contains(@class,"mantine-Flex-root")][1]//input'
    )


def params(serve: Serve) -> dict:
    return serve.state()["controller"].get("params") or {}


@pytest.fixture(scope="module")
def serve(served: Serve) -> Serve:
    """The session's served console (tests/web_ui/conftest.py; its ``--recordings-dir`` is a
    temporary directory) in its known state."""
    known_state(served)
    return served


@pytest.fixture(scope="module")
def page(playwright, serve: Serve) -> Iterator[Page]:
    b = _launch(playwright)
    pg = Page(b, serve.url)
    pg.page.set_default_timeout(TIMEOUT_MS)
    pg.page.get_by_text("engine up").first.wait_for()
    yield pg
    pg.close()
    b.close()


def test_typed_1e1_reaches_the_engine_as_10(page: Page, serve: Serve):
    page.page.get_by_role("tab", name="Controller").click()
    box = text_input(page, OBSERVER)
    box.fill("1e1")
    got = wait_for(lambda: params(serve).get("observer_cutoff") == 10.0, 20.0, every=0.25)
    assert got, f"engine params {params(serve)}"
    assert wait_for(lambda: box.input_value() == "10", 30.0, every=0.25), box.input_value()


def test_typed_2_5e1_is_the_stiffness_of_mode_stiff(page: Page, serve: Serve):
    """The same path into a value the engine's state shows directly: K of mode stiff."""
    page.page.get_by_role("tab", name="Controller").click()
    r = httpx.put(f"{serve.api}/api/controller", json={"mode": "stiff"}, timeout=5.0)
    assert r.status_code == 200, r.text
    k = lambda: serve.state()["controller"]["stiffness"] or 0.0  # noqa: E731
    try:
        text_input(page, K_STIFF).fill("2.5e1")
        ok = wait_for(lambda: abs(k() - 25.0) < 0.5, 30.0, every=0.25)
        assert ok, serve.state()["controller"]
        text_input(page, K_STIFF).fill("4e1")
        assert wait_for(lambda: abs(k() - 40.0) < 0.5, 30.0, every=0.25)
    finally:
        httpx.put(f"{serve.api}/api/controller", json={"mode": "teleimpedance"}, timeout=5.0)


def test_bad_text_refused_naming_field_and_range(page: Page, serve: Serve):
    page.page.get_by_role("tab", name="Controller").click()
    box = text_input(page, OBSERVER)
    before = box.input_value()
    box.fill("abc")
    msg = page.page.get_by_text(f"{OBSERVER}: 'abc' is not a number; allowed [0.1, 5000]")
    msg.first.wait_for()
    assert wait_for(lambda: box.input_value() == before, 10.0, every=0.25), box.input_value()


def test_gain_set_over_rest_appears_in_a_second_browser(playwright, page: Page, serve: Serve):
    second = _launch(playwright)
    other = Page(second, serve.url, scale=0.5)  # reads a control only: less to render
    other.page.set_default_timeout(TIMEOUT_MS)
    try:
        r = httpx.put(f"{serve.api}/api/controller", json={"params": {"k_stiff": 25.0}})
        assert r.status_code == 200, r.text
        other.page.get_by_role("tab", name="Controller").click()
        page.page.get_by_role("tab", name="Controller").click()
        for p in (other, page):
            box = text_input(p, K_STIFF)
            ok = wait_for(lambda b=box: b.input_value() == "25", 40.0, every=0.25)
            assert ok, f"box shows {box.input_value()!r}, engine params {params(serve)}"
        assert not other.errors, other.errors
    finally:
        httpx.put(f"{serve.api}/api/controller", json={"params": {"k_stiff": 40.0}})
        other.close()
        second.close()


def held_mean_sigma(level: float, window: float) -> float:
    """Standard deviation [activation] of the mean, over `window` [s] of simulated time, of
    the synthetic EMG's processed activation held at `level` [0-1] (the model of
    controllers/emg.py; derivation in the docstring of the test below).

    ``sigma = level sqrt(I / window)`` with ``I = int C_|x|(tau) dtau / E|x|^2`` [s], the
    rectified signal's autocovariance (Gaussian x, normalised autocorrelation rho:
    ``C_|x| = (2 s^2 / pi) (sqrt(1 - rho^2) + rho asin(rho) - 1)``) integrated over the lag,
    rho from the power spectrum of the source band-pass (order 4, as SyntheticEmg makes it)
    times the processing band-pass."""
    fs = 2000.0
    src, proc = SyntheticEmgParams(), EmgProcessingParams()
    n = 1 << 16
    _, h_src = signal.sosfreqz(bandpass_sos(fs, src.band, 4), worN=n, whole=True)
    _, h_bp = signal.sosfreqz(bandpass_sos(fs, proc.band, proc.band_order), worN=n, whole=True)
    r = np.fft.ifft(np.abs(h_src * h_bp) ** 2).real
    rho = np.clip(r / r[0], -1.0, 1.0)
    c = (2.0 / math.pi) * (np.sqrt(1.0 - rho**2) + rho * np.arcsin(rho) - 1.0)  # / s^2
    integral = float(c.sum()) / fs / (2.0 / math.pi)  # [s], relative to E|x|^2
    return level * math.sqrt(integral / window)


#: Envelope settling after the slider step before the averaging window [s] (2nd-order 3 Hz
#: Butterworth: within 0.1 % after ~0.5 s).
HOLD_SETTLE_S = 1.0
#: Averaging window of the held slider [s] of simulated time.
HOLD_WINDOW_S = 10.0


def test_slider_held_at_0_8_for_10_s_is_processed_as_0_8(page: Page, serve: Serve):
    """Issue 18 item 1: the synthetic EMG of a held slider is not eaten by drift removal.

    Every published state (``state`` at 100 Hz over Zenoh) of 10 s of simulated time after
    a 1 s settling is averaged, and the mean compared with 0.8 at 5 sigma of its model
    spread. Why the spread of the mean is what it is (controllers/emg.py): the processed
    value is ``y = LP[|x|] / scale`` with x band-limited Gaussian noise (20-450 Hz, RMS
    0.8 scale sqrt(pi/2); the 0.01 mV noise floor adds 6e-5) and LP the 3 Hz envelope
    low-pass of unit DC gain, so E[y] = 0.8. The mean of y over a window T much longer than
    LP's correlation time (~0.1 s) and sampled much faster than it (10 ms) is the mean of
    |x| over T: its variance is ``int C_|x| dtau / T`` whatever the low-pass, with C_|x| the
    rectified noise's autocovariance (:func:`held_mean_sigma`; its integral is 6.3e-4 s
    relative to E|x|^2, ~1/(2 x 430 Hz) for an ideal band). Hence sigma of the mean =
    0.8 sqrt(6.3e-4 / T): 0.0142 for the old 2 s window (the clean-clone failure, mean 0.768,
    was a 2.2 sigma draw), 0.0064 for T = 10 s, a bound of 5 sigma = 0.032. A single sample
    ripples by 0.8 sqrt(6.3e-4 x 2 x 3.33 Hz) = 0.052 (3.33 Hz: the low-pass's noise
    bandwidth). Checked by Monte Carlo on SyntheticEmg + EmgProcessor: the sd of 300
    10 s means is 0.0062 (2 s: 0.0147). A drift removal that ate the held level would lower
    the mean by up to its 0.5 cap."""
    page.page.get_by_role("tab", name="EMG").click()
    client = BusClient(BusConfig(serve.instance, connect=(f"tcp/127.0.0.1:{serve.zport}",)))
    got: list[tuple[float, float]] = []

    def collect(sample) -> None:
        st = decode(sample.payload.to_bytes())
        got.append((st["t"], st["emg"]["fds"]))

    sub = client.session.declare_subscriber(client.keys.state, collect)
    try:
        page.type_value("FDS (flexor)", 0.8)
        assert wait_for(lambda: serve.state()["emg"]["slider"][0] == 0.8, 20.0, every=0.2)
        t0 = serve.state()["t"] + HOLD_SETTLE_S
        t_end = t0 + HOLD_WINDOW_S
        assert wait_for(lambda: got and got[-1][0] >= t_end, 180.0, every=0.25), got[-1:]
        assert serve.state()["emg"]["slider"][0] == 0.8  # held throughout
        window = [v for t, v in got if t0 <= t < t_end]
        # the spacing must stay well below the envelope's ~0.1 s correlation time
        assert len(window) >= 0.5 * 100.0 * HOLD_WINDOW_S, len(window)
        mean = sum(window) / len(window)
        bound = 5.0 * held_mean_sigma(0.8, HOLD_WINDOW_S)
        print(f"held FDS mean {mean:.4f} over {len(window)} states; bound ±{bound:.4f}")
        assert abs(mean - 0.8) <= bound, (mean, bound, serve.state()["emg"])
        assert serve.state()["emg"]["drift_removal"] is False
    finally:
        sub.undeclare()
        client.close()
        page.type_value("FDS (flexor)", 0.0)


def test_record_tab_starts_and_stops_a_recording(page: Page, serve: Serve):
    client = BusClient(BusConfig(serve.instance, connect=(f"tcp/127.0.0.1:{serve.zport}",)))
    path: Path | None = None
    try:
        assert wait_for(lambda: client.engine_alive, 10.0)
        page.page.get_by_role("tab", name="Record").click()
        text_input(page, "file name").fill("ui_test_run")
        page.page.get_by_role("button", name="● Start recording").click()
        rec = lambda: serve.state()["timing"].get("recording")  # noqa: E731
        got = wait_for(rec, 20.0, every=0.25)
        assert got, serve.state()["timing"]
        path = Path(got["path"])
        assert path.name.startswith("ui_test_run") and path.suffix == ".mcap"
        page.page.get_by_text("● recording").first.wait_for()
        assert wait_for(lambda: (rec() or {}).get("written", 0) > 0, 10.0, every=0.25)
        page.page.get_by_role("button", name="■ Stop recording").click()
        assert wait_for(lambda: rec() is None, 20.0, every=0.25), serve.state()["timing"]
        page.page.get_by_text("Recording stopped:").first.wait_for()
        assert path.exists() and path.stat().st_size > 0
    finally:
        client.close()
        if path is not None and path.exists():
            path.unlink()  # the file this test made (in the module's temporary directory)
