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
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from controllers.declaration import ControllerSpec, DeclarationError
from controllers.disturbance import load_disturbance
from controllers.errors import ParameterError
from controllers.haptics import HapticsChain
from controllers.interfaces import Intent
from controllers.registry import get_controller
from server.disturbances import ObjectDisturbances
from server.emg_input import EmgInput, WatchdogConfig
from sim.adapters import actuator_limits, control_frame
from sim.control_loop import control_step
from sim.errors import ConfigError
from sim.hands import DEFAULT_HAND, HandEntry, get_hand
from sim.plant import Plant
from sim.scene import SceneConfig
from wire.commands import (
    PROTOCOLS,
    ArmCommand,
    Command,
    CommandError,
    ControllerCommand,
    DisturbanceCommand,
    EmgActivations,
    EmgBlock,
    EmgChannels,
    EmgDropoutDisturbance,
    EmgNoiseDisturbance,
    ForceDisturbance,
    FrictionDisturbance,
    IntentCommand,
    MassDisturbance,
    ResetCommand,
    ScenarioCommand,
)
from wire.protocol import SCHEMA

#: Joint speed above which the physics counts as diverged [rad/s or m/s].
MAX_QVEL = 1.0e3
#: Object speed relative to the palm that counts as slip while the hand grips it [m/s]
#: (event ``slip``; it ends below half of it).
SLIP_SPEED = 0.03
#: Grip force above which the hand counts as holding the object [N].
SLIP_GRIP = 1.0
#: Tick phases (seq mod 10) of the 100 Hz checks: object flags and slip, MuJoCo warnings.
#: Kept off the engine's publishing phases (server/engine.py PHASES) to flatten the tick cost.
FLAGS_PHASE = 3
WARNINGS_PHASE = 8
#: Default mode of the SoftHand's teleimpedance controller (each controller declares its own).
DEFAULT_MODE = "teleimpedance"


def _f(x: Any, nd: int = 6) -> float | None:
    """JSON float (rounded), None if not finite."""
    v = float(x)
    return round(v, nd) if math.isfinite(v) else None


