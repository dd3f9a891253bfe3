"""The console's control panels; each control sends one command of ``wire/commands.py``.

=================  ==========================================================================
panel              command sent
=================  ==========================================================================
EMG                ``emg {fds, edc, source: "synthetic"}`` (sliders, or co-contraction +
                   difference mapped to fds/edc)
Controller         ``controller {mode}`` (modes of ``info.controller``); hand and controller
                   pickers and the declared gains (``web_ui/hand_panel.py``)
Haptics            ``controller {haptics}``, ``controller {haptic_gains: {name: value}}``
Calibrate MVC      ``controller {calibrate_emg: true}``
Scenario           ``scenario {object}``, ``scenario {protocol}``, ``arm {segment}``
Disturbances       ``disturbance {kind: force | mass | friction | emg_noise | emg_dropout}``
Reset              ``reset {}``
=================  ==========================================================================

The viser GUI state is shared by every browser, so a control moved in one shows in all.
Values set elsewhere (REST, another tool on the bus) come back through the engine's ``state``
and are written into the controls by :meth:`Controls.sync` (not while a user is moving them).
A numeric value outside its control's range is refused at the control: the control goes back
to its previous value and a notification says why; nothing is sent.
"""

from __future__ import annotations

import contextlib
import functools
import math
import time
from collections.abc import Callable, Iterator
from typing import Any

import viser

from web_ui.commands_out import CommandSender
from web_ui.hand_panel import HandPanel
from web_ui.scene_view import CAMERA_PRESETS
from web_ui.status import emg_readout, from_cocontraction
from wire.commands import CONTROLLER_MODES, HAPTICS_MODES, PROTOCOLS

#: A control moved by a user is not overwritten from the engine's state for this long [s].
TOUCH_HOLD_S = 1.0
#: FDS activation the one-click pick-and-lift uses to close the hand [0-1].
PICK_FDS = 0.8

#: Controller gains offered in the panel: name -> (label, min, max, step, default, unit).
GAINS: dict[str, tuple[str, float, float, float, float, str]] = {
    "k_stiff": ("K stiff", 5.0, 50.0, 0.5, 40.0, "Nm/rad"),
    "k_compliant": ("K compliant", 5.0, 50.0, 0.5, 10.0, "Nm/rad"),
    "k_rate": ("K rate limit", 1.0, 5000.0, 10.0, 500.0, "Nm/rad/s"),
    "damping_ratio": ("damping ratio ζ", 0.0, 3.0, 0.05, 0.7, "-"),
    "observer_cutoff": ("observer cut-off λ", 1.0, 200.0, 1.0, 20.0, "rad/s"),
}

#: Haptic gains: command field -> (label, min, max, step, default, unit); wire/commands.py
#: HapticGains, defaults of controllers/haptics.
HAPTIC_GAINS: dict[str, tuple[str, float, float, float, float, str]] = {
    "vibro_gain": ("vibro gain A", 0.0, 4.0, 0.1, 2.0, "-"),
    "vibro_amplification": ("vibro amplification", 0.0, 7.0, 0.1, 3.0, "x"),
    "cuff_gain": ("cuff gain a_cuff", 0.0, 1000.0, 0.5, 7.0, "N/Nm"),
}

#: Push directions offered: label -> world unit vector.
DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "up (+z)": (0.0, 0.0, 1.0),
    "down (−z)": (0.0, 0.0, -1.0),
    "away (+x)": (1.0, 0.0, 0.0),
    "toward robot (−x)": (-1.0, 0.0, 0.0),
    "left (+y)": (0.0, 1.0, 0.0),
    "right (−y)": (0.0, -1.0, 0.0),
}


def _gains() -> list[dict[str, Any]]:
    """:data:`GAINS` as parameter declarations (for an engine whose info has none)."""
    return [
        {"name": n, "default": d, "min": lo, "max": hi, "unit": u, "doc": label}
        for n, (label, lo, hi, _step, d, u) in GAINS.items()
    ]


