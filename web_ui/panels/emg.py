"""The EMG panel: synthetic FDS/EDC sliders (or co-contraction c + difference d mapped to
them), the source and processed read-outs, and the MVC calibration.

Sends ``emg {fds, edc, source: "synthetic"}`` and ``controller {calibrate_emg: true}``.
"""

from __future__ import annotations

import time
from typing import Any

from web_ui.panels.widgets import TOUCH_HOLD_S, PanelContext, fmt, void
from web_ui.status import emg_readout, from_cocontraction


class EmgPanel:
    """EMG sliders and read-outs, built into the current GUI container."""

    def __init__(self, ctx: PanelContext) -> None:
        self._ctx = ctx
        gui = ctx.server.gui
        self.emg_source = gui.add_markdown("EMG source: –")
        self.cc_mode = gui.add_checkbox(
            "Drive by co-contraction + difference",
            False,
            hint="FDS = (c + d)/2, EDC = (c − d)/2, each clipped to [0, 1]",
        )
        self.fds = ctx.bounded(
            gui.add_slider("FDS (flexor)", 0.0, 1.0, 0.01, 0.0),
            0.0, 1.0, lambda _: self.send_emg(), "FDS",
        )  # fmt: skip
        self.edc = ctx.bounded(
            gui.add_slider("EDC (extensor)", 0.0, 1.0, 0.01, 0.0),
            0.0, 1.0, lambda _: self.send_emg(), "EDC",
        )  # fmt: skip
        self.cc = ctx.bounded(
            gui.add_slider("co-contraction c", 0.0, 2.0, 0.01, 0.0, visible=False),
            0.0, 2.0, lambda _: self._send_cc(), "co-contraction",
        )  # fmt: skip
        self.diff = ctx.bounded(
            gui.add_slider("difference d", -1.0, 1.0, 0.01, 0.0, visible=False),
            -1.0, 1.0, lambda _: self._send_cc(), "difference",
        )  # fmt: skip
        self.readout = gui.add_markdown(emg_readout(0.0, 0.0))
        self.processed = gui.add_markdown("processed: –")
        self.calibrate = gui.add_button(
            "Calibrate MVC",
            hint="Start the engine's 5 s maximal co-contraction calibration (001 §7): "
            "co-contract as hard as you can (or hold both sliders high) for 5 s.",
        )
        self.calibrate.on_click(void(self.calibrate_mvc))
        self.cc_mode.on_update(self._on_cc_mode)

    def send_emg(self) -> None:
        """Send the FDS/EDC sliders as synthetic activations."""
        fds, edc = self.fds.value, self.edc.value
        self.readout.content = emg_readout(fds, edc)
        self._ctx.sender.send("emg", {"fds": fds, "edc": edc, "source": "synthetic"})

    def _send_cc(self) -> None:
        fds, edc, clipped = from_cocontraction(self.cc.value, self.diff.value)
        with self._ctx.writing():
            self.fds.set_quietly(round(fds, 4))
            self.edc.set_quietly(round(edc, 4))
        note = " (clipped to [0, 1])" if clipped else ""
        self._ctx.sender.send("emg", {"fds": fds, "edc": edc, "source": "synthetic"})
        self.readout.content = emg_readout(fds, edc) + note

    def _on_cc_mode(self, _event: Any) -> None:
        cc = bool(self.cc_mode.value)
        self.cc.handle.visible = self.diff.handle.visible = cc
        self.fds.handle.disabled = self.edc.handle.disabled = cc
        if cc:
            with self._ctx.writing():
                self.cc.set_quietly(round(self.fds.value + self.edc.value, 4))
                self.diff.set_quietly(round(self.fds.value - self.edc.value, 4))

    def calibrate_mvc(self) -> bool:
        """Start the engine's 5 s MVC calibration of the EMG processing."""
        return self._ctx.sender.send("controller", {"calibrate_emg": True})

    def sync(self, state: dict[str, Any], now: float | None = None) -> None:
        """Sliders set elsewhere (unless touched within :data:`TOUCH_HOLD_S`), the source and
        the processed activations."""
        now = time.monotonic() if now is None else now
        emg = state.get("emg") or {}
        ctrl = state.get("controller") or {}
        slider = emg.get("slider") or [None, None]
        fresh = now - max(self.fds.touched, self.edc.touched, self.cc.touched, self.diff.touched)
        if fresh > TOUCH_HOLD_S and None not in slider:
            f, e = float(slider[0]), float(slider[1])
            if abs(f - self.fds.value) > 1e-6 or abs(e - self.edc.value) > 1e-6:
                with self._ctx.writing():
                    self.fds.set_quietly(f)
                    self.edc.set_quietly(e)
                    self.cc.set_quietly(round(f + e, 4))
                    self.diff.set_quietly(round(f - e, 4))
                self.readout.content = emg_readout(f, e)
        src = emg.get("source")
        stale = " — **STALE** (watchdog safe state)" if emg.get("stale") else ""
        if src == "external":
            self.emg_source.content = f"⚡ **External EMG stream in control**{stale}"
        else:
            self.emg_source.content = "EMG source: synthetic (these sliders)"
        self.processed.content = (
            f"processed: FDS {fmt(emg.get('fds'))} · EDC {fmt(emg.get('edc'))} · "
            f"K {fmt(ctrl.get('stiffness'), '.1f')} Nm/rad · mode {ctrl.get('mode')}"
        )
