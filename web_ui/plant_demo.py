"""Plant demo: the ``make run`` view until the real-time engine exists.

Runs the MuJoCo plant in a background thread paced to real time, and renders it
at ~30 Hz in a viser console with a few controls (motor current, object, arm
segments, reset), a status read-out and a 10 s uPlot of tendon tension and motor
current. This demo shares one process between physics and viser, which is fine
for a demo (feasibility §2.3) but not for the real engine, which runs physics in
its own process.

Run: ``python -m web_ui.plant_demo --port 8080 --object mug``.
"""

from __future__ import annotations

import argparse
import collections
import threading
import time
from collections.abc import Callable

import numpy as np
import viser
import viser.uplot as vu

from sim.objects import object_names
from sim.plant import Plant
from sim.scene import SceneConfig
from web_ui.scene_view import CAMERA_PRESETS, SceneView

RENDER_HZ = 30.0
"""Scene update rate [Hz]."""
PANEL_EVERY = 3
"""Status text and plot are refreshed every this many frames (30 Hz / 3 = 10 Hz)."""
PLOT_WINDOW_S = 10.0
"""Plot window length [s] of sim time."""
PHYSICS_TICK_S = 1e-3
"""Wall-clock period [s] of one physics tick (each tick runs ``tick / timestep`` steps)."""
MAX_LAG_S = 0.1
"""If physics falls this far [s] behind the wall clock it re-syncs instead of catching up."""


