"""One simulation session, unpaced: plant + EMG input + hand controller + haptics.

The data flow of one control tick (:meth:`Session.tick`)::

    EMG (synthetic sliders | external stream, watchdog) -> activations, discrete intent
      -> sim.control_loop.control_step: ControlFrame -> HandController.tick -> motor
         currents (each clipped to its motor's limit)
      -> object disturbances -> plant physics (2 x 0.5 ms) -> haptics chain

The hand comes from the hand registry (``sim/hands``) and the controller from the controller
registry (``controllers/registry.py``, built with that hand's motor constants); mode and
parameter commands are checked against the live controller's declaration.

Commands are applied between ticks by :meth:`Session.apply` with already-validated command
objects (``wire/commands.py``); runtime failures raise :class:`CommandError`. Both the
real-time engine (``server/engine.py``) and the unpaced ``teleimpedance run`` drive a session;
for a given seed and command sequence it is deterministic. :meth:`snapshot` builds the
``state`` message of docs/protocol.md. Only the thread that ticks may call any method.

This file is the set-up and the tick; the rest of the session lives by concept:
``server/command_dispatch.py`` (command -> change), ``server/watchdog_policy.py`` (the EMG
watchdog's safe action), ``sim/watchers.py`` (slip, object flags and divergence read from
``MjData``), ``server/state_builder.py`` (the ``state``, ``haptics/cuff`` and ``viz`` bodies).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from controllers.declaration import INTENT_INPUT, ControllerSpec, DeclarationError
from controllers.disturbance import load_disturbance
from controllers.errors import ParameterError
from controllers.haptics import HapticsChain
from controllers.interfaces import Intent
from controllers.registry import get_controller
from server.command_dispatch import apply_command
from server.disturbances import ObjectDisturbances
from server.emg_input import EmgInput, WatchdogConfig
from server.friction_run import PROTOCOL as FRICTION_PROTOCOL
from server.friction_run import FrictionRun
from server.state_builder import cuff_body, json_float, state_body, viz_body
from server.watchdog_policy import WatchdogPolicy
from sim.adapters import actuator_limits, control_frame
from sim.control_loop import control_step
from sim.errors import ConfigError
from sim.hands import DEFAULT_HAND, HandEntry, get_hand
from sim.plant import Plant
from sim.scene import SceneConfig
from sim.watchers import DivergenceWatcher, ObjectFlagsWatcher, SlipWatcher
from wire.commands import PROTOCOL_INTENTS, Command, CommandError
from wire.protocol import SCHEMA

#: Tick phases (seq mod 10) of the 100 Hz checks: object flags and slip, MuJoCo warnings.
#: Kept off the engine's publishing phases (server/engine_loop.py PHASES) to flatten the tick cost.
FLAGS_PHASE = 3
WARNINGS_PHASE = 8
#: Default mode of the SoftHand's teleimpedance controller (each controller declares its own).
DEFAULT_MODE = "teleimpedance"


def sensed_grasp_force(frame: Any) -> float:
    """Grasp force the hand's sensors measure [N]: the force magnitudes of the fingertip F/T
    sensors (the SoftHand's thumb and middle), summed; what drives the electrotactile channel
    (a real device has no ground truth)."""
    total = 0.0
    for f in frame.tip_force.values():
        total += math.sqrt(float(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]))
    return total


class Session:
    """Plant, operator input, controller and haptics of one console session.

    Args:
        object_name: Initial library object (None: empty table).
        seed: Seed of sensor noise, synthetic EMG and noise disturbances.
        watchdog: EMG watchdog configuration.
        clock: Wall clock [s] for the watchdog (real-time engine: ``time.monotonic``); None
            uses the simulation time (unpaced runs).
        disturbance_model: JSON file of the identified hand disturbance model used for the
            controller's feed-forward and observer (``"default"``: the hand's own,
            ``sim/hands``; None: no model).
        hand: Registered hand (``sim.hands.hand_names()``).
        controller: Registered controller (``controllers.registry``); None: the hand's
            default controller.

    Raises:
        ConfigError: unknown hand; ParameterError: unknown controller or one that cannot
            drive the hand.
    """

    def __init__(
        self,
        object_name: str | None = "mug",
        seed: int = 0,
        watchdog: WatchdogConfig | None = None,
        clock: Callable[[], float] | None = None,
        disturbance_model: str | Path | None = "default",
        hand: str = DEFAULT_HAND,
        controller: str | None = None,
    ) -> None:
        self.seed = seed
        self._disturbance_arg = disturbance_model
        self.watchdog = watchdog or WatchdogConfig()
        self.safety = WatchdogPolicy(self.watchdog)
        self.events: list[dict[str, Any]] = []
        self._select(hand, controller)
        self._build(object_name)
        self.emg = EmgInput(1.0 / self.plant.dt, self.control_dt, seed, self.watchdog, clock)
        self.seq = 0
        self.resets = 0
        self._reset_runtime()

    # ------------------------------------------------------------------ set-up
    def _select(self, hand: str, controller: str | None) -> None:
        """Choose hand and controller (validated; nothing is built yet)."""
        entry: HandEntry = get_hand(hand)
        spec: ControllerSpec = get_controller(controller or entry.default_controller)
        spec.check_motors(len(entry.spec.actuation))
        spec.check_sensors(entry.provides, entry.name)
        self.hand, self.controller_spec = entry, spec
        d = self._disturbance_arg
        if d == "default":
            d = entry.disturbance_model
        self.disturbance_model = None if d is None else Path(d)

    def _build(self, object_name: str | None) -> None:
        h = self.hand
        self.plant = Plant(
            SceneConfig(object_name=object_name, seed=self.seed, hand=h.spec, grasps=h.grasps)
        )
        self.control_dt = self.plant.dt * self.plant.substeps
        self.object_name = object_name
        self.disturbances = ObjectDisturbances(self.plant)
        self.limits = actuator_limits(self.plant)
        spec = self.controller_spec
        model = self._disturbance_model() if spec.uses_disturbance_model else None
        ctl: Any = spec.build(self.limits, model, self.control_dt)
        hand_params = h.controller_params.get(spec.name)
        if hand_params:  # the hand's geometry (HandEntry.controller_params), range-checked
            ctl.set_params(**hand_params)
        self.controller: Any = ctl
        self.haptics = self._haptics_chain(getattr(self, "haptics", None))
        self.divergence = DivergenceWatcher(self.plant)
        self.slip = SlipWatcher(self.plant)
        self.object_flags = ObjectFlagsWatcher(self.plant)

    def _haptics_chain(self, old: HapticsChain | None) -> HapticsChain:
        """A new haptics chain for the plant just built, keeping the user's haptic mode and
        gains of `old` (a scenario change must not reset them silently); defaults when there
        is none or the old parameters do not fit the new plant's rates."""
        dt, ctrl = self.plant.dt, self.control_dt
        if old is not None:
            try:
                return HapticsChain(physics_dt=dt, control_dt=ctrl, params=old.params)
            except ParameterError:
                pass
        return HapticsChain(physics_dt=dt, control_dt=ctrl)

    def _disturbance_model(self) -> Any:
        """The identified hand disturbance model (001 eq 9) stored with the hand (sim/hands)."""
        path = self.disturbance_model
        if path is None or not path.is_file():
            return None
        return load_disturbance(path)

    def _reset_runtime(self) -> None:
        self._protocol: list[tuple[str, dict[str, float]]] = []
        self._protocol_index = 0
        self.protocol_name = "none"
        self._mode = self.controller_spec.default_mode
        self.safety.reset(self.controller)
        self.slip.reset()
        self._segment: str | None = None
        self.object_flags.reset()
        self._current_cmd = np.zeros(len(self.plant.motors))
        self._intent: Intent | None = None
        self._telemetry: dict[str, Any] = {}
        self._haptics_out: Any = None
        self._last_emg_stamp: float | None = None
        self.controller.set_mode(self._mode)
        self.controller.reset(self._frame())
        self.refresh_params()
        #: Timed disturbances in effect at the last 100 Hz check (kind -> remaining [s]).
        self._timed: set[str] = set()
        self._emg_calibrating: str | None = None
        #: The running ``friction`` protocol's estimator (server/friction_run.py) and the
        #: last ``friction_estimate`` body (``state.friction``; None before any run).
        self.friction_run: FrictionRun | None = None
        self.friction: dict[str, Any] | None = None

    def refresh_params(self) -> dict[str, float | str | bool]:
        """Re-read the live controller's parameter values (``state.controller.params``) after
        a change; returns them. While the watchdog holds raised rates (teleimpedance's
        ``k_rate``/``safe_time``), the operator's values it restores are shown."""
        values = self.controller_spec.param_values(self.controller)
        saved = getattr(self.controller, "_watchdog_saved", None)
        if isinstance(saved, dict):
            values.update({k: float(v) for k, v in saved.items() if k in values})
        self.controller_params = values
        return values

    def disturbances_in_effect(self) -> list[dict[str, float | str | None]]:
        """Every disturbance in effect (``state.disturbances.active``): the object's (timed
        force; added mass, friction until reset) and the EMG's (timed noise, dropout)."""
        return self.disturbances.in_effect() + self.emg.in_effect(self.plant.time)

    def event(self, kind: str, /, **fields: Any) -> None:
        """Queue an event for the bus (drained by the engine with :meth:`pop_events`)."""
        self.events.append(
            {"schema": SCHEMA, "type": kind, "t": json_float(self.plant.time), **fields}
        )

    def pop_events(self) -> list[dict[str, Any]]:
        out, self.events = self.events, []
        return out

    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return self.plant.time

    # ------------------------------------------------------------------ commands
    def apply(self, cmd: Command) -> None:
        """Apply one validated command between ticks (server/command_dispatch.py).

        Raises:
            CommandError: the command is valid but cannot be applied now (the message says why).
        """
        try:
            apply_command(self, cmd)
        except (ConfigError, ValueError) as exc:
            if isinstance(exc, CommandError):
                raise
            name = type(cmd).__name__.removesuffix("Command").lower()
            raise CommandError(name, "", str(exc)) from None

    def haptic_gains(self) -> dict[str, float]:
        """Current haptic gains (names of wire.commands.HapticGains)."""
        p = self.haptics.params
        return {
            "vibro_gain": p.vibro.gain,
            "vibro_amplification": p.vibro.amplification,
            "cuff_gain": p.cuff.a_cuff,
        }

    def reset(self, reason: str) -> None:
        """Reset plant, controller, haptics and disturbances; the object stays."""
        self.disturbances.restore()
        self.plant.reset()
        self.emg.clear_disturbances()
        self.haptics.reset()
        self.divergence.rebase()
        self._reset_runtime()
        self.resets += 1
        self.event("reset", reason=reason)

    # ------------------------------------------------------------------ tick
    def _frame(self) -> Any:
        emg = self.emg.last
        return control_frame(self.plant, self.plant.read_sensors(), emg.channels, self._intent)

    def tick(self) -> None:
        """Advance one control period (``substeps`` physics steps)."""
        plant = self.plant
        emg = self.emg.update(plant.time)
        if emg.stamp is not None:
            self._last_emg_stamp = emg.stamp
        for kind, fields in self.safety.update(
            emg.stale, self.controller, self._mode, lambda: self.emg.sample_age(plant.time)
        ):
            self.event(kind, **fields)
            self.refresh_params()  # the watchdog swaps rates in and out
        step = control_step(plant, self.controller, emg.channels, self._intent)
        frame = step.frame
        if step.fault is not None:
            self.event("controller_fault", reason=step.fault)
        self._current_cmd = step.applied
        self._telemetry = dict(self.controller.telemetry())
        self.disturbances.step()
        plant.step(plant.substeps)
        self._protocol_step()
        if self.friction_run is not None:
            self._friction_step(self.friction_run, frame)
        self._haptics_step(frame)
        self._watch_flags()
        self.seq += 1
        self._check_divergence()

    def _haptics_step(self, frame: Any) -> None:
        tau_int = float(self._telemetry.get("tau_int", 0.0) or 0.0)
        acc = frame.accel[:4, :, 0]
        if acc.shape[0] < 4:  # a hand with fewer accelerometers: silent motors
            acc = np.vstack([acc, np.zeros((4 - acc.shape[0], acc.shape[1]))])
        self.haptics.update(tau_int, sensed_grasp_force(frame), acc)
        self._haptics_out = self.haptics.outputs()

    def _protocol_step(self) -> None:
        seg = self.plant.segment_active
        if seg is None and self._protocol:
            self.next_protocol_step()
            seg = self.plant.segment_active
        if seg != self._segment:
            self._segment = seg
            self.event("phase", segment=seg, protocol=self.protocol_name)

    def _friction_step(self, run: FrictionRun, frame: Any) -> None:
        """Feed the running ``friction`` protocol's estimator `run`; at the protocol's end
        emit its ``friction_estimate`` (dropped unread if another protocol or arm command
        replaced it)."""
        if self.protocol_name != FRICTION_PROTOCOL:
            self.friction_run = None
            return
        run.update(self.plant, frame.tip_contact)
        if self.plant.segment_active is None and not self._protocol:
            self.friction_run = None
            self.friction_estimate(run.result(self.plant))

    def friction_estimate(self, body: dict[str, Any]) -> None:
        """Publish a ``friction_estimate`` event and keep it as ``state.friction``; a live
        controller that declares ``mu_t`` (the slip reflex's slippage index) takes the
        estimate as its parameter (000 §III-B1: the Slide phase's peak "assumed as the
        object's friction coefficient"; event ``controller_params``), and ``mu_r`` too when
        the protocol twisted the contact (``rotational``: the twist's peak |tau|/|F_n|). A
        value outside the declared range is not applied (the operator's stays)."""
        self.friction = body
        self.event("friction_estimate", **body)
        changes: dict[str, float] = {}
        for name in ("mu_t", "mu_r"):
            value = body.get(name)
            if name == "mu_r" and not body.get("rotational"):
                continue
            if value is None or name not in self.controller_params:
                continue
            try:
                self.controller_spec.check_params({name: value})
            except (DeclarationError, ParameterError):
                continue
            changes[name] = value
        if not changes:
            return
        try:
            self.controller.set_params(None, **changes)
        except (DeclarationError, ParameterError):
            return
        self.event("controller_params", params=dict(self.refresh_params()))

    def next_protocol_step(self) -> None:
        """Start the protocol's next segment and send the intent that step carries
        (``wire.commands.PROTOCOL_INTENTS``; only to a controller that reads intents)."""
        name, params = self._protocol.pop(0)
        action = PROTOCOL_INTENTS.get(self.protocol_name, {}).get(self._protocol_index)
        self._protocol_index += 1
        self.plant.start_segment(name, **params)
        if action is not None and INTENT_INPUT in self.controller_spec.inputs:
            self.send_intent(action, None, protocol=self.protocol_name)

    def send_intent(self, action: str, grasp: str | None, **extra: Any) -> None:
        """Hand the controller a discrete intent (stamped now) and emit event ``intent``
        {action, grasp, **extra}; CommandError naming ``action`` if the live controller reads
        no intent (nothing changes). The one path of ``cmd/intent`` and of the protocol steps."""
        spec = self.controller_spec
        if INTENT_INPUT not in spec.inputs:
            raise CommandError(
                "intent",
                "action",
                f"controller {spec.name} reads no intent (inputs {list(spec.inputs)})",
            )
        self._intent = Intent(action, grasp, self.plant.time)
        self.event("intent", action=action, grasp=grasp, **extra)

    def _watch_flags(self) -> None:
        """Slip and object flags (sim/watchers.py), every 10 ticks at :data:`FLAGS_PHASE`."""
        if self.seq % 10 != FLAGS_PHASE:
            return
        edge = self.slip.update()
        if edge is not None and edge.slipping:
            self.event(
                "slip", speed=json_float(edge.speed, 4), grip_force=json_float(edge.grip_force, 3)
            )
        elif edge is not None:
            self.event("slip_end")
        name, risen = self.object_flags.update()
        for flag in risen:
            self.event(f"object_{flag}", object=name)
        cal = self.emg.take_calibrated()
        if cal is not None:
            (fds, edc), source = cal
            self.event(
                "emg_calibrated",
                scale={"fds": json_float(fds), "edc": json_float(edc)},
                source=source,
            )
        timed = {d["kind"] for d in self.disturbances_in_effect() if d["remaining_s"] is not None}
        for kind in sorted(self._timed - timed):
            self.event("disturbance_end", kind=kind)
        self._timed = {str(k) for k in timed}

    def _check_divergence(self) -> None:
        """NaN/huge velocities every tick, MuJoCo's bad-qacc/qpos warnings every 10 ticks at
        :data:`WARNINGS_PHASE` (sim/watchers.py; MuJoCo resets the data itself on those; we
        reset the scenario)."""
        warnings = self.divergence.check(self.seq % 10 == WARNINGS_PHASE)
        if warnings is not None:
            self.event("diverged", warnings=warnings)
            self.reset("physics diverged")

    # ------------------------------------------------------------------ state
    def snapshot(self) -> dict[str, Any]:
        """The ``state`` message (docs/protocol.md, server/state_builder.py); timing fields are
        added by the engine."""
        return state_body(self)

    def vibro_block(self) -> np.ndarray | None:
        """Vibrotactile drive of this tick (4, n_substeps) [V], or None without haptics."""
        if self._haptics_out is None:
            return None
        return np.asarray(self._haptics_out.vibro_voltage)

    def cuff(self) -> dict[str, Any]:
        """The ``haptics/cuff`` message body (without schema/seq)."""
        return cuff_body(self._haptics_out)

    def viz(self) -> dict[str, Any]:
        """The ``viz`` message body: generalised positions for a kinematic replica."""
        return viz_body(self)

    @property
    def emg_stamp(self) -> float | None:
        """Stamp of the newest external EMG sample applied in the last tick (consumed)."""
        s, self._last_emg_stamp = self._last_emg_stamp, None
        return s
