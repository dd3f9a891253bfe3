"""One simulation session, unpaced: plant + EMG input + hand controller + haptics.

The data flow of one control tick (:meth:`Session.tick`)::

    EMG (synthetic sliders | external stream, watchdog) -> activations
      -> ControlFrame (sim/adapters.py) -> HandController.tick -> motor current (clipped)
      -> object disturbances -> plant physics (2 x 0.5 ms) -> haptics chain

Commands are applied between ticks by :meth:`Session.apply` with already-validated command
objects (``server/commands.py``); runtime failures raise :class:`CommandError`. Both the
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

from controllers.disturbance import load_disturbance
from controllers.errors import ParameterError
from controllers.haptics import HapticsChain
from controllers.teleimpedance import TeleimpedanceController
from server.commands import (
    PROTOCOLS,
    ArmCommand,
    Command,
    CommandError,
    ControllerCommand,
    DisturbanceCommand,
    EmgActivations,
    EmgBlock,
    EmgDropoutDisturbance,
    EmgNoiseDisturbance,
    ForceDisturbance,
    FrictionDisturbance,
    MassDisturbance,
    ResetCommand,
    ScenarioCommand,
)
from server.disturbances import ObjectDisturbances
from server.emg_input import EmgInput, WatchdogConfig
from server.protocol import SCHEMA
from sim.adapters import actuator_limits, control_frame
from sim.errors import ConfigError
from sim.experiments.identification import DEFAULT_PARAMS_PATH
from sim.plant import Plant
from sim.scene import SceneConfig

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
#: Default mode of the hosted controller.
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
            controller's feed-forward and observer (``"default"``: the SoftHand's,
            sim/experiments/softhand_disturbance.json; None: no model).
    """

    def __init__(
        self,
        object_name: str | None = "mug",
        seed: int = 0,
        watchdog: WatchdogConfig | None = None,
        clock: Callable[[], float] | None = None,
        disturbance_model: str | Path | None = "default",
    ) -> None:
        self.seed = seed
        if disturbance_model == "default":
            disturbance_model = DEFAULT_PARAMS_PATH
        self.disturbance_model = None if disturbance_model is None else Path(disturbance_model)
        self.watchdog = watchdog or WatchdogConfig()
        self.events: list[dict[str, Any]] = []
        self._build(object_name)
        self.emg = EmgInput(1.0 / self.plant.dt, self.control_dt, seed, self.watchdog, clock)
        self.seq = 0
        self.resets = 0
        self._reset_runtime()

    # ------------------------------------------------------------------ set-up
    def _build(self, object_name: str | None) -> None:
        self.plant = Plant(SceneConfig(object_name=object_name, seed=self.seed))
        self.control_dt = self.plant.dt * self.plant.substeps
        self.object_name = object_name
        self.disturbances = ObjectDisturbances(self.plant)
        self.limits = actuator_limits(self.plant)
        self.controller = TeleimpedanceController(
            self.limits, disturbance=self._disturbance_model(), dt=self.control_dt
        )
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
        saved = getattr(self, "_saved_rates", None)
        if saved:  # a reset while the watchdog was safe: give the controller its rates back
            self.controller.set_params(None, **saved)
        self._protocol: list[tuple[str, dict[str, float]]] = []
        self.protocol_name = "none"
        self._mode = DEFAULT_MODE
        self._safe_mode_active = False
        self._safe_reached = False
        self._safe_ref: float | None = None
        self._slipping = False
        self._saved_rates: dict[str, float] = {}
        self._segment: str | None = None
        self._flags = (False, False, False)
        self._current_cmd = 0.0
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
        else:  # pragma: no cover - the schema has no other types
            raise CommandError("unknown", "", f"unsupported command {type(cmd).__name__}")

    def _apply_controller(self, cmd: ControllerCommand) -> None:
        c = self.controller
        if cmd.params:
            params = dict(cmd.params)
            if self._safe_mode_active:  # keep the watchdog's rates until fresh data
                for k in list(params):
                    if k in self._saved_rates:
                        self._saved_rates[k] = params.pop(k)
            if params:
                c.set_params(None, **params)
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
        """Current haptic gains (names of server.commands.HapticGains)."""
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
        if cmd.object is not None:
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
        return control_frame(
            self.plant, self.plant.read_sensors(), {"fds": emg.fds, "edc": emg.edc}
        )

    def tick(self) -> None:
        """Advance one control period (``substeps`` physics steps)."""
        plant = self.plant
        emg = self.emg.update(plant.time)
        if emg.stamp is not None:
            self._last_emg_stamp = emg.stamp
        self._watchdog_mode(emg.stale)
        frame = control_frame(plant, plant.read_sensors(), {"fds": emg.fds, "edc": emg.edc})
        cmd = self.controller.tick(frame)
        amps = float(cmd.motor_current[0])
        if not math.isfinite(amps):
            amps = 0.0
            self.event("controller_fault", reason="non-finite current command")
        self._current_cmd = plant.set_motor_current(amps)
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
            self._enter_safe()
            self.event("emg_stale", action=self.watchdog.action)
        elif not stale and self._safe_mode_active:
            self._safe_mode_active = False
            self._safe_reached = False
            self._leave_safe()
            self.event("emg_fresh")
        elif stale and not self._safe_reached:
            # safe: K at k_min and, for hold/open, the reference at its target (it stopped)
            k_min = self.controller.params.synergy.k_min
            ref = self._telemetry.get("motor_ref")
            settled = self.watchdog.action == "min_stiffness" or ref == self._safe_ref
            self._safe_ref = ref
            if settled and self._telemetry.get("stiffness", math.inf) <= k_min + 1e-6:
                self._safe_reached = True
                age = self.emg.sample_age(self.plant.time)
                self.event("emg_safe", since_last_sample_s=_f(age), stiffness=_f(k_min))

    def _enter_safe(self) -> None:
        """Make the controller reach its safe state within ``watchdog.ramp``: its stiffness
        rate limit and safe time are raised for the ramp (restored on fresh data).

        ``hold``/``open`` switch to that safety state. ``min_stiffness`` switches a
        fixed-stiffness mode (``stiff``, ``compliant``) to ``teleimpedance``, whose stiffness
        follows the (now zero) activations down to k_min (001 eq 5 at FDS + EDC = 0); the
        posture keeps following the synergy as in every mode. The requested mode comes back
        on fresh data."""
        c = self.controller
        p = c.params
        self._saved_rates = {"k_rate": p.k_rate, "safe_time": p.safe_time}
        span = p.synergy.k_max - p.synergy.k_min
        ramp = self.watchdog.ramp
        c.set_params(None, k_rate=max(p.k_rate, span / ramp), safe_time=min(p.safe_time, ramp))
        if self.watchdog.action in ("hold", "open"):
            c.set_safe(self.watchdog.action)
        elif c.mode in ("stiff", "compliant"):
            c.set_mode("teleimpedance")

    def _leave_safe(self) -> None:
        c = self.controller
        if self._saved_rates:
            c.set_params(None, **self._saved_rates)
            self._saved_rates = {}
        c.set_mode(self._mode)

    def _haptics_step(self, frame: Any) -> None:
        tau_int = float(self._telemetry.get("tau_int", 0.0) or 0.0)
        self.haptics.update(tau_int, sensed_grasp_force(frame), frame.accel[:4, :, 0])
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
                "source": emg.source,
                "stale": emg.stale,
                "slider": list(self.emg.slider),
            },
            "motor": {
                "q": _f(truth.motor_angle[0]),
                "current": _f(truth.motor_current[0]),
                "current_cmd": _f(self._current_cmd),
                "tendon_tension": _f(truth.tendon_tension[0]),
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
