"""Live uPlot plots of the engine's state over a rolling window (bounded cost per client).

Each plot is a :class:`PlotSpec`: which ``state`` fields it shows (a getter per series),
labels, colours and units. :class:`LivePlots` samples every new state into one
:class:`~web_ui.plot_buffer.RollingBuffer` per plot and pushes all plots inside one
``server.atomic()`` block at :data:`PLOT_HZ`. With 5 plots, 19 arrays of at most
:data:`MAX_POINTS` float64 values, one update is ~23 KB, i.e. ~230 KB/s per client at 10 Hz
(docs/console.md has the measured numbers).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import viser
import viser.uplot as vu

from web_ui.plot_buffer import RollingBuffer, bytes_per_update

#: Plot refresh rate [Hz].
PLOT_HZ = 10.0
#: Rolling window [s] of simulation time.
WINDOW_S = 10.0
#: Points per series and update (10 s window -> 15 points/s).
MAX_POINTS = 150

Getter = Callable[[dict[str, Any]], float | None]


def _get(*path: str | int) -> Getter:
    """Getter of a nested ``state`` field (None if any step is missing)."""

    def get(state: dict[str, Any]) -> float | None:
        x: Any = state
        for p in path:
            try:
                x = x[p]
            except (KeyError, IndexError, TypeError):
                return None
        return None if x is None else float(x)

    return get


def _cocontraction(state: dict[str, Any]) -> float | None:
    f, e = _get("emg", "fds")(state), _get("emg", "edc")(state)
    return None if f is None or e is None else f + e


@dataclasses.dataclass(frozen=True)
class Trace:
    """One series: label, colour, scale name and how to read it from a state."""

    label: str
    color: str
    scale: str
    get: Getter


@dataclasses.dataclass(frozen=True)
class PlotSpec:
    """One plot: title and series; scales by name -> axis label (at most two)."""

    title: str
    traces: tuple[Trace, ...]
    axes: tuple[tuple[str, str], ...]


PLOTS: tuple[PlotSpec, ...] = (
    PlotSpec(
        "Cuff (squeeze on the upper arm)",
        (
            Trace("force [N]", "#d9480f", "N", _get("haptics", "cuff", "force")),
            Trace("pressure [kPa]", "#1971c2", "kPa", _get("haptics", "cuff", "pressure")),
        ),
        (("N", "force [N]"), ("kPa", "pressure [kPa]")),
    ),
    PlotSpec(
        "Vibrotactile drive, RMS per channel",
        tuple(
            Trace(f"ch {i + 1} [V]", c, "V", _get("haptics", "vibro", "volts", i))
            for i, c in enumerate(("#e03131", "#2f9e44", "#1971c2", "#f08c00"))
        ),
        (("V", "RMS [V]"),),
    ),
    PlotSpec(
        "EMG (processed activations)",
        (
            Trace("FDS", "#c2255c", "a", _get("emg", "fds")),
            Trace("EDC", "#1c7ed6", "a", _get("emg", "edc")),
            Trace("co-contraction", "#5f3dc4", "a", _cocontraction),
        ),
        (("a", "activation [0-1]"),),
    ),
    PlotSpec(
        "Stiffness K and synergy reference vs measured",
        (
            Trace("K [Nm/rad]", "#2b8a3e", "K", _get("controller", "stiffness")),
            Trace(
                "motor ref [rad]", "#e8590c", "rad", _get("controller", "telemetry", "motor_ref")
            ),
            Trace("motor measured [rad]", "#1864ab", "rad", _get("motor", "q", 0)),
        ),
        (("K", "K [Nm/rad]"), ("rad", "motor angle [rad]")),
    ),
    PlotSpec(
        "Interaction torque (observer vs true)",
        (
            Trace("estimated [Nm]", "#862e9c", "Nm", _get("observer", "tau_int")),
            Trace("true [Nm]", "#495057", "Nm", _get("observer", "tau_int_true")),
        ),
        (("Nm", "torque [Nm]"),),
    ),
)


#: Colours of generated series, in order.
_PALETTE = ("#e03131", "#2f9e44", "#1971c2", "#f08c00", "#862e9c", "#0c8599", "#5c940d")


def plots_for(info: dict[str, Any]) -> tuple[PlotSpec, ...]:
    """The plots for the live controller of `info`: :data:`PLOTS` for a controller that
    publishes stiffness and interaction torque (teleimpedance); else the cuff, vibration and
    EMG plots, one plot of the controller's declared scalar telemetry and one of each
    motor's angle (``motor.q``, labelled with the hand's motor names)."""
    ctl = info.get("controller") or {}
    tel = {t["name"]: t for t in ctl.get("telemetry") or ()}
    if not tel or {"stiffness", "tau_int"} <= set(tel):
        return PLOTS
    scalars = [t for t in tel.values() if not t.get("motors") and t.get("unit")]
    traces = tuple(
        Trace(
            f"{t['name']} [{t['unit']}]",
            _PALETTE[i % len(_PALETTE)],
            "a",
            _get("controller", "telemetry", t["name"]),
        )
        for i, t in enumerate(scalars[:4])
    )
    motors = [
        m.get("name", f"m{i}") for i, m in enumerate((info.get("hand") or {}).get("motors") or ())
    ]
    angle = tuple(
        Trace(f"{name} [rad]", _PALETTE[i % len(_PALETTE)], "rad", _get("motor", "q", i))
        for i, name in enumerate(motors[:8])
    )
    out = list(PLOTS[:3])
    if traces:
        out.append(
            PlotSpec(f"{ctl.get('name', 'controller')} telemetry", traces, (("a", "value"),))
        )
    if angle:
        out.append(PlotSpec("Motor angles (measured)", angle, (("rad", "motor angle [rad]"),)))
    return tuple(out)


def _uplot_config(spec: PlotSpec) -> dict[str, Any]:
    series = [vu.Series(label="t [s]")]
    series += [
        vu.Series(label=t.label, stroke=t.color, scale=t.scale, width=1.5) for t in spec.traces
    ]
    scales: dict[str, Any] = {"x": {"time": False}}
    axes: list[dict[str, Any]] = [{"label": "time before now [s]"}]
    for i, (name, label) in enumerate(spec.axes):
        scales[name] = {"auto": True}
        ax: dict[str, Any] = {"scale": name, "label": label}
        if i == 1:
            ax |= {"side": 1, "grid": {"show": False}}
        axes.append(ax)
    return {"series": tuple(series), "scales": scales, "axes": tuple(axes)}


class LivePlots:
    """The plots in the current GUI container, fed from states.

    Args:
        server: viser server.
        specs: Plots to draw.
        window: Window [s]; max_points: points per series and update.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        specs: Sequence[PlotSpec] = PLOTS,
        window: float = WINDOW_S,
        max_points: int = MAX_POINTS,
    ) -> None:
        self._server = server
        self.specs = tuple(specs)
        self.buffers = [
            RollingBuffer(len(s.traces), window, capacity=4096, max_points=max_points)
            for s in self.specs
        ]
        self.handles = []
        for spec in self.specs:
            empty = tuple(np.zeros(0) for _ in range(len(spec.traces) + 1))
            self.handles.append(
                server.gui.add_uplot(
                    data=empty, title=spec.title, aspect=2.0, **_uplot_config(spec)
                )
            )
        self.updates = 0
        self.bytes_sent = 0  # payload bytes of the data arrays pushed (per client)
        self._last_seq: int | None = None

    def sample(self, state: dict[str, Any]) -> None:
        """Add one state (ignored if its ``seq`` was already sampled)."""
        seq = state.get("seq")
        if seq is not None and seq == self._last_seq:
            return
        self._last_seq = seq
        t = state.get("t")
        if t is None:
            return
        for spec, buf in zip(self.specs, self.buffers, strict=True):
            buf.append(float(t), [tr.get(state) for tr in spec.traces])

    def clear(self) -> None:
        for b in self.buffers:
            b.clear()

    def remove(self) -> None:
        """Remove the plots from the GUI (before building others)."""
        for h in self.handles:
            h.remove()
        self.handles = []

    def push(self) -> int:
        """Send every plot's window; returns the payload bytes of this update."""
        n = 0
        with self._server.atomic():
            for buf, h in zip(self.buffers, self.handles, strict=True):
                data = buf.view()
                h.data = data
                n += bytes_per_update(len(data) - 1, len(data[0]))
        self.updates += 1
        self.bytes_sent += n
        return n
