"""What a hand controller declares about itself: modes, parameters, inputs, telemetry, safety.

The engine, the wire schema and the console read a controller only through its
:class:`ControllerSpec` (``controllers/registry.py``): the modes a ``controller {mode}``
command may choose, the parameters a ``controller {params}`` command may set (each with its
default, range, unit and a one-line doc), the operator inputs and sensors it reads, the
telemetry it publishes and what it does when the operator's input goes stale. Commands are
checked against the declaration of the *live* controller (:meth:`ControllerSpec.check_mode`,
:meth:`ControllerSpec.check_params`): a bad one raises :class:`ParameterError` naming the field
and its range, and nothing changes.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from typing import Any

from controllers.errors import ParameterError
from controllers.grip_spec import GripError, GripSpec, default_grip
from controllers.interfaces import INTENT_ACTIONS, ActuatorLimits, HandController

#: Operator inputs a controller may read (``ControlFrame`` fields): processed EMG channels by
#: name (``emg:<channel>``) and the discrete intent command (``intent``).
INTENT_INPUT = "intent"
#: Sensors a controller may read (``ControlFrame`` fields; ``extra`` is the hand module's own
#: sensor channels, ``ControlFrame.extra``, e.g. the KIT hand's barometers and Hall sensors).
SENSORS = ("motor_angle", "motor_current", "tip_force", "tip_contact", "fsr", "accel", "extra")


class DeclarationError(ParameterError):
    """A mode or parameter outside a controller's declaration.

    Attributes:
        field: Dotted field of the command (``mode``, ``params.k_stiff``).
        reason: What is wrong and what is allowed.
    """

    def __init__(self, field: str, reason: str) -> None:
        super().__init__(f"{field}: {reason}")
        self.field, self.reason = field, reason


@dataclass(frozen=True)
class ParamSpec:
    """One tunable parameter.

    Attributes:
        name: Flat name accepted by the controller's ``set_params`` (e.g. ``k_stiff``).
        default: Value the controller starts with, in `unit`.
        min: Smallest allowed value, in `unit`.
        max: Largest allowed value, in `unit`.
        unit: Unit of the value (``"-"`` for dimensionless).
        doc: One-line description.
        panel: Offered in the console's gain panel (the others are settable by command).
    """

    name: str
    default: float
    min: float
    max: float
    unit: str
    doc: str
    panel: bool = True

    def __post_init__(self) -> None:
        vals = (self.default, self.min, self.max)
        if not (all(math.isfinite(v) for v in vals) and self.min <= self.default <= self.max):
            raise ParameterError(
                f"parameter {self.name}: need finite min <= default <= max, got {vals}"
            )

    def check(self, value: Any) -> float:
        """`value` as a float; DeclarationError naming ``params.<name>`` and the range."""
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if not (ok and math.isfinite(value) and self.min <= value <= self.max):
            raise DeclarationError(
                f"params.{self.name}",
                f"must be finite and in [{self.min}, {self.max}] {self.unit}, got {value!r}",
            )
        return float(value)

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "default": self.default,
            "min": self.min,
            "max": self.max,
            "unit": self.unit,
            "doc": self.doc,
            "panel": self.panel,
        }


def check_all(params: Any, specs: tuple[ParamSpec, ...]) -> None:
    """Check each of `specs` against the attribute of `params` it names (a frozen ``Params``
    dataclass's ``validate``); DeclarationError names the first field out of its range."""
    for spec in specs:
        spec.check(getattr(params, spec.name))


@dataclass(frozen=True)
class SignalSpec:
    """One published telemetry value.

    Attributes:
        name: Key in the controller's ``telemetry()``.
        unit: Unit (``"-"``: dimensionless, ``""``: not a number, e.g. the mode).
        doc: One-line description.
        motors: True if the value is a per-motor list (n_motors,), False for a scalar.
    """

    name: str
    unit: str
    doc: str
    motors: bool = False

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "unit": self.unit, "doc": self.doc, "motors": self.motors}


@dataclass(frozen=True)
class IntentSpec:
    """What one operator intent does to a controller that reads ``intent``
    (``info.controller.intents``; consoles label their intent buttons with it).

    Attributes:
        action: The intent (``open``, ``close``, ``hold``, ``release``).
        label: Button label in the paper's words (``start``, ``about to place``).
        doc: One line: what the controller does on it.
    """

    action: str
    label: str
    doc: str

    def as_dict(self) -> dict[str, str]:
        return {"action": self.action, "label": self.label, "doc": self.doc}