class PlantDemo:
    """The plant, its SceneView and the GUI, with a real-time physics thread.

    Locking: ``_view_lock`` (the plant/view pair) is always taken before
    ``_plant_lock`` (the plant's ``MjData``); the physics thread only takes the latter.

    Args:
        server: The viser server (bound to 127.0.0.1).
        object_name: Initial object, one of ``sim.objects.object_names()``.
    """

    def __init__(self, server: viser.ViserServer, object_name: str) -> None:
        self._server = server
        self._plant_lock = threading.Lock()
        self._view_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.plant = Plant(SceneConfig(object_name=object_name))
        self.view = SceneView(server, self.plant.model)
        self.rtf = 0.0  # measured real-time factor (sim s per wall s), written by physics
        self.resyncs = 0  # times physics fell MAX_LAG_S behind and dropped the backlog
        self.frames = 0
        self._history: collections.deque[tuple[float, float, float]] = collections.deque(
            maxlen=round(PLOT_WINDOW_S * RENDER_HZ / PANEL_EVERY)
        )
        self._build_gui(object_name)

    # GUI ------------------------------------------------------------------------------
    def _build_gui(self, object_name: str) -> None:
        gui = self._server.gui
        gui.add_markdown(
            "**Teleimpedance & Haptics Console — plant demo.** The simulated soft hand on a "
            "7-DoF arm, driven directly (no EMG, no haptics yet)."
        )
        limit = float(self.plant.motor.current_limit)
        self.current = gui.add_slider(
            "Motor current [A]", min=0.0, max=limit, step=0.01, initial_value=0.0
        )
        self.current.on_update(self._on_current)
        self.object = gui.add_dropdown("Object", object_names(), initial_value=object_name)
        self.object.on_update(lambda _: self.switch_object(self.object.value))
        self.camera = gui.add_dropdown("Camera", tuple(CAMERA_PRESETS), initial_value="overview")
        self.camera.on_update(lambda _: self.view.set_camera_preset(self.camera.value))
        with gui.add_folder("Arm segments"):
            for name in self.plant.segment_names:
                button = gui.add_button(name)
                button.on_click(self._segment_callback(name))
        gui.add_button("Reset").on_click(lambda _: self.reset())
        self.status = gui.add_text("State", initial_value="", multiline=True, disabled=True)
        self.plot = gui.add_uplot(
            data=(np.zeros(0), np.zeros(0), np.zeros(0)),
            series=(
                vu.Series(label="t [s]"),
                vu.Series(label="tendon tension [N]", stroke="#d9480f", scale="N", width=2),
                vu.Series(label="motor current [A]", stroke="#1971c2", scale="A", width=2),
            ),
            scales={"x": {"time": False}, "N": {"auto": True}, "A": {"auto": True}},
            axes=(
                {},
                {"scale": "N", "label": "tension [N]"},
                {"scale": "A", "label": "current [A]", "side": 1, "grid": {"show": False}},
            ),
            title="Last 10 s",
            aspect=1.6,
        )

    def _on_current(self, _event: object) -> None:
        with self._plant_lock:
            self.plant.set_motor_current(float(self.current.value))

    def start_segment(self, name: str) -> None:
        """Start the arm trajectory segment ``name`` (one of ``plant.segment_names``)."""
        with self._plant_lock:
            self.plant.start_segment(name)

    def switch_object(self, object_name: str) -> None:
        """Rebuild the plant with another object, and its SceneView (keeps the camera)."""
        with self._view_lock:
            plant = Plant(SceneConfig(object_name=object_name))
            plant.set_motor_current(float(self.current.value))
            with self._plant_lock:
                self.plant = plant
            camera = self.view.camera_preset
            self.view.remove()
            self.view = SceneView(self._server, plant.model, camera=camera)
            self._history.clear()
        self.current.max = float(plant.motor.current_limit)

    def _segment_callback(self, name: str) -> Callable[[object], None]:
        def start(_: object) -> None:
            self.start_segment(name)

        return start

    def reset(self) -> None:
        """Reset the plant and command zero motor current."""
        self.current.value = 0.0  # type: ignore[misc]  # viser types it read-only; fires on_update -> set_motor_current(0) if it changed
        with self._plant_lock:
            self.plant.reset()
            self.plant.set_motor_current(0.0)
        self._history.clear()

    # Physics --------------------------------------------------------------------------
    def start(self) -> None:
        """Start (or restart after :meth:`stop`) the physics thread."""
        self._stop.clear()
        self._thread = threading.Thread(target=self._physics_loop, name="physics", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop the physics thread and wait for it."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)

    def _physics_loop(self) -> None:
        deadline = time.perf_counter()
        window_wall, window_sim = deadline, 0.0
        while not self._stop.is_set():
            with self._plant_lock:
                dt = float(self.plant.model.opt.timestep)
                steps = max(1, round(PHYSICS_TICK_S / dt))
                self.plant.step(steps)
            deadline += steps * dt
            window_sim += steps * dt
            now = time.perf_counter()
            if now - deadline > MAX_LAG_S:
                deadline, self.resyncs = now, self.resyncs + 1
            elif deadline > now:
                time.sleep(deadline - now)
            if now - window_wall >= 1.0:
                self.rtf = window_sim / (now - window_wall)
                window_wall, window_sim = now, 0.0

    # Rendering ------------------------------------------------------------------------
    def render_once(self) -> None:
        """Copy the state off the plant, push poses, and every PANEL_EVERY frames the panels."""
        with self._view_lock:
            panel = self.frames % PANEL_EVERY == 0
            with self._plant_lock:
                p = self.plant
                xpos, xquat = p.data.geom_xpos.copy(), p.data.geom_xquat.copy()
                rgba = p.model.geom_rgba.copy()
                if panel:
                    t, s, truth, obj = p.time, p.read_sensors(), p.truth(), p.object_status()
            self.view.update(xpos, xquat, rgba)
        self.frames += 1
        if not panel:
            return
        self._history.append((t, float(truth.tendon_tension[0]), float(s.motor_current[0])))
        h = np.array(self._history, dtype=np.float64).T
        flags = [k for k in ("lifted", "dropped", "damaged") if getattr(obj, k)]
        with self._server.atomic():
            self.plot.data = (h[0] - h[0, -1], h[1], h[2])  # x: seconds before now
            self.status.value = "\n".join(  # type: ignore[misc]
                (
                    f"sim time {t:.3f} s (RTF {self.rtf:.2f}, resyncs {self.resyncs})",
                    f"motor angle {s.motor_angle[0]:.3f} rad",
                    f"motor current {s.motor_current[0]:.3f} A",
                    f"tendon tension {truth.tendon_tension[0]:.2f} N",
                    f"grip force {truth.object_grip_force:.1f} N",
                    f"object: {', '.join(flags) or 'resting'}",
                )
            )

    def run_forever(self) -> None:
        """Render at RENDER_HZ on the calling thread until :meth:`stop` (or Ctrl-C)."""
        period, deadline = 1.0 / RENDER_HZ, time.perf_counter()
        while not self._stop.is_set():
            self.render_once()
            now = time.perf_counter()
            deadline = max(deadline + period, now)  # never try to catch up on missed frames
            self._stop.wait(deadline - now)


def main(argv: list[str] | None = None) -> int:
    """Start the demo console; returns the process exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1", help="bind address (keep it loopback)")
    parser.add_argument("--port", type=int, default=8080, help="HTTP/websocket port")
    parser.add_argument("--object", default="mug", choices=object_names(), help="initial object")
    args = parser.parse_args(argv)
    server = viser.ViserServer(host=args.host, port=args.port, verbose=False)
    demo = PlantDemo(server, args.object)
    demo.start()
    print(f"Plant demo console: http://{args.host}:{server.get_port()}  (Ctrl-C to stop)")
    try:
        demo.run_forever()
    except KeyboardInterrupt:
        pass
    finally:
        demo.stop()
        server.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
