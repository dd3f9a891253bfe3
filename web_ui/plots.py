"""Live uPlot plots of the engine's state over a fixed 10 s window (bounded cost per client).

The plots (:mod:`web_ui.plot_specs`: what each shows, physical ranges) are grouped
(Operator, Hand, Grasp, Controller); a *Show* selector picks the group on screen, so at
1600x900 every plot of a group is visible at a readable size, and only that group's data
travels (hidden plots cost nothing). :class:`LivePlots` samples every new state into one
:class:`~web_ui.plot_buffer.RollingBuffer` holding all series and pushes the shown group
inside one ``server.atomic()`` block at :data:`PLOT_HZ`, decimated so one update stays under
:data:`BUDGET_BYTES`. Axes:

* x is fixed at -10 .. 0 s (seconds before the newest sample), also right after a reset;
* y is each axis's physical range, grown only to show a value outside it
  (:func:`web_ui.plot_ranges.next_range`), with tick values and labels computed here and
  sent as static ``splits``/``values`` (the correct number of decimals for the step);
* events (:meth:`LivePlots.mark`: lift, slip, drop, damage, disturbance, reset, rejected,
  friction estimate, hand switch)
  are triangles at the top of every plot of the shown group at their simulation time,
  scrolling with the window, and listed by name under the selector.

Pause freezes the display (sampling continues; Resume shows the live window again). Export
CSV / PNG send what is shown (the frozen window while paused) to the clicking browser.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import viser
import viser.uplot as vu

from web_ui.plot_buffer import RollingBuffer, bytes_per_update
from web_ui.plot_export import PlotWindow, to_csv, to_png
from web_ui.plot_ranges import axis_size, next_range, ticks
from web_ui.plot_specs import GROUPS, PLOTS, AxisSpec, PlotSpec, Trace, plots_for

__all__ = ["PLOTS", "LivePlots", "PlotSpec", "Trace", "AxisSpec", "plots_for", "marker_label"]

#: Plot refresh rate [Hz].
PLOT_HZ = 10.0
#: Rolling window [s] of simulation time.
WINDOW_S = 10.0
#: Largest number of points per series and update.
MAX_POINTS = 150
#: Largest payload of one plot update [bytes] (data arrays of the shown group).
BUDGET_BYTES = 24_000
#: Samples kept (one per scene frame, <= 30 Hz: > 2 min).
CAPACITY = 4096
#: Height of one chart [px] in a group of up to 3 (plot area and axes; title and legend come
#: on top); a group of n > 3 charts gets 3/n of it each, so a group fits a 900 px screen.
CHART_HEIGHT = 150
#: Height of the marker triangles on their hidden 0-1 scale.
MARK_Y = 0.96

#: Event type -> marker label (events not listed are not marked).
_MARKS = {
    "object_lifted": "lift",
    "slip": "slip",
    "object_dropped": "drop",
    "object_damaged": "damage",
    "disturbance": "disturbance",
    "reset": "reset",
    "rejected": "rejected",
    "friction_estimate": "friction estimate",
    "hand_changed": "hand",
}


def marker_label(event: dict[str, Any]) -> str | None:
    """The marker text of an ``events`` message (None: not marked)."""
    base = _MARKS.get(str(event.get("type")))
    if base is None:
        return None
    if base == "disturbance" and event.get("kind"):
        return f"disturbance {event['kind']}"
    if base == "hand" and event.get("hand"):
        return f"hand {event['hand']}"
    if base == "rejected":
        field = event.get("field") or event.get("command") or ""
        return f"rejected {field}".strip()
    return base


def _axis_config(a: AxisSpec, rng: tuple[float, float], right: bool) -> dict[str, Any]:
    tk = ticks(*rng)
    ax: dict[str, Any] = {
        "scale": a.scale,
        "label": a.label,
        "splits": list(tk.values),
        "values": list(tk.labels),
        "size": axis_size(tk.labels),
        "labelSize": 18,
    }
    if right:
        ax |= {"side": 1, "grid": {"show": False}}
    return ax


def _x_axis(window: float) -> dict[str, Any]:
    tk = ticks(-window, 0.0, target=6)
    return {
        "label": "time before now [s]",
        "splits": list(tk.values),
        "values": list(tk.labels),
        "labelSize": 18,
        "size": 28,
    }


class _Plot:
    """One uPlot chart: its spec, columns in the shared buffer, ranges and handle."""

    def __init__(self, spec: PlotSpec, col: int) -> None:
        self.spec, self.col = spec, col
        self.ranges = [(a.lo, a.hi) for a in spec.axes]
        self.handle: Any = None

    @property
    def n(self) -> int:
        return len(self.spec.traces)

    def scales(self, window: float) -> dict[str, Any]:
        out: dict[str, Any] = {"x": {"time": False, "auto": False, "range": [-window, 0.0]}}
        for a, r in zip(self.spec.axes, self.ranges, strict=True):
            out[a.scale] = {"auto": False, "range": [r[0], r[1]]}
        out["ev"] = {"auto": False, "range": [0.0, 1.0]}
        return out

    def axes(self, window: float) -> tuple[dict[str, Any], ...]:
        return (_x_axis(window),) + tuple(
            _axis_config(a, r, i == 1)
            for i, (a, r) in enumerate(zip(self.spec.axes, self.ranges, strict=True))
        )

    def series(self) -> tuple[vu.Series, ...]:
        out = [vu.Series(label="t [s]")]
        out += [
            vu.Series(label=t.label, stroke=t.color, scale=t.scale, width=1.5)
            for t in self.spec.traces
        ]
        mark: Any = {
            "label": "events ▼",
            "stroke": "#343a40",
            "scale": "ev",
            "width": 0,
            "spanGaps": False,
            "points": {"show": True, "size": 9, "fill": "#343a40", "stroke": "#343a40"},
        }
        return (*out, mark)

    def update_ranges(self, y: npt.NDArray[np.float64]) -> bool:
        """New ranges for the window's values `y` (n, channels); True if any changed."""
        changed = False
        for i, a in enumerate(self.spec.axes):
            cols = [self.col + j for j, t in enumerate(self.spec.traces) if t.scale == a.scale]
            v = y[:, cols] if y.size else np.zeros(0)
            fin = v[np.isfinite(v)]
            lo, hi = (float(fin.min()), float(fin.max())) if fin.size else (None, None)
            new = next_range(self.ranges[i], (a.lo, a.hi), lo, hi)
            if new != self.ranges[i]:
                self.ranges[i], changed = new, True
        return changed