#: Placeholders of a law template: ``{param}`` or ``{emg.<channel>}``.
PLACEHOLDER = re.compile(r"\{([A-Za-z_][A-Za-z0-9_.]*)\}")


@dataclass(frozen=True)
class LawSpec:
    """One control law of a controller, as a display template (``info.controller.laws``).

    Attributes:
        name: Short name (``stiffness``).
        template: The law with ``{param}`` placeholders for declared parameters (their live
            values are ``state.controller.params``) and ``{emg.fds}``/``{emg.edc}`` for the
            processed activations, e.g. ``K = clamp({k_max}·{a_k}·tanh(...), ...)``.
        result: Key of the controller's telemetry holding the law's output.
        unit: Unit of the result.
        source: Where the law comes from (``001 eq 5``).
    """

    name: str
    template: str
    result: str
    unit: str
    source: str

    def placeholders(self) -> tuple[str, ...]:
        """Names inside the template's braces, in order."""
        return tuple(PLACEHOLDER.findall(self.template))

    def as_dict(self) -> dict[str, str]:
        return {
            "name": self.name,
            "template": self.template,
            "result": self.result,
            "unit": self.unit,
            "source": self.source,
        }


#: Marks a parameter the controller's params object does not hold.
_MISSING = object()


def _lookup(params: Any, name: str) -> Any:
    """Attribute `name` of a params dataclass, at its top level or one nested dataclass down
    (teleimpedance's ``impedance.*``/``synergy.*``); ``_MISSING`` if absent."""
    if params is None:
        return _MISSING
    if hasattr(params, name) and not dataclasses.is_dataclass(getattr(params, name)):
        return getattr(params, name)
    if dataclasses.is_dataclass(params):
        for f in dataclasses.fields(params):
            sub = getattr(params, f.name)
            if dataclasses.is_dataclass(sub) and hasattr(sub, name):
                return getattr(sub, name)
    return _MISSING


#: Builds a controller for one hand: (limits with the hand's motor constants, the hand's
#: identified disturbance model or None, control period [s]) -> controller.
Builder = Callable[[ActuatorLimits, Any, float], HandController]


