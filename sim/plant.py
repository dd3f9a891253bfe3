"""The simulated plant: a hand on a 7-DoF arm, one object, sensors, device models.

The plant is the sole owner of its ``MjModel``/``MjData`` and composes the concepts that act
on them, one module each:

* ``sim.transmission``: motors, tendons and their load-dependent friction, current set-points;
* ``sim.vibration``: the fingertip accelerometers and the texture vibration they pick up;
* ``sim.fingertip_ft``: the fingertip force/torque sensors;
* ``sim.arm_supervisor``: the arm's trajectory segments and its Cartesian impedance (the arm's
  own controller, as on a KUKA);
* ``sim.object_monitor``: lifted/dropped/damaged flags and grip forces of the object.

Per physics step :meth:`Plant.step` applies the transmission friction, steps MuJoCo and
samples the accelerometers; per control period it ticks the arm supervisor and the object
monitor and scans the texture contacts. Hand controllers act only through
:meth:`Plant.set_motor_current` (or, for a PWM-driven hand, :meth:`Plant.set_motor_duties`)
and read only :meth:`Plant.read_sensors` and the hand's own sensors,
:meth:`Plant.read_hand_sensors`. Both hand hooks (``sim.hand_extensions``) come from the
hand registered under the spec's name (``sim.hands``): no plant code per hand.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco
import numpy as np

from controllers.arm_impedance import ArmImpedanceParams
from controllers.arm_trajectory import Pose, Segment
from sim.arm_driver import ArmDriver
from sim.arm_supervisor import ArmSupervisor
from sim.errors import ConfigError
from sim.fingertip_ft import FingertipFT
from sim.hand_extensions import HandSensors, MotorDrive, PadFsr
from sim.object_monitor import ObjectMonitor
from sim.scene import SceneConfig, build_model
from sim.segments import HOME_POSITION, SEGMENT_NAMES
from sim.sensors import GroundTruth, ObjectStatus, SensorFrame, fsr_model, quantise, sensor_adr
from sim.statics import FreeHandStatics
from sim.transmission import Motor, Transmission
from sim.vibration import ACCEL_NOISE, Accelerometers

#: Largest total mass that may be added to an object while held [kg].
MAX_ADDED_MASS = 2.0
#: Former name of :class:`sim.transmission.Motor`.
_Motor = Motor


class Plant:
    """Hand + arm + object simulation with the papers' sensors.

    Args:
        config: Scene description (validated).
        arm_params: Cartesian impedance gains of the arm.
    """

    def __init__(
        self, config: SceneConfig | None = None, arm_params: ArmImpedanceParams | None = None
    ):
        self.config = config or SceneConfig()
        self.config.validate()
        self.model = build_model(self.config)
        self.data = mujoco.MjData(self.model)
        self.hand = self.config.hand
        m, d = self.model, self.data
        self.dt = float(m.opt.timestep)
        self.substeps = self.config.substeps
        self.transmission = Transmission(m, d, self.hand.actuation)
        self.motors = self.transmission.motors
        self.motor = self.motors[0]
        self.statics = [FreeHandStatics(self.hand, mo.group) for mo in self.motors]
        self.hand_qadr = np.array([m.jnt_qposadr[m.joint(j.name).id] for j in self.hand.joints])
        self.arm = ArmDriver(m, d, arm_params or ArmImpedanceParams())
        s = self.hand.sensors
        self._fsr = {f: sensor_adr(m, f"{f}_touch") for f in s.fsr}
        self.accel_fingers = tuple(s.accelerometer)
        tip_geom = {f.name: m.geom(f"{f.name}_tip_g").id for f in self.hand.fingers}
        tip_site = {f.name: m.site(f"{f.name}_ft").id for f in self.hand.fingers}
        self.ft = FingertipFT(m, d, tuple(s.ft), tip_geom, tip_site)
        obj = self.config.object_name
        grasp = self.config.grasps.get(obj) if obj else None
        self.monitor = ObjectMonitor(m, d, obj, tip_geom, grasp)
        self.rng = np.random.default_rng(self.config.seed)
        self.accelerometers = Accelerometers(
            m,
            d,
            self.accel_fingers,
            tip_geom,
            self.monitor.surface_table(),
            self.substeps,
            self.dt,
            self.rng,
            s.accel_range,
        )
        self.texture = self.accelerometers.texture
        self.supervisor = ArmSupervisor(
            m, d, self.arm, self.monitor, self.ft, tip_geom, self.config.control_period
        )
        self._body_mass0 = m.body_mass.copy()
        self._body_inertia0 = m.body_inertia.copy()
        self.added_mass = 0.0
        self._steps = 0
        self.hand_sensors: HandSensors | None = None
        self.drive: MotorDrive | None = None
        self.pad_fsr: PadFsr | None = None
        self._extra: tuple[int, Mapping[str, np.ndarray]] | None = None
        self._build_hand_hooks()
        self.reset()

    # ------------------------------------------------------------------ set-up
    def _build_hand_hooks(self) -> None:
        """The hand's own sensors and motor drive, from the entry registered under the
        spec's name (none for an unregistered spec, e.g. a test variant)."""
        from sim.hands import entry_for_spec  # lazy: hand modules import the plant's helpers

        entry = entry_for_spec(self.hand)
        if entry is None:
            return
        if entry.sensors is not None:
            self.hand_sensors = entry.sensors(self)
            if isinstance(self.hand_sensors, PadFsr):
                self.pad_fsr = self.hand_sensors
        if entry.drive is not None:
            self.drive = entry.drive(self)

    @property
    def drive_kind(self) -> str:
        """``"current"`` (the motors take current set-points) or ``"pwm"`` (duties through
        :attr:`drive`)."""
        return "current" if self.drive is None else self.drive.kind

    @property
    def segment_names(self) -> tuple[str, ...]:
        """Arm trajectory segments accepted by :meth:`start_segment`."""
        return SEGMENT_NAMES

    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    def reset(self) -> None:
        """Hand open, arm at home above the table, object at rest; clears all flags."""
        m, d = self.model, self.data
        if self.added_mass:
            m.body_mass[:] = self._body_mass0
            m.body_inertia[:] = self._body_inertia0
            self.added_mass = 0.0
        mujoco.mj_resetData(m, d)
        mujoco.mj_setConst(m, d)
        self.supervisor.reset()
        self._steps = 0
        self.transmission.reset()
        self.accelerometers.reset()
        self.monitor.reset()
        self._extra = None
        if self.hand_sensors is not None:
            self.hand_sensors.reset()

    def home_position(self) -> np.ndarray:
        """TCP home position [m] (`sim.segments.HOME_POSITION`)."""
        return HOME_POSITION.copy()

    # ------------------------------------------------------------------ commands
    def set_motor_current(self, amps: float, motor: int = 0) -> float:
        """Command a motor current [A]; returns the value applied after clipping to the limit.

        Non-finite commands are rejected with ConfigError and leave the command unchanged.
        """
        return self.transmission.set_current(amps, motor)

    def set_motor_duties(self, duty: np.ndarray) -> np.ndarray:
        """Command every motor by PWM duty (n_motors,) in [-1, 1] through the hand's drive;
        returns the currents applied [A] (each clipped to its limit). ConfigError on a
        current-driven hand, a wrong count or a non-finite duty (nothing is applied)."""
        if self.drive is None:
            raise ConfigError(f"hand {self.hand.name} is current-driven: no PWM duty path")
        d = np.asarray(duty, dtype=float).ravel()
        n = len(self.motors)
        if d.shape != (n,) or not np.all(np.isfinite(d)):
            raise ConfigError(f"duty must be {n} finite values in [-1, 1], got {d.tolist()}")
        amps = self.drive.currents(np.clip(d, -1.0, 1.0))
        return np.array([self.set_motor_current(a, m) for m, a in enumerate(amps.tolist())])

    def add_object_mass(self, mass: float) -> float:
        """Add `mass` [kg] to the (first) object body, e.g. rice poured into the paper cup.

        The inertia scales with the mass (the added mass fills the object's shape). The total
        added since the last reset must stay within [0, ``MAX_ADDED_MASS``] kg; returns it.
        """
        if self.monitor.spec is None:
            raise ConfigError("add_object_mass: the scene has no object")
        total = self.added_mass + float(mass)
        if not (math.isfinite(mass) and 0.0 <= total <= MAX_ADDED_MASS):
            raise ConfigError(
                f"add_object_mass: mass must keep the added total in [0, {MAX_ADDED_MASS}] kg "
                f"(now {self.added_mass:.3f} kg), got {mass}"
            )
        b = self.monitor.object_bodies[0]
        m0 = self._body_mass0[b]
        scale = (m0 + total) / m0
        self.model.body_mass[b] = m0 * scale
        self.model.body_inertia[b] = self._body_inertia0[b] * scale
        # mj_setConst runs the model at qpos0 in `data`: keep the running state around it
        # (without this, mass added to a held object put the whole scene back at qpos0)
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        mujoco.mj_setConst(self.model, self.data)
        mujoco.mj_setState(self.model, self.data, state, spec)
        mujoco.mj_forward(self.model, self.data)
        self.added_mass = total
        return total

    def move_to(self, p: np.ndarray, R: np.ndarray, duration: float) -> None:
        """Minimum-jerk move of the TCP set-point to position `p` [m] (world) and rotation `R`
        (3x3, world) in `duration` [s] (experiments; the named segments cover the protocol)."""
        self.supervisor.move_to(p, R, duration)

    def start_segment(self, name: str, **params: float) -> None:
        """Start an arm trajectory segment from the current set-point (see `sim.segments`)."""
        self.supervisor.start_segment(name, **params)

    @property
    def segment_active(self) -> str | None:
        """Name of the running segment, or None when the arm holds its set-point."""
        seg = self.supervisor.segment
        return seg.name if seg else None

    @property
    def _segment(self) -> Segment | None:
        """The running segment (``ArmSupervisor.segment``)."""
        return self.supervisor.segment

    @property
    def _queue(self) -> list[Segment]:
        """Segments queued after the running one (``ArmSupervisor.queue``)."""
        return self.supervisor.queue

    @property
    def target(self) -> Pose:
        """Current Cartesian set-point of the TCP."""
        return self.supervisor.target

    # ------------------------------------------------------------------ stepping
    def step(self, n: int = 1) -> None:
        """Advance `n` physics steps."""
        m, d = self.model, self.data
        substeps, acc = self.substeps, self.accelerometers
        friction = self.transmission.apply_friction
        for _ in range(n):
            tick = self._steps % substeps == 0
            if tick:
                self.supervisor.tick()
                self.monitor.update(self.time)
            friction()
            mujoco.mj_step(m, d)
            if tick:
                acc.scan()  # contact speeds and forces, once per control period
            acc.sample(self._steps)
            self._steps += 1

    # ------------------------------------------------------------------ reading
    def read_sensors(self) -> SensorFrame:
        """The devices' view of the plant now (quantised, noisy, saturated).

        One noise draw serves the current sensors and the accelerometers (the same stream,
        in the same order, as drawing them one by one)."""
        d = self.data
        qpos, act = d.qpos, d.act
        n_mo = len(self.motors)
        noise = self.rng.standard_normal(n_mo + self.accelerometers.size)
        angles = np.empty(n_mo)
        currents = np.empty(n_mo)
        for i, mo in enumerate(self.motors):
            angles[i] = quantise(float(qpos[mo.qadr]), mo.encoder_step)
            currents[i] = act[mo.actadr] + mo.spec.current_noise * noise[i]
        s = self.hand.sensors
        sd = d.sensordata
        if self.pad_fsr is None:
            fsr = {
                f: fsr_model(float(sd[a]), s.fsr_range, s.fsr_threshold, s.fsr_resolution)
                for f, a in self._fsr.items()
            }
        else:
            fsr = self.pad_fsr.read_fsr({f: float(sd[a]) for f, a in self._fsr.items()})
        ft = {f: self.ft.read(f) for f in self.ft.fingers}
        p, R = self.arm.tcp_pose()
        return SensorFrame(
            t=self.time,
            motor_angle=angles,
            motor_current=currents,
            ft=ft,
            fsr=fsr,
            accel=self.accelerometers.samples(noise[n_mo:]),
            accel_fingers=self.accel_fingers,
            arm_q=qpos[self.arm.qadr],
            arm_qd=d.qvel[self.arm.dofs],
            tcp_pos=p,
            tcp_rot=R,
        )

    def read_hand_sensors(self, frame: SensorFrame) -> Mapping[str, np.ndarray]:
        """The hand's own sensors (``ControlFrame.extra``) for the tick of `frame` (from
        :meth:`read_sensors` at the same step): named arrays, empty for a hand with none. Read
        once per physics step: a second call in the same step returns the same arrays (so a
        host that builds two frames in one tick does not advance the sensor state twice)."""
        if self.hand_sensors is None:
            return {}
        if self._extra is None or self._extra[0] != self._steps:
            self._extra = (self._steps, dict(self.hand_sensors.read_extra(frame)))
        return self._extra[1]

    def last_hand_sensors(self) -> Mapping[str, np.ndarray]:
        """The arrays of the last :meth:`read_hand_sensors` (reads nothing, draws no noise);
        empty before the first read after a reset and for a hand with no sensors of its own."""
        return {} if self._extra is None else self._extra[1]

    def truth(self) -> GroundTruth:
        """Simulator ground truth (never for controllers)."""
        d, m = self.data, self.model
        tr = self.transmission
        act = np.array([d.act[m.actuator_actadr[mo.act]] for mo in self.motors])
        tension = np.array([tr.tension(mo) for mo in self.motors])
        q_m = np.array([d.qpos[mo.qadr] for mo in self.motors])
        tau_int = np.array(
            [s.interaction_torque(q, t) for s, q, t in zip(self.statics, q_m, tension, strict=True)]
        )
        return GroundTruth(
            t=self.time,
            motor_angle=q_m,
            motor_velocity=np.array([d.qvel[mo.dof] for mo in self.motors]),
            motor_current=act,
            motor_torque=act * np.array([mo.torque_per_amp for mo in self.motors]),
            friction_torque=np.array([tr.friction_torque(mo) for mo in self.motors]),
            tendon_tension=tension,
            interaction_torque=tau_int,
            hand_q=d.qpos[self.hand_qadr].copy(),
            tip_normal_force=self.monitor.tip_normal_forces(),
            object_grip_force=self.monitor.grip_force,
            object_load=self.monitor.hand_load(),
        )

    def object_status(self) -> ObjectStatus:
        """Lifted / dropped / damaged flags of the object."""
        return self.monitor.status()


__all__ = ["ACCEL_NOISE", "MAX_ADDED_MASS", "Plant"]
