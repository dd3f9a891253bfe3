"""The haptic feedback chain: observer torque -> cuff, fingertip accelerations -> vibration
motors, sensed grasp force -> electrotactile channel; one :meth:`HapticsChain.update` per
control tick.

Feedback modes (001 §7.2): ``off`` (nothing driven), ``mech`` (cuff only), ``half`` (cuff +
thumb and index vibration motors), ``full`` (cuff + digits 1-4, thumb to ring, 001 §5.2 fn 3).
The electrotactile channel (003) is not part of 001's modes; it follows
``HapticsParams.electro_enabled`` in every mode but ``off``.

Non-finite inputs never propagate: they are replaced by 0 and counted (``nan_inputs`` in the
telemetry); every output is within its device limits whatever the input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from controllers.errors import ParameterError
from controllers.haptics.cuff import Cuff, CuffParams
from controllers.haptics.electrotactile import Electrotactile, ElectrotactileParams
from controllers.haptics.vibrotactile import ErmMotor, VibrotactileArray, VibrotactileParams

#: Vibration motor channels, in order: digits 1-4 (001 §5.2, footnote 3).
VIBRO_FINGERS = ("thumb", "index", "middle", "ring")
#: Mode -> (cuff on, vibration motor mask over VIBRO_FINGERS) (001 §7.2).
MODES: dict[str, tuple[bool, tuple[float, float, float, float]]] = {
    "off": (False, (0.0, 0.0, 0.0, 0.0)),
    "mech": (True, (0.0, 0.0, 0.0, 0.0)),
    "half": (True, (1.0, 1.0, 0.0, 0.0)),
    "full": (True, (1.0, 1.0, 1.0, 1.0)),
}


@dataclass(frozen=True)
class HapticsParams:
    """All haptic device parameters.

    Attributes:
        mode: Feedback mode, one of ``MODES`` (001 §7.2).
        cuff: Mechanotactile cuff (001 §5.1, eq 12).
        vibro: Vibrotactile chain shared by the four channels (001 §5.2).
        electro: Electrotactile channel (003 §III-B).
        electro_enabled: Drive the electrotactile channel (in every mode but ``off``).
    """

    mode: str = "full"
    cuff: CuffParams = field(default_factory=CuffParams)
    vibro: VibrotactileParams = field(default_factory=VibrotactileParams)
    electro: ElectrotactileParams = field(default_factory=ElectrotactileParams)
    electro_enabled: bool = True

    def validate(self, fs: float | None = None) -> None:
        """Raise ParameterError naming the first bad field and its allowed values."""
        if self.mode not in MODES:
            raise ParameterError(f"haptics.mode must be one of {list(MODES)}, got {self.mode!r}")
        self.cuff.validate()
        self.vibro.validate(fs)
        self.electro.validate()


@dataclass(frozen=True)
class HapticsOutputs:
    """Device outputs after the latest control tick; arrays are read-only copies.

    ``vibro_frequency`` (4,) [Hz] and ``vibro_amplitude`` (4,) [g] follow from ``vibro_rms``
    through ``motor``: they are computed on first read (then cached), as a snapshot is taken
    every control tick but they are read far less often.

    Attributes:
        t: Chain time (ticks x control_dt) [s].
        mode: Active feedback mode.
        cuff_force: Belt force on the upper arm [N], in [0, 14].
        cuff_pressure: Mean pad contact pressure [kPa].
        cuff_current: Cuff motor current [A] (signed, within the driver limit).
        cuff_dx_load: Belt take-up reference of 001 eq 12 [m].
        vibro_voltage: Motor drive voltage samples of the tick (4, n_substeps) [V], |v| <= 1.8,
            rows thumb, index, middle, ring, oldest sample first.
        vibro_rms: Running RMS drive voltage (4,) [V].
        electro_frequency: Electrotactile pulse frequency [Hz], in [0, 100].
        electro_grade: Electrotactile grade, 0 (off) ... 8.
        electro_current: Electrotactile stimulus current [A], <= 10 mA.
        motor: Vibration motor model (maps ``vibro_rms`` to frequency and amplitude).
    """

    t: float
    mode: str
    cuff_force: float
    cuff_pressure: float
    cuff_current: float
    cuff_dx_load: float
    vibro_voltage: np.ndarray
    vibro_rms: np.ndarray
    electro_frequency: float
    electro_grade: int
    electro_current: float
    motor: ErmMotor = field(repr=False, compare=False)

    @cached_property
    def vibro_frequency(self) -> np.ndarray:
        """Motor vibration frequency (4,) [Hz] (read-only)."""
        freq = self.motor.frequency(self.vibro_rms, np.empty(self.vibro_rms.shape))
        freq.setflags(write=False)
        return freq

    @cached_property
    def vibro_amplitude(self) -> np.ndarray:
        """Motor vibration amplitude (4,) [g] (read-only)."""
        amp = self.motor.amplitude(self.vibro_frequency, np.empty(self.vibro_rms.shape))
        amp.setflags(write=False)
        return amp


class HapticsChain:
    """Cuff, four vibration channels and the electrotactile channel, updated per control tick.

    Args:
        params: Device parameters (default: the papers' values, see docs/haptics.md).
        physics_dt: Physics step [s]; the vibration chain and cuff run at this rate.
        control_dt: Control period [s]; an integer multiple of physics_dt.
    """

    def __init__(
        self,
        params: HapticsParams | None = None,
        physics_dt: float = 0.0005,
        control_dt: float = 0.001,
    ):
        for name, v in (("physics_dt", physics_dt), ("control_dt", control_dt)):
            if not (isinstance(v, int | float) and math.isfinite(v) and 1e-5 <= v <= 0.1):
                raise ParameterError(f"haptics.{name} must be in [1e-05, 0.1] s, got {v!r}")
        ratio = control_dt / physics_dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ParameterError(
                f"haptics.control_dt ({control_dt} s) must be an integer multiple (>= 1) of "
                f"physics_dt ({physics_dt} s)"
            )
        self.physics_dt = float(physics_dt)
        self.control_dt = float(control_dt)
        self.n_substeps = round(ratio)
        self.nan_inputs = 0
        self._ticks = 0
        self._zero_acc = np.zeros((4, self.n_substeps))
        self._build(params or HapticsParams())

    # ------------------------------------------------------------------ configuration
    def _build(self, params: HapticsParams) -> None:
        params.validate(1.0 / self.physics_dt)
        self.params = params
        self.cuff = Cuff(params.cuff, self.physics_dt)
        self.vibro = VibrotactileArray(params.vibro, 1.0 / self.physics_dt, 4, self.n_substeps)
        self.motor = ErmMotor(params.vibro)
        self.electro = Electrotactile(params.electro)
        self._apply_mode(params.mode)

    def _apply_mode(self, mode: str) -> None:
        cuff_on, mask = MODES[mode]
        self._cuff_on = cuff_on
        self._mask = np.array(mask)
        self.vibro.set_mask(self._mask)
        self._electro_on = mode != "off" and self.params.electro_enabled

    def set_mode(self, mode: str) -> None:
        """Switch feedback mode (``off``, ``mech``, ``half``, ``full``); device states are kept
        (filters keep running, so a channel switched on has no start-up transient)."""
        if mode not in MODES:
            raise ParameterError(f"haptics.mode must be one of {list(MODES)}, got {mode!r}")
        self.params = replace(self.params, mode=mode)
        self._apply_mode(mode)

    def set_params(self, params: HapticsParams) -> None:
        """Swap all parameters (validated first; on error the old ones stay). Device states
        restart from rest when their parameters change."""
        if not isinstance(params, HapticsParams):
            raise ParameterError(
                f"haptics params must be HapticsParams, got {type(params).__name__}"
            )
        params.validate(1.0 / self.physics_dt)
        old = self.params
        cuff, vibro, electro = self.cuff, self.vibro, self.electro
        self._build(params)
        if params.cuff == old.cuff:
            self.cuff = cuff
        if params.vibro == old.vibro:
            self.vibro = vibro
        if params.electro == old.electro:
            self.electro = electro
        self._apply_mode(params.mode)

    def reset(self) -> None:
        """All devices at rest, counters cleared."""
        self.cuff.reset()
        self.vibro.reset()
        self.electro.reset()
        self.nan_inputs = 0
        self._ticks = 0

    # ------------------------------------------------------------------ stepping
    def update(self, tau_int: float, grasp_force: float, accel_x: np.ndarray) -> None:
        """One control tick.

        Args:
            tau_int: Observed interaction torque tau_int_hat [Nm] (001 eq 11).
            grasp_force: Sensed grasp force for the electrotactile channel [N] (the session
                passes the fingertip F/T force magnitudes, summed).
            accel_x: Distal-phalanx x accelerations of digits 1-4 over the tick,
                (4, n_substeps) [m/s^2], oldest first (``VIBRO_FINGERS`` order).
        """
        if not math.isfinite(tau_int):
            self.nan_inputs += 1
            tau_int = 0.0
        if not math.isfinite(grasp_force):
            self.nan_inputs += 1
            grasp_force = 0.0
        if getattr(accel_x, "shape", None) != self._zero_acc.shape:
            raise ParameterError(
                f"haptics accel_x must have shape {self._zero_acc.shape} (digits 1-4 x "
                f"substeps) in m/s^2, got {getattr(accel_x, 'shape', type(accel_x).__name__)}"
            )
        # np.add.reduce is what ndarray.sum calls, without its Python wrapper (~0.1 us)
        if not math.isfinite(np.add.reduce(accel_x, axis=None)):
            self.nan_inputs += 1
            accel_x = np.where(np.isfinite(accel_x), accel_x, 0.0)
        n = self.n_substeps
        self.cuff.step(float(tau_int), n, self._cuff_on)
        self.vibro.process(accel_x)
        self.electro.update(float(grasp_force), self._electro_on)
        self._ticks += 1

    # ------------------------------------------------------------------ reading
    def _motor(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rms [V], frequency [Hz], amplitude [g]) of the four motors (computed on read)."""
        rms = self.vibro.rms
        freq = self.motor.frequency(rms, np.empty(4))
        amp = self.motor.amplitude(freq, np.empty(4))
        return rms, freq, amp

    def outputs(self) -> HapticsOutputs:
        """Immutable snapshot of the device outputs (arrays copied, read-only)."""
        c = self.cuff
        rms = self.vibro.rms
        rms.setflags(write=False)
        volts = self.vibro.voltage.copy()
        volts.setflags(write=False)
        # positional (matching 11 keywords costs ~0.4 us of this method's ~2.5 us); the order
        # is HapticsOutputs' field order, checked by test_outputs_are_the_device_states
        return HapticsOutputs(
            self._ticks * self.control_dt,  # t
            self.params.mode,  # mode
            c.force,  # cuff_force
            c.pressure_kpa,  # cuff_pressure
            c.current,  # cuff_current
            c.dx_load,  # cuff_dx_load
            volts,  # vibro_voltage
            rms,  # vibro_rms
            self.electro.frequency,  # electro_frequency
            self.electro.grade,  # electro_grade
            self.electro.current,  # electro_current
            self.motor,  # motor
        )

    def telemetry(self) -> dict[str, float | str | int | list[float]]:
        """Flat JSON-ready values; units in the key suffix (_n newton, _kpa, _a ampere, _m,
        _v volt, _hz, _g)."""
        c, v = self.cuff, self.vibro
        rms, freq, amp = self._motor()
        return {
            "haptics_mode": self.params.mode,
            "cuff_force_n": c.force,
            "cuff_pressure_kpa": c.pressure_kpa,
            "cuff_current_a": c.current,
            "cuff_dx_load_m": c.dx_load,
            "vibro_voltage_v": v.voltage[:, -1].tolist(),
            "vibro_rms_v": rms.tolist(),
            "vibro_frequency_hz": freq.tolist(),
            "vibro_amplitude_g": amp.tolist(),
            "electro_frequency_hz": self.electro.frequency,
            "electro_grade": self.electro.grade,
            "electro_current_a": self.electro.current,
            "nan_inputs": self.nan_inputs,
        }