class Bounded:
    """A numeric control whose out-of-range values are refused (reverted, not sent).

    Args:
        handle: A slider or number handle.
        lo, hi: Allowed closed range (units of the control).
        apply: Called with an accepted value changed by a user or by code (None: only
            remember it, e.g. a parameter read when a button is pressed).
        refuse: Called with a message when a value is refused.
        gate: Returns False while the console writes the control itself (no send).
    """

    def __init__(
        self,
        handle: Any,
        lo: float,
        hi: float,
        apply: Callable[[float], None] | None,
        refuse: Callable[[str], None],
        gate: Callable[[], bool],
        label: str,
    ) -> None:
        self.handle, self.lo, self.hi = handle, lo, hi
        self.good = float(handle.value)
        self.touched = -math.inf
        self._busy = False
        self._apply, self._refuse, self._gate, self.label = apply, refuse, gate, label
        handle.on_update(self._on_update)

    def _on_update(self, _event: Any) -> None:
        if self._busy:
            return
        v = self.handle.value
        if not isinstance(v, int | float) or not math.isfinite(v) or not self.lo <= v <= self.hi:
            self._busy = True
            try:
                self.handle.value = self.good
            finally:
                self._busy = False
            self._refuse(f"{self.label}: {v} is outside [{self.lo:g}, {self.hi:g}]; not sent")
            return
        self.good = float(v)
        if not self._gate():
            return
        self.touched = time.monotonic()
        if self._apply is not None:
            self._apply(float(v))

    @property
    def value(self) -> float:
        return self.good

    def set_quietly(self, v: float) -> None:
        """Show `v` without sending (used to mirror the engine's state)."""
        self._busy = True
        try:
            self.good = float(v)
            self.handle.value = float(v)
        finally:
            self._busy = False


