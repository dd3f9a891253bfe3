"""The plant demo's GUI wiring against the real plant and a real viser server (no browser)."""

import socket
import time

import pytest
import viser

from web_ui.plant_demo import PlantDemo


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def demo():
    srv = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    d = PlantDemo(srv, "mug")
    yield d
    d.stop()
    srv.stop()


def test_render_fills_status_and_plot(demo):
    for _ in range(7):
        demo.render_once()
    assert "tendon tension" in demo.status.value
    assert len(demo.plot.data) == 3 and len(demo.plot.data[0]) == 3  # panels every 3rd frame


def test_slider_commands_the_motor(demo):
    demo.current.value = 0.5 * demo.current.max
    demo.plant.step(20)
    assert demo.plant.read_sensors().motor_current > 0.0


def test_physics_thread_tracks_real_time(demo):
    """Until 1 s of simulation has run: not faster than real time (paced), and within 2 s of
    wall time (at least half real time)."""
    demo.start()
    t0, w0 = demo.plant.time, time.perf_counter()
    t_end = w0 + 2.0
    while demo.plant.time - t0 < 1.0 and time.perf_counter() < t_end:
        time.sleep(0.01)
    sim, wall = demo.plant.time - t0, time.perf_counter() - w0
    demo.stop()
    assert sim >= 1.0, f"only {sim:.2f} s simulated in {wall:.2f} s"
    assert sim < 1.1 * wall


def test_switch_object_and_reset(demo):
    other = next(n for n in demo.object.options if n != "mug")
    demo.object.value = other  # fires on_update -> rebuilds plant and SceneView
    demo.render_once()
    assert demo.view.handles
    demo.reset()
    assert demo.current.value == 0.0 and demo.plant.time < 0.01