@dataclass(frozen=True)
class ControllerSpec:
    """The declaration of one hand controller.

    Attributes:
        name: Registry name (``teleimpedance``, ``position``, ...).
        description: One line: what it does and which paper it reproduces.
        modes: Modes accepted by ``set_mode``.
        default_mode: Mode the session starts in (one of `modes`).
        params: Tunable parameters (``set_params`` flat names).
        inputs: Operator inputs read (``emg:<channel>``, ``intent``).
        sensors: Sensors read (names of :data:`SENSORS`).
        telemetry: Values of ``telemetry()``.
        safe_action: What the controller does when the watchdog reports stale operator input
            (``watchdog_enter``), one sentence.
        motors: (fewest, most) motors the controller can drive.
        build: The factory (:data:`Builder`).
        uses_disturbance_model: The factory uses the hand's identified disturbance model.
        laws: The active control laws as display templates (:class:`LawSpec`; may be empty).
        intents: What each intent the controller reacts to does (:class:`IntentSpec`; only
            for controllers whose ``inputs`` include ``intent``; may be empty).
        grip: How an operator closes the hand at grip g in [0, 1] and opens it
            (:class:`~controllers.grip_spec.GripSpec`, checked against `inputs` and `intents`;
            None: :func:`~controllers.grip_spec.default_grip`, FDS = g).
    """

    name: str
    description: str
    modes: tuple[str, ...]
    default_mode: str
    params: tuple[ParamSpec, ...]
    inputs: tuple[str, ...]
    sensors: tuple[str, ...]
    telemetry: tuple[SignalSpec, ...]
    safe_action: str
    motors: tuple[int, int]
    build: Builder
    uses_disturbance_model: bool = False
    laws: tuple[LawSpec, ...] = ()
    intents: tuple[IntentSpec, ...] = ()
    grip: GripSpec | None = None

    def __post_init__(self) -> None:
        if self.default_mode not in self.modes:
            raise ParameterError(
                f"controller {self.name}: default_mode {self.default_mode!r} not in {self.modes}"
            )
        unknown = sorted(set(self.sensors) - set(SENSORS))
        if unknown:
            raise ParameterError(f"controller {self.name}: unknown sensors {unknown}; {SENSORS}")
        for i in self.inputs:
            if i != INTENT_INPUT and not i.startswith("emg:"):
                raise ParameterError(
                    f"controller {self.name}: input {i!r} must be 'intent' or 'emg:<channel>'"
                )
        if self.intents and INTENT_INPUT not in self.inputs:
            raise ParameterError(f"controller {self.name}: intents declared without input 'intent'")
        actions = [it.action for it in self.intents]
        bad = sorted(set(actions) - set(INTENT_ACTIONS))
        if bad or len(set(actions)) != len(actions):
            raise ParameterError(
                f"controller {self.name}: intents {actions} must be distinct of {INTENT_ACTIONS}"
            )
        if self.grip is not None:
            try:
                self.grip.check(self.emg_channels, self._intent_actions(), self.modes)
            except GripError as exc:
                raise DeclarationError(exc.field, f"controller {self.name}: {exc.reason}") from None

    def _intent_actions(self) -> tuple[str, ...] | None:
        """Intents the controller reacts to (its declared ones, else every action if it reads
        ``intent``); None if it reads no intent."""
        if INTENT_INPUT not in self.inputs:
            return None
        return tuple(it.action for it in self.intents) or INTENT_ACTIONS

    @property
    def grip_spec(self) -> GripSpec:
        """The declared grip, else the default one (:func:`~controllers.grip_spec.default_grip`)."""
        if self.grip is not None:
            return self.grip
        return default_grip(self.emg_channels, self._intent_actions())

    @property
    def emg_channels(self) -> tuple[str, ...]:
        """Names of the EMG channels read (from ``inputs``)."""
        return tuple(i.removeprefix("emg:") for i in self.inputs if i.startswith("emg:"))

    def param(self, name: str) -> ParamSpec:
        """The declaration of parameter `name`; ParameterError lists the valid names."""
        for p in self.params:
            if p.name == name:
                return p
        raise DeclarationError(
            f"params.{name}",
            f"unknown parameter {name!r} of controller {self.name}; "
            f"valid: {[p.name for p in self.params]}",
        )

    def check_mode(self, mode: str) -> str:
        """`mode` if declared; ParameterError naming ``mode`` and the valid modes."""
        if mode not in self.modes:
            raise DeclarationError(
                "mode", f"must be one of {list(self.modes)} (controller {self.name}), got {mode!r}"
            )
        return mode

    def check_params(self, params: Mapping[str, Any]) -> dict[str, float]:
        """Every (name, value) checked against its declaration; the first bad one raises."""
        return {k: self.param(k).check(v) for k, v in params.items()}

    def param_values(self, controller: Any) -> dict[str, float | str | bool]:
        """Live value of every declared parameter of `controller` (read from its ``params``
        object, top level or one nested dataclass down); a parameter the controller does not
        expose reads its declared default. JSON-ready: numbers as float, bools and strings
        as they are."""
        obj = getattr(controller, "params", None)
        out: dict[str, float | str | bool] = {}
        for p in self.params:
            v = _lookup(obj, p.name)
            if isinstance(v, bool | str):
                out[p.name] = v
            elif isinstance(v, int | float) and math.isfinite(v):
                out[p.name] = float(v)
            else:
                out[p.name] = p.default
        return out

    def check_motors(self, n_motors: int) -> None:
        lo, hi = self.motors
        if not lo <= n_motors <= hi:
            raise ParameterError(
                f"controller {self.name} drives [{lo}, {hi}] motors, the hand has {n_motors}"
            )

    def check_sensors(self, provided: Collection[str], hand: str) -> None:
        """ParameterError naming the sensors this controller reads that hand `hand` (which
        fills `provided`) does not have."""
        missing = [s for s in self.sensors if s not in provided]
        if missing:
            raise ParameterError(
                f"controller {self.name} reads {missing}, which hand {hand} does not have "
                f"(it has {list(provided)})"
            )

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready declaration (the ``controller`` block of ``info``)."""
        return {
            "name": self.name,
            "description": self.description,
            "modes": list(self.modes),
            "default_mode": self.default_mode,
            "params": [p.as_dict() for p in self.params],
            "inputs": list(self.inputs),
            "emg_channels": list(self.emg_channels),
            "sensors": list(self.sensors),
            "telemetry": [s.as_dict() for s in self.telemetry],
            "safe_action": self.safe_action,
            "motors": list(self.motors),
            "laws": [law.as_dict() for law in self.laws],
            "intents": [it.as_dict() for it in self.intents],
            "grip": self.grip_spec.as_dict(),
        }