def _fl(xs: Any, nd: int = 6) -> list[float | None]:
    return [_f(x, nd) for x in np.ravel(xs)]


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
        self.controller: Any = spec.build(self.limits, model, self.control_dt)
        self.haptics = HapticsChain(physics_dt=self.plant.dt, control_dt=self.control_dt)
        self._warn0 = self._bad_warnings()
        m = self.plant.model
        self._palm_id = m.body("hand_palm").id
        self._obj_id = m.body("object").id if self.plant.monitor.spec is not None else -1

    def _disturbance_model(self) -> Any:
        """The identified hand disturbance model (001 eq 9) of sim/experiments, if present."""
        path = self.disturbance_model
        if path is None or not path.is_file():
            return None
        return load_disturbance(path)

    def _reset_runtime(self) -> None:
        self._protocol: list[tuple[str, dict[str, float]]] = []
        self.protocol_name = "none"
        self._mode = self.controller_spec.default_mode
        if getattr(self, "_safe_mode_active", False):
            self.controller.watchdog_leave()  # restore what the watchdog raised
        self._safe_mode_active = False
        self._safe_reached = False
        self._slipping = False
        self._segment: str | None = None
        self._flags = (False, False, False)
        self._current_cmd = np.zeros(len(self.plant.motors))
        self._intent: Intent | None = None
        self._telemetry: dict[str, Any] = {}
        self._haptics_out: Any = None
        self._last_emg_stamp: float | None = None
        self.controller.set_mode(self._mode)
        self.controller.reset(self._frame())

    def _bad_warnings(self) -> int:
        w = self.plant.data.warning
        return int(
            w[mujoco.mjtWarning.mjWARN_BADQACC].number + w[mujoco.mjtWarning.mjWARN_BADQPOS].number
        )

    def event(self, kind: str, /, **fields: Any) -> None:
        """Queue an event for the bus (drained by the engine with :meth:`pop_events`)."""
        self.events.append({"schema": SCHEMA, "type": kind, "t": _f(self.plant.time), **fields})

    def pop_events(self) -> list[dict[str, Any]]:
        out, self.events = self.events, []
        return out

    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return self.plant.time

    # ------------------------------------------------------------------ commands
    def apply(self, cmd: Command) -> None:
        """Apply one validated command between ticks.

        Raises:
            CommandError: the command is valid but cannot be applied now (the message says why).
        """
        try:
            self._apply(cmd)
        except (ConfigError, ValueError) as exc:
            if isinstance(exc, CommandError):
                raise
            name = type(cmd).__name__.removesuffix("Command").lower()
            raise CommandError(name, "", str(exc)) from None

    def _apply(self, cmd: Command) -> None:
        t = self.plant.time
        if isinstance(cmd, EmgActivations):
            if cmd.source == "synthetic":
                self.emg.set_slider(cmd.fds, cmd.edc)
            else:
                self.emg.external_activations(cmd.fds, cmd.edc, t, cmd.stamp)
        elif isinstance(cmd, EmgChannels):
            self._apply_channels(cmd)
        elif isinstance(cmd, EmgBlock):
            raw = np.array([cmd.fds, cmd.edc], dtype=float)
            self.emg.external_block(raw, t, cmd.stamp)
        elif isinstance(cmd, ControllerCommand):
            self._apply_controller(cmd)
        elif isinstance(cmd, DisturbanceCommand):
            self._apply_disturbance(cmd)
        elif isinstance(cmd, ScenarioCommand):
            self._apply_scenario(cmd)
        elif isinstance(cmd, ArmCommand):
            self._protocol = []
            self.protocol_name = "none"
            self.plant.start_segment(cmd.segment, **cmd.params)
        elif isinstance(cmd, ResetCommand):
            self.reset("command")
        elif isinstance(cmd, IntentCommand):
            self._apply_intent(cmd)
        else:  # pragma: no cover - the schema has no other types
            raise CommandError("unknown", "", f"unsupported command {type(cmd).__name__}")

    def _apply_channels(self, cmd: EmgChannels) -> None:
        """Named EMG channels, each one the live controller reads (else nothing changes)."""
        known = self.controller_spec.emg_channels
        for name in cmd.channels:
            if name not in known:
                raise CommandError(
                    "emg",
                    f"channels.{name}",
                    f"controller {self.controller_spec.name} reads channels {list(known)}",
                )
        if cmd.source == "synthetic":
            ch = cmd.channels
            extra = {k: v for k, v in ch.items() if k not in ("fds", "edc")}
            self.emg.set_slider(ch.get("fds", 0.0), ch.get("edc", 0.0), extra)
        else:
            self.emg.external_channels(cmd.channels, self.plant.time, cmd.stamp)

    def _apply_intent(self, cmd: IntentCommand) -> None:
        spec = self.controller_spec
        if "intent" not in spec.inputs:
            raise CommandError(
                "intent",
                "action",
                f"controller {spec.name} reads no intent (inputs {list(spec.inputs)})",
            )
        self._intent = Intent(cmd.action, cmd.grasp, self.plant.time)
        self.event("intent", action=cmd.action, grasp=cmd.grasp)

    def _check_controller(self, cmd: ControllerCommand) -> None:
        """Mode, parameters and motor references against the live controller and hand;
        CommandError naming the field and its range (nothing has changed yet)."""
        spec = self.controller_spec
        try:
            if cmd.mode is not None:
                spec.check_mode(cmd.mode)
            spec.check_params(cmd.params or {})
        except DeclarationError as exc:
            raise CommandError("controller", exc.field, exc.reason) from None
        n = self.limits.n_motors
        lo_hi = self.limits.angle_range
        for i, r in enumerate(cmd.references or ()):
            if r.motor >= n:
                raise CommandError(
                    "controller",
                    f"references.{i}.motor",
                    f"must be in [0, {n - 1}] (hand {self.hand.name} has {n} motors), "
                    f"got {r.motor}",
                )
            lo, hi = (float(v) for v in lo_hi[r.motor])
            if r.q is not None and not lo <= r.q <= hi:
                raise CommandError(
                    "controller",
                    f"references.{i}.q",
                    f"must be in [{lo}, {hi}] rad (motor {r.motor}), got {r.q}",
                )

    def _apply_controller(self, cmd: ControllerCommand) -> None:
        self._check_controller(cmd)
        c = self.controller
        if cmd.params:
            try:
                c.set_params(None, **cmd.params)
            except ParameterError as exc:  # a combination the declaration cannot express
                raise CommandError("controller", "params", str(exc)) from None
        for r in cmd.references or ():
            c.set_reference(r.q, r.motor)
        if cmd.mode is not None:
            self._mode = cmd.mode
            if not self._safe_mode_active:
                c.set_mode(cmd.mode)
            self.event("mode", mode=cmd.mode)
        if cmd.calibrate_emg:
            self.emg.start_calibration()
            self.event("emg_calibration", seconds=5.0)
        if cmd.haptics is not None:
            self.haptics.set_mode(cmd.haptics)
        if cmd.haptic_gains is not None:
            self._apply_haptic_gains(cmd.haptic_gains)

    def _apply_haptic_gains(self, g: Any) -> None:
        p = self.haptics.params
        vibro = p.vibro
        if g.vibro_gain is not None:
            vibro = dataclasses.replace(vibro, gain=g.vibro_gain)
        if g.vibro_amplification is not None:
            vibro = dataclasses.replace(vibro, amplification=g.vibro_amplification)
        cuff = p.cuff if g.cuff_gain is None else dataclasses.replace(p.cuff, a_cuff=g.cuff_gain)
        try:
            self.haptics.set_params(dataclasses.replace(p, vibro=vibro, cuff=cuff))
        except ParameterError as exc:
            raise CommandError("controller", "haptic_gains", str(exc)) from None
        self.event("haptic_gains", **self.haptic_gains())

    def haptic_gains(self) -> dict[str, float]:
        """Current haptic gains (names of wire.commands.HapticGains)."""
        p = self.haptics.params
        return {
            "vibro_gain": p.vibro.gain,
            "vibro_amplification": p.vibro.amplification,
            "cuff_gain": p.cuff.a_cuff,
        }

    def _apply_disturbance(self, cmd: DisturbanceCommand) -> None:
        d = cmd.disturbance
        t = self.plant.time
        if isinstance(d, ForceDisturbance):
            self.disturbances.apply_force(d.magnitude, np.array(d.direction), d.duration)
        elif isinstance(d, MassDisturbance):
            self.disturbances.add_mass(d.add)
        elif isinstance(d, FrictionDisturbance):
            self.disturbances.set_friction(d.mu)
        elif isinstance(d, EmgNoiseDisturbance):
            self.emg.add_noise(d.std, t, d.duration)
        elif isinstance(d, EmgDropoutDisturbance):
            self.emg.dropout(t, d.duration)
        self.event("disturbance", **d.model_dump(exclude={"id"}))

    def _apply_scenario(self, cmd: ScenarioCommand) -> None:
        if cmd.hand is not None or cmd.controller is not None:
            hand = cmd.hand or self.hand.name
            controller = cmd.controller or (None if cmd.hand else self.controller_spec.name)
            old = (self.hand, self.controller_spec, self.disturbance_model)
            try:
                self._select(hand, controller)
            except (ConfigError, ParameterError) as exc:
                self.hand, self.controller_spec, self.disturbance_model = old
                raise CommandError("scenario", "controller", str(exc)) from None
            obj = self.object_name if cmd.object is None else cmd.object
            name = None if obj in (None, "none") else obj
            self.event("scenario_loading", object=obj or "none", hand=hand)
            self._build(name)
            self.emg.clear_disturbances()
            self._reset_runtime()
            self.event(
                "hand_changed",
                hand=self.hand.name,
                controller=self.controller_spec.name,
                motors=list(self.hand.motor_names),
            )
            self.event("scenario_loaded", object=obj or "none")
        elif cmd.object is not None:
            name = None if cmd.object == "none" else cmd.object
            self.event("scenario_loading", object=cmd.object)
            self._build(name)
            self.emg.clear_disturbances()
            self._reset_runtime()
            self.event("scenario_loaded", object=cmd.object)
        if cmd.protocol is not None:
            self._protocol = list(PROTOCOLS[cmd.protocol])
            self.protocol_name = cmd.protocol
            if self._protocol:
                seg, params = self._protocol.pop(0)
                self.plant.start_segment(seg, **params)
            self.event("protocol", name=cmd.protocol)

    def reset(self, reason: str) -> None:
        """Reset plant, controller, haptics and disturbances; the object stays."""
        self.disturbances.restore()
        self.plant.reset()
        self.emg.clear_disturbances()
        self.haptics.reset()
        self._warn0 = self._bad_warnings()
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
        self._watchdog_mode(emg.stale)
        step = control_step(plant, self.controller, emg.channels, self._intent)
        frame = step.frame
        if step.fault is not None:
            self.event("controller_fault", reason=step.fault)
        self._current_cmd = step.applied
        self._telemetry = dict(self.controller.telemetry())
        self.disturbances.step()
        plant.step(plant.substeps)
        self._protocol_step()
        self._haptics_step(frame)
        self._watch_flags()
        self.seq += 1
        self._check_divergence()

    def _watchdog_mode(self, stale: bool) -> None:
        """Enter/leave the watchdog's safe state on the stale flag's edges."""
        if stale and not self._safe_mode_active:
            self._safe_mode_active = True
            # the controller's declared safe action (controllers/declaration.py safe_action)
            self.controller.watchdog_enter(self.watchdog.action, self.watchdog.ramp)
            self.event("emg_stale", action=self.watchdog.action)
        elif not stale and self._safe_mode_active:
            self._safe_mode_active = False
            self._safe_reached = False
            self.controller.watchdog_leave()
            self.controller.set_mode(self._mode)
            self.event("emg_fresh")
        elif stale and not self._safe_reached:
            safe = self.controller.watchdog_safe()
            if safe is not None:
                self._safe_reached = True
                age = self.emg.sample_age(self.plant.time)
                shown = {k: _f(v) for k, v in safe.items()}
                self.event("emg_safe", since_last_sample_s=_f(age), **shown)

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
            name, params = self._protocol.pop(0)
            self.plant.start_segment(name, **params)
            seg = self.plant.segment_active
        if seg != self._segment:
            self._segment = seg
            self.event("phase", segment=seg, protocol=self.protocol_name)

    def _watch_flags(self) -> None:
        if self.seq % 10 != FLAGS_PHASE:
            return
        self._watch_slip()
        st = self.plant.object_status()
        flags = (st.lifted, st.dropped, st.damaged)
        for name, old, new in zip(
            ("lifted", "dropped", "damaged"), self._flags, flags, strict=True
        ):
            if new and not old:
                self.event(f"object_{name}", object=st.name)
        self._flags = flags

    def _watch_slip(self) -> None:
        """Ground-truth slip events: the gripped object moves relative to the palm."""
        p = self.plant
        if p.monitor.spec is None:
            return
        m, d = p.model, p.data
        if p.monitor.grip_force < SLIP_GRIP:
            speed = 0.0
        else:
            v = np.zeros(6)
            w = np.zeros(6)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, self._obj_id, v, 0)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, self._palm_id, w, 0)
            speed = float(np.linalg.norm(v[3:] - w[3:]))
        if not self._slipping and speed > SLIP_SPEED:
            self._slipping = True
            self.event("slip", speed=_f(speed, 4), grip_force=_f(p.monitor.grip_force, 3))
        elif self._slipping and speed < 0.5 * SLIP_SPEED:
            self._slipping = False
            self.event("slip_end")

    def _check_divergence(self) -> None:
        """NaN/huge velocities every tick, MuJoCo's bad-qacc/qpos warnings every 10 ticks
        (MuJoCo resets the data itself on those; we reset the scenario)."""
        d = self.plant.data
        vmax = float(np.abs(d.qvel).max())
        bad = not vmax <= MAX_QVEL  # also catches NaN
        warn = self._warn0
        if not bad and self.seq % 10 == WARNINGS_PHASE:
            warn = self._bad_warnings()
            bad = warn != self._warn0
        if bad:
            warn = self._bad_warnings()
            self.event("diverged", warnings=warn - self._warn0)
            self.reset("physics diverged")

    # ------------------------------------------------------------------ state
    def snapshot(self) -> dict[str, Any]:
        """The ``state`` message (docs/protocol.md); timing fields are added by the engine."""
        p = self.plant
        truth = p.truth()
        st = p.object_status()
        emg = self.emg.last
        tel = self._telemetry
        h = self._haptics_out
        cuff: dict[str, float | None] = {"force": None, "pressure": None, "current": None}
        vibro: list[float | None] = [None] * 4
        electro = None
        if h is not None:
            cuff = {
                "force": _f(h.cuff_force),
                "pressure": _f(h.cuff_pressure),
                "current": _f(h.cuff_current),
            }
            vibro = _fl(h.vibro_rms)
            electro = {
                "frequency": _f(h.electro_frequency),
                "grade": h.electro_grade,
                "current": _f(h.electro_current * 1e3, 3),
            }
        mode = tel.get("mode") if tel else None
        return {
            "schema": SCHEMA,
            "t": _f(p.time),
            "seq": self.seq,
            "controller": {
                "name": getattr(self.controller, "name", None),
                "mode": mode,
                "requested_mode": self._mode,
                "stiffness": _f(tel["stiffness"]) if "stiffness" in tel else None,
                "synergy_ref": _f(tel["synergy_ref"]) if "synergy_ref" in tel else None,
                "telemetry": {k: v for k, v in tel.items() if k not in ("mode",)},
            },
            "emg": {
                "fds": _f(emg.fds),
                "edc": _f(emg.edc),
                "channels": {k: _f(v) for k, v in emg.channels.items()},
                "source": emg.source,
                "stale": emg.stale,
                "slider": list(self.emg.slider),
            },
            "hand": self.hand.name,
            "motor": {
                "q": _fl(truth.motor_angle),
                "current": _fl(truth.motor_current),
                "current_cmd": _fl(self._current_cmd),
                "tendon_tension": _fl(truth.tendon_tension),
            },
            "observer": {
                "tau_int": _f(tel["tau_int"]) if "tau_int" in tel else None,
                "tau_int_true": self._tau_int_true(truth),
            },
            "haptics": {
                "mode": self.haptics.params.mode,
                "gains": self.haptic_gains(),
                "cuff": cuff,
                "vibro": {"volts": vibro},
                "electro": electro,
            },
            "object": {
                "name": st.name if p.monitor.spec is not None else None,
                "height": _f(st.height),
                "lifted": st.lifted,
                "dropped": st.dropped,
                "damaged": st.damaged,
                "grip_force": _f(truth.object_grip_force),
                "tip_forces": {k: _f(v) for k, v in truth.tip_normal_force.items()},
                "peak_grip_force": _f(st.peak_grip_force),
            },
            "arm": {"segment": p.segment_active, "protocol": self.protocol_name},
            "disturbances": self.disturbances.active(),
            "resets": self.resets,
        }

    @staticmethod
    def _tau_int_true(truth: Any) -> float | None:
        val = getattr(truth, "interaction_torque", getattr(truth, "tau_int", None))
        if val is None:
            return None
        return _f(np.ravel(val)[0])

    def vibro_block(self) -> np.ndarray | None:
        """Vibrotactile drive of this tick (4, n_substeps) [V], or None without haptics."""
        if self._haptics_out is None:
            return None
        return np.asarray(self._haptics_out.vibro_voltage)

    def cuff(self) -> dict[str, Any]:
        """The ``haptics/cuff`` message body (without schema/seq)."""
        h = self._haptics_out
        if h is None:
            return {"force": None, "pressure": None, "current": None}
        return {
            "force": _f(h.cuff_force),
            "pressure": _f(h.cuff_pressure),
            "current": _f(h.cuff_current),
        }

    def viz(self) -> dict[str, Any]:
        """The ``viz`` message body: generalised positions for a kinematic replica."""
        return {"qpos": _fl(self.plant.data.qpos, 6)}

    @property
    def emg_stamp(self) -> float | None:
        """Stamp of the newest external EMG sample applied in the last tick (consumed)."""
        s, self._last_emg_stamp = self._last_emg_stamp, None
        return s