class LivePlots:
    """The plot selector, pause/export buttons, event list and plots in the current GUI
    container, fed from states and events.

    Args:
        server: viser server.
        specs: Plots to draw.
        window: Window [s].
        max_points: Largest number of points per series and update.
        budget: Largest payload of one update [bytes].
    """

    def __init__(
        self,
        server: viser.ViserServer,
        specs: Sequence[PlotSpec] = PLOTS,
        window: float = WINDOW_S,
        max_points: int = MAX_POINTS,
        budget: int = BUDGET_BYTES,
    ) -> None:
        if not (math.isfinite(window) and window > 0):
            raise ValueError(f"window must be > 0 s, got {window}")
        self._server = server
        self.window, self.max_points, self.budget = float(window), max_points, budget
        self._lock = threading.Lock()
        self.paused = False
        self._frozen: PlotWindow | None = None
        self._marks: deque[tuple[float, str]] = deque(maxlen=64)
        self._last_seq: int | None = None
        self.updates = 0
        self.bytes_sent = 0  # payload bytes of the data arrays pushed (per client)
        self.exports = 0
        gui = server.gui
        self.selector = gui.add_dropdown("Plot group", GROUPS, initial_value=GROUPS[0])
        self.buttons = gui.add_button_group("Plots", ("Pause", "Export CSV", "Export PNG"))
        self.events_md = gui.add_markdown("")
        self.selector.on_update(lambda _: self._show_group())
        self.buttons.on_click(self._on_button)
        self._plots: list[_Plot] = []
        self.buffer = RollingBuffer(1, window, capacity=CAPACITY, max_points=max_points)
        self.set_specs(specs)

    # ------------------------------------------------------------------ building
    @property
    def specs(self) -> tuple[PlotSpec, ...]:
        return tuple(p.spec for p in self._plots)

    @property
    def handles(self) -> list[Any]:
        return [p.handle for p in self._plots]

    @property
    def buffers(self) -> list[RollingBuffer]:
        return [self.buffer]

    @property
    def group(self) -> str:
        return str(self.selector.value)

    def set_specs(self, specs: Sequence[PlotSpec]) -> None:
        """Replace the plots (in the current GUI container); the window restarts.

        The group selector is changed before the lock is taken: viser runs a dropdown's
        ``on_update`` callbacks synchronously in the thread that assigns its options or
        value, and ours (:meth:`_show_group`) takes the lock. Under the lock, a switch from a
        hand showing a group to one without it (the KIT hand's Motors to the SoftHand)
        deadlocked the console's render thread inside ``server.atomic()``: no browser got
        another update and a new page never showed "engine up"."""
        col, plots = 0, []
        for s in specs:
            plots.append(_Plot(s, col))
            col += len(s.traces)
        groups = tuple(g for g in GROUPS if any(p.spec.group == g for p in plots))
        if groups and self.selector.options != groups:
            self.selector.options = groups  # sets the value to groups[0] if it is not one
        if groups and self.group not in groups:
            self.selector.value = groups[0]  # type: ignore[misc]  # viser types it read-only
        with self._lock:
            self._remove_plots()
            self.buffer = RollingBuffer(
                max(col, 1), self.window, capacity=CAPACITY, max_points=self.max_points
            )
            per_group = {g: sum(p.spec.group == g for p in plots) for g in groups}
            for p in plots:
                x = np.zeros(0)
                height = CHART_HEIGHT * 3 // max(per_group[p.spec.group], 3)  # 900 px screen
                p.handle = self._server.gui.add_uplot(
                    data=tuple(x for _ in range(p.n + 2)),
                    series=p.series(),
                    scales=p.scales(self.window),
                    axes=p.axes(self.window),  # type: ignore[arg-type]  # plain dicts
                    title=p.spec.title,
                    height=height,
                    padding=(14, 14, 0, 0),
                    visible=p.spec.group == self.group,
                )
            self._plots = plots
            self._frozen = None

    def _remove_plots(self) -> None:
        for p in self._plots:
            p.handle.remove()
        self._plots = []

    def remove(self) -> None:
        """Remove the plots and their controls from the GUI."""
        with self._lock:
            self._remove_plots()
        for h in (self.selector, self.buttons, self.events_md):
            h.remove()

    def _show_group(self) -> None:
        with self._server.atomic(), self._lock:
            self._sync_visible()

    def _sync_visible(self) -> None:
        """Show the selected group's plots (their data first), hide the others."""
        for p in self._plots:
            vis = p.spec.group == self.group
            if vis and not p.handle.visible:
                self._send(p, self._decimated(self._shown_plots()))
            if p.handle.visible != vis:
                p.handle.visible = vis

    # ------------------------------------------------------------------ feeding
    def sample(self, state: dict[str, Any]) -> None:
        """Add one state (ignored if its ``seq`` was already sampled)."""
        seq = state.get("seq")
        if seq is not None and seq == self._last_seq:
            return
        self._last_seq = seq
        t = state.get("t")
        if not isinstance(t, int | float) or not math.isfinite(t):
            return
        values = [tr.get(state) for p in self._plots for tr in p.spec.traces] or [None]
        with self._lock:
            last = self.buffer.last_t
            if last is not None and t < last:  # a reset or a new engine: the clock restarts
                keep = [m for m in self._marks if m[0] <= t + 1e-9]
                self._marks.clear()
                self._marks.extend(keep)
            self.buffer.append(float(t), values)

    def mark(self, event: dict[str, Any]) -> None:
        """Record an ``events`` message as a marker at its simulation time ``t`` (events
        without a marker label or a finite time are ignored)."""
        label = marker_label(event)
        t = event.get("t")
        if label is None or not isinstance(t, int | float) or not math.isfinite(t):
            return
        with self._lock:
            self._marks.append((float(t), label))

    def clear(self) -> None:
        with self._lock:
            self.buffer.clear()
            self._marks.clear()

    # ------------------------------------------------------------------ pushing
    def _shown_plots(self) -> list[_Plot]:
        return [p for p in self._plots if p.spec.group == self.group]

    def _decimated(self, shown: list[_Plot]) -> tuple[npt.NDArray[np.float64], ...]:
        arrays = sum(p.n + 2 for p in shown)
        points = min(self.max_points, self.budget // (8 * max(arrays, 1)))
        return self.buffer.view(points)

    def _markers(self, x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        m = np.full(x.shape, np.nan)
        last = self.buffer.last_t
        if last is None or x.size == 0:
            return m
        for te, _ in self._marks:
            rel = te - last
            if -self.window <= rel <= 0.05:
                m[int(np.argmin(np.abs(x - rel)))] = MARK_Y
        return m

    def _send(self, p: _Plot, view: tuple[npt.NDArray[np.float64], ...]) -> int:
        x = view[0]
        data = (x, *view[1 + p.col : 1 + p.col + p.n], self._markers(x))
        p.handle.data = data
        return bytes_per_update(len(data) - 1, len(x))

    def _events_text(self) -> str:
        last = self.buffer.last_t
        if last is None:
            return ""
        shown = [(te - last, lab) for te, lab in self._marks if -self.window <= te - last <= 0.05]
        if not shown:
            return "Events ▼ in the window: none"
        items = " · ".join(f"{rel:+.1f} s {lab}" for rel, lab in shown[-8:])
        return f"Events ▼ in the window: {items}"

    def push(self) -> int:
        """Send the shown group's window; returns the payload bytes of this update (0 while
        paused)."""
        if self.paused:
            return 0
        n = 0
        with self._server.atomic(), self._lock:
            self._sync_visible()  # the selector may have been set from Python
            shown = self._shown_plots()
            view = self._decimated(shown)
            _, y = self.buffer.window_samples()
            for p in shown:
                if p.update_ranges(y):
                    p.handle.scales = p.scales(self.window)
                    p.handle.axes = p.axes(self.window)
                n += self._send(p, view)
            text = self._events_text()
            if text != self.events_md.content:
                self.events_md.content = text
        self.updates += 1
        self.bytes_sent += n
        return n

    # ------------------------------------------------------------------ pause / export
    def shown_window(self) -> PlotWindow:
        """What the plots show: the frozen window while paused, else the live one."""
        with self._lock:
            if self._frozen is not None:
                return self._frozen
            return self._window_now()

    def _window_now(self) -> PlotWindow:
        t, y = self.buffer.window_samples()
        t0 = t[0] if t.size else 0.0
        marks = tuple(m for m in self._marks if t.size and t0 - 1e-9 <= m[0] <= t[-1] + 0.05)
        return PlotWindow(
            t,
            y[:, : sum(p.n for p in self._plots)],
            self.specs,
            tuple(tuple(p.ranges) for p in self._plots),
            marks,
            self.window,
        )

    def set_paused(self, paused: bool) -> None:
        """Freeze (True) or resume (False) the display; sampling continues either way."""
        with self._lock:
            self._frozen = self._window_now() if paused else None
            self.paused = paused
        self.buttons.options = ("Resume" if paused else "Pause", "Export CSV", "Export PNG")

    def _on_button(self, event: viser.GuiEvent) -> None:
        what = event.target.value
        if what in ("Pause", "Resume"):
            self.set_paused(what == "Pause")
            return
        w = self.shown_window()
        stem = f"plots_t{w.t_end:.1f}s"
        content, name = (to_csv(w), f"{stem}.csv") if what == "Export CSV" else (
            to_png(w), f"{stem}.png")  # fmt: skip
        if event.client is not None:
            event.client.send_file_download(name, content, save_immediately=True)
            self.exports += 1