class Controls:
    """All control panels, built into the current GUI container.

    Args:
        server: viser server.
        sender: Sends the commands.
        info: The engine's info message (objects, modes, protocols, segments).
        on_camera: Called with a camera preset name.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        sender: CommandSender,
        info: dict[str, Any],
        on_camera: Callable[[str], None],
    ) -> None:
        self.server, self.sender = server, sender
        self._quiet = False
        self._pick_stage: str | None = None
        gui = server.gui
        refuse = self._refuse
        gate = self._gate
        modes = tuple(info.get("controller", {}).get("modes") or CONTROLLER_MODES)
        hmodes = tuple(info.get("controller", {}).get("haptics_modes") or HAPTICS_MODES)
        objects = tuple(info.get("objects") or ("none",))
        protocols = tuple(info.get("protocols") or PROTOCOLS)
        segments = tuple(info.get("segments") or ())
        current = info.get("model", {}).get("object") or "none"

        self.reset = gui.add_button("Reset scenario", color="red", hint="reset {}")
        self.reset.on_click(_void(lambda: self.sender.send("reset", {})))
        tabs = gui.add_tab_group()
        with tabs.add_tab("EMG"):
            self.emg_source = gui.add_markdown("EMG source: –")
            self.cc_mode = gui.add_checkbox(
                "Drive by co-contraction + difference",
                False,
                hint="FDS = (c + d)/2, EDC = (c − d)/2, each clipped to [0, 1]",
            )
            self.fds = Bounded(
                gui.add_slider("FDS (flexor)", 0.0, 1.0, 0.01, 0.0),
                0.0, 1.0, lambda _: self._send_emg(), refuse, gate, "FDS",
            )  # fmt: skip
            self.edc = Bounded(
                gui.add_slider("EDC (extensor)", 0.0, 1.0, 0.01, 0.0),
                0.0, 1.0, lambda _: self._send_emg(), refuse, gate, "EDC",
            )  # fmt: skip
            self.cc = Bounded(
                gui.add_slider("co-contraction c", 0.0, 2.0, 0.01, 0.0, visible=False),
                0.0, 2.0, lambda _: self._send_cc(), refuse, gate, "co-contraction",
            )  # fmt: skip
            self.diff = Bounded(
                gui.add_slider("difference d", -1.0, 1.0, 0.01, 0.0, visible=False),
                -1.0, 1.0, lambda _: self._send_cc(), refuse, gate, "difference",
            )  # fmt: skip
            self.readout = gui.add_markdown(emg_readout(0.0, 0.0))
            self.processed = gui.add_markdown("processed: –")
            self.calibrate = gui.add_button(
                "Calibrate MVC",
                hint="Start the engine's 5 s maximal co-contraction calibration (001 §7): "
                "co-contract as hard as you can (or hold both sliders high) for 5 s.",
            )
            self.calibrate.on_click(self._on_calibrate)
            self.cc_mode.on_update(self._on_cc_mode)
        with tabs.add_tab("Controller"):
            default_mode = (info.get("controller") or {}).get("default_mode") or "teleimpedance"
            self.mode = gui.add_dropdown("Mode", modes, initial_value=_pick(modes, default_mode))
            self.mode.on_update(self._on_mode)
            self._mode_touched = -math.inf
            self.hand_panel = HandPanel(
                server,
                sender,
                lambda h, lo, hi, apply, label: Bounded(h, lo, hi, apply, refuse, gate, label),
            )
            if not (info.get("controller") or {}).get("params"):  # an engine without them
                info = {**info, "controller": {**info.get("controller", {}), "params": _gains()}}
            self.hand_panel.apply_info(info)
            gui.add_markdown("Gains are sent on change (`controller {params}`).")
            self.haptics = gui.add_dropdown(
                "Haptic feedback", hmodes, initial_value=_pick(hmodes, "full")
            )
            self.haptics.on_update(self._on_haptics)
            self._haptics_touched = -math.inf
            gui.add_markdown(
                "*off*: none · *mech*: cuff only · *half*: cuff + thumb/index vibration · "
                "*full*: cuff + vibration on digits 1–4 (001 §7.2)."
            )
            self.haptic_gains: dict[str, Bounded] = {}
            for name, (label, lo, hi, step, default, unit) in HAPTIC_GAINS.items():
                h = gui.add_number(f"{label} [{unit}]", default, min=lo, max=hi, step=step)
                self.haptic_gains[name] = Bounded(
                    h, lo, hi, functools.partial(self._send_haptic_gain, name), refuse, gate, label
                )
        with tabs.add_tab("Scenario"):
            self.object = gui.add_dropdown("Object", objects, initial_value=_pick(objects, current))
            self.object.on_update(self._on_object)
            self._object_touched = -math.inf
            self.pick = gui.add_button(
                "▶ Pick and lift (one click)",
                color="green",
                hint="arm: approach → hold → lift; the console closes the hand (FDS "
                f"{PICK_FDS}) during the hold",
            )
            self.pick.on_click(_void(lambda: self.start_pick_and_lift()))
            self.protocol = gui.add_dropdown(
                "Protocol", protocols, initial_value=_pick(protocols, "pick_and_place")
            )
            self.run_protocol = gui.add_button("Run protocol")
            self.run_protocol.on_click(
                _void(lambda: self.sender.send("scenario", {"protocol": self.protocol.value}))
            )
            if segments:
                self.segment = gui.add_button_group("Arm segment", segments)
                self.segment.on_click(self._on_segment)
            self.phase = gui.add_markdown("arm: –")
        with tabs.add_tab("Disturb"):
            num = gui.add_number
            self.push_mag = Bounded(
                num("force [N]", 20.0, min=0.0, max=200.0, step=1.0),
                0.0, 200.0, None, refuse, gate, "force",
            )  # fmt: skip
            self.push_dir = gui.add_dropdown("direction", tuple(DIRECTIONS))
            self.push_dur = Bounded(
                num("impulse duration [s]", 0.05, min=0.0005, max=10.0, step=0.01),
                0.0005, 10.0, None, refuse, gate, "impulse duration",
            )  # fmt: skip
            b = gui.add_button("Push (impulse)")
            b.on_click(_void(lambda: self.push(self.push_dur.value)))
            b = gui.add_button("Pull (force held 1 s)")
            b.on_click(_void(lambda: self.push(1.0)))
            self.mass = Bounded(
                num("added mass [kg]", 0.1, min=0.0, max=2.0, step=0.01),
                0.0, 2.0, None, refuse, gate, "added mass",  # sim.plant.MAX_ADDED_MASS
            )  # fmt: skip
            b = gui.add_button("Add mass (rice in the cup)")
            b.on_click(_void(lambda: self.add_mass()))
            self.mu = Bounded(
                num("friction μ", 0.3, min=0.01, max=3.0, step=0.01),
                0.01, 3.0, None, refuse, gate, "friction",
            )  # fmt: skip
            b = gui.add_button("Set friction")
            b.on_click(_void(lambda: self.set_friction()))
            self.noise = Bounded(
                num("EMG noise σ", 0.1, min=0.0, max=1.0, step=0.01),
                0.0, 1.0, None, refuse, gate, "EMG noise",
            )  # fmt: skip
            self.noise_dur = Bounded(
                num("EMG noise / dropout duration [s]", 2.0, min=0.001, max=60.0, step=0.1),
                0.001, 60.0, None, refuse, gate, "duration",
            )  # fmt: skip
            b = gui.add_button("EMG noise")
            b.on_click(_void(lambda: self.emg_noise()))
            b = gui.add_button("EMG dropout")
            b.on_click(_void(lambda: self.emg_dropout()))
            self.active = gui.add_markdown("active: –")
        with tabs.add_tab("View"):
            self.camera = gui.add_dropdown("Camera", tuple(CAMERA_PRESETS))
            self.camera.on_update(lambda _: on_camera(self.camera.value))
            self.arrows = gui.add_checkbox("Contact-force arrows", True)
            gui.add_markdown(
                "Arrows: fingertip–object contacts of the replica; length ∝ the engine's "
                "fingertip normal force (3 mm/N)."
            )
        self.message = gui.add_markdown("")

    @property
    def gains(self) -> dict[str, Bounded]:
        """The gain controls of the live controller, by parameter name."""
        return self.hand_panel.gains

    def apply_info(self, info: dict[str, Any]) -> None:
        """A new ``info`` (hand or controller switched): modes, pickers and gains."""
        modes = tuple((info.get("controller") or {}).get("modes") or ())
        if modes and tuple(self.mode.options) != modes:
            default = (info.get("controller") or {}).get("default_mode") or modes[0]
            with self._writing():
                self.mode.options = modes
                self.mode.value = _pick(modes, default)  # type: ignore[misc]
        self.hand_panel.apply_info(info)

    # ------------------------------------------------------------------ helpers
    @contextlib.contextmanager
    def _writing(self) -> Iterator[None]:
        """The console writes controls itself: their callbacks must not send."""
        self._quiet = True
        try:
            yield
        finally:
            self._quiet = False

    def _gate(self) -> bool:
        return not self._quiet

    def _refuse(self, reason: str) -> None:
        self.sender.refused += 1
        self.sender.last_reason = reason
        self.sender.notify("Refused", reason, "warn")

    def _send_emg(self) -> None:
        fds, edc = self.fds.value, self.edc.value
        self.readout.content = emg_readout(fds, edc)
        self.sender.send("emg", {"fds": fds, "edc": edc, "source": "synthetic"})

    def _send_cc(self) -> None:
        fds, edc, clipped = from_cocontraction(self.cc.value, self.diff.value)
        with self._writing():
            self.fds.set_quietly(round(fds, 4))
            self.edc.set_quietly(round(edc, 4))
        note = " (clipped to [0, 1])" if clipped else ""
        self.sender.send("emg", {"fds": fds, "edc": edc, "source": "synthetic"})
        self.readout.content = emg_readout(fds, edc) + note

    def _on_cc_mode(self, _event: Any) -> None:
        cc = bool(self.cc_mode.value)
        self.cc.handle.visible = self.diff.handle.visible = cc
        self.fds.handle.disabled = self.edc.handle.disabled = cc
        if cc:
            with self._writing():
                self.cc.set_quietly(round(self.fds.value + self.edc.value, 4))
                self.diff.set_quietly(round(self.fds.value - self.edc.value, 4))

    def _on_segment(self, event: Any) -> None:
        self.sender.send("arm", {"segment": event.target.value})

    def _send_haptic_gain(self, name: str, value: float) -> None:
        self.sender.send("controller", {"haptic_gains": {name: value}})

    def _on_calibrate(self, _event: Any) -> None:
        self.calibrate_mvc()

    def calibrate_mvc(self) -> bool:
        """Start the engine's 5 s MVC calibration of the EMG processing."""
        return self.sender.send("controller", {"calibrate_emg": True})

    def _on_mode(self, _event: Any) -> None:
        if self._quiet:
            return
        self._mode_touched = time.monotonic()
        self.sender.send("controller", {"mode": self.mode.value})

    def _on_haptics(self, _event: Any) -> None:
        if self._quiet:
            return
        self._haptics_touched = time.monotonic()
        self.sender.send("controller", {"haptics": self.haptics.value})

    def _on_object(self, _event: Any) -> None:
        if self._quiet:
            return
        self._object_touched = time.monotonic()
        self.sender.send("scenario", {"object": self.object.value})

    def push(self, duration: float) -> bool:
        """Send a force disturbance with the panel's magnitude and direction."""
        return self.sender.send(
            "disturbance",
            {
                "kind": "force",
                "magnitude": self.push_mag.value,
                "direction": list(DIRECTIONS[self.push_dir.value]),
                "duration": duration,
            },
        )

    def add_mass(self) -> bool:
        return self.sender.send("disturbance", {"kind": "mass", "add": self.mass.value})

    def set_friction(self) -> bool:
        return self.sender.send("disturbance", {"kind": "friction", "mu": self.mu.value})

    def emg_noise(self) -> bool:
        payload = {"kind": "emg_noise", "std": self.noise.value, "duration": self.noise_dur.value}
        return self.sender.send("disturbance", payload)

    def emg_dropout(self) -> bool:
        payload = {"kind": "emg_dropout", "duration": self.noise_dur.value}
        return self.sender.send("disturbance", payload)

    def start_pick_and_lift(self) -> None:
        """Open the hand and run ``lift_and_hold``; :meth:`on_event` closes the hand during
        the protocol's hold segment."""
        if self.cc_mode.value:
            self.cc_mode.value = False  # type: ignore[misc]  # viser types it read-only
        self.fds.set_quietly(0.0)
        self.edc.set_quietly(0.0)
        self._send_emg()
        if self.sender.send("scenario", {"protocol": "lift_and_hold"}):
            self._pick_stage = "approach"

    def on_event(self, event: dict[str, Any]) -> None:
        """Engine events (render thread): drives the one-click pick-and-lift."""
        if event.get("type") != "phase" or self._pick_stage is None:
            return
        seg, proto = event.get("segment"), event.get("protocol")
        if proto != "lift_and_hold":
            self._pick_stage = None
        elif seg == "hold" and self._pick_stage == "approach":
            self._pick_stage = "hold"
            self.fds.set_quietly(PICK_FDS)
            self._send_emg()
        elif seg is None:
            self._pick_stage = None

    # ------------------------------------------------------------------ engine -> controls
    def sync(self, state: dict[str, Any]) -> None:
        """Mirror values set elsewhere (REST, other tools) into the controls."""
        now = time.monotonic()
        emg = state.get("emg") or {}
        ctrl = state.get("controller") or {}
        slider = emg.get("slider") or [None, None]
        fresh = now - max(self.fds.touched, self.edc.touched, self.cc.touched, self.diff.touched)
        if fresh > TOUCH_HOLD_S and None not in slider:
            f, e = float(slider[0]), float(slider[1])
            if abs(f - self.fds.value) > 1e-6 or abs(e - self.edc.value) > 1e-6:
                with self._writing():
                    self.fds.set_quietly(f)
                    self.edc.set_quietly(e)
                    self.cc.set_quietly(round(f + e, 4))
                    self.diff.set_quietly(round(f - e, 4))
                self.readout.content = emg_readout(f, e)
        req = ctrl.get("requested_mode")
        if (
            req in self.mode.options
            and req != self.mode.value
            and now - self._mode_touched > TOUCH_HOLD_S
        ):
            with self._writing():
                self.mode.value = req  # type: ignore[misc]
        hap = state.get("haptics") or {}
        hmode = hap.get("mode")
        if (
            hmode in self.haptics.options
            and hmode != self.haptics.value
            and now - self._haptics_touched > TOUCH_HOLD_S
        ):
            with self._writing():
                self.haptics.value = hmode  # type: ignore[misc]
        for name, value in (hap.get("gains") or {}).items():
            b = self.haptic_gains.get(name)
            if b is not None and value is not None and now - b.touched > TOUCH_HOLD_S:
                if abs(float(value) - b.value) > 1e-9:
                    with self._writing():
                        b.set_quietly(float(value))
        obj = (state.get("object") or {}).get("name") or "none"
        if (
            obj in self.object.options
            and obj != self.object.value
            and now - self._object_touched > TOUCH_HOLD_S
        ):
            with self._writing():
                self.object.value = obj  # type: ignore[misc]
        src = emg.get("source")
        stale = " — **STALE** (watchdog safe state)" if emg.get("stale") else ""
        if src == "external":
            self.emg_source.content = f"⚡ **External EMG stream in control**{stale}"
        else:
            self.emg_source.content = "EMG source: synthetic (these sliders)"
        self.processed.content = (
            f"processed: FDS {_fmt(emg.get('fds'))} · EDC {_fmt(emg.get('edc'))} · "
            f"K {_fmt(ctrl.get('stiffness'), '.1f')} Nm/rad · mode {ctrl.get('mode')}"
        )
        arm = state.get("arm") or {}
        obj_st = state.get("object") or {}
        flags = [k for k in ("lifted", "dropped", "damaged") if obj_st.get(k)]
        self.phase.content = (
            f"arm: {arm.get('segment') or 'idle'} (protocol {arm.get('protocol')}) · object "
            f"{obj_st.get('name')}: {', '.join(flags) or 'resting'} · grip "
            f"{_fmt(obj_st.get('grip_force'), '.1f')} N"
        )
        dist = state.get("disturbances") or {}
        act = [f"{k}={v}" for k, v in dist.items() if v not in (None, 0, 0.0)]
        self.active.content = "active: " + (", ".join(act) or "none")


def _void(fn: Callable[[], Any]) -> Callable[[Any], None]:
    """A click callback running `fn` and dropping its result."""

    def cb(_event: Any) -> None:
        fn()

    return cb


def _pick(options: tuple[str, ...], want: str) -> str:
    return want if want in options else options[0]


def _fmt(x: Any, fmt: str = ".2f") -> str:
    return "–" if x is None else format(float(x), fmt)
