"""Command dispatch of a :class:`~server.session.Session`: one validated command
(``wire/commands.py``) -> the change it makes to the session, between ticks.

Checks that need the live session (the controller's declared modes, parameters and EMG
channels, the hand's motor count and ranges, whether the controller reads an intent) happen
here, before anything changes; they raise :class:`~wire.commands.CommandError` naming the
field and its range. These functions are the session's own behaviour kept in their own file:
they read and write the session's runtime state.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from controllers.declaration import DeclarationError
from controllers.emg import CALIBRATION_SECONDS
from controllers.errors import ParameterError
from server.friction_run import NO_FT, FrictionRun, no_estimate
from server.friction_run import PROTOCOL as FRICTION_PROTOCOL
from sim.errors import ConfigError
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
    EmgDriftDisturbance,
    EmgDropoutDisturbance,
    EmgNoiseDisturbance,
    ForceDisturbance,
    FrictionDisturbance,
    IntentCommand,
    MassDisturbance,
    ResetCommand,
    ScenarioCommand,
)

if TYPE_CHECKING:
    from server.session import Session


def apply_command(s: Session, cmd: Command) -> None:
    """Apply one validated command to session ``s``.

    Raises:
        CommandError: the command is valid but cannot be applied now (the message says why).
    """
    t = s.plant.time
    if isinstance(cmd, EmgActivations):
        if cmd.source == "synthetic":
            s.emg.set_slider(cmd.fds, cmd.edc)
        else:
            s.emg.external_activations(cmd.fds, cmd.edc, t, cmd.stamp)
    elif isinstance(cmd, EmgChannels):
        _apply_channels(s, cmd)
    elif isinstance(cmd, EmgBlock):
        raw = np.array([cmd.fds, cmd.edc], dtype=float)
        s.emg.external_block(raw, t, cmd.stamp)
    elif isinstance(cmd, ControllerCommand):
        _apply_controller(s, cmd)
    elif isinstance(cmd, DisturbanceCommand):
        _apply_disturbance(s, cmd)
    elif isinstance(cmd, ScenarioCommand):
        _apply_scenario(s, cmd)
    elif isinstance(cmd, ArmCommand):
        s._protocol = []
        s.protocol_name = "none"
        s.plant.start_segment(cmd.segment, **cmd.params)
    elif isinstance(cmd, ResetCommand):
        s.reset("command")
    elif isinstance(cmd, IntentCommand):
        _apply_intent(s, cmd)
    else:  # pragma: no cover - the schema has no other types
        raise CommandError("unknown", "", f"unsupported command {type(cmd).__name__}")


def _apply_channels(s: Session, cmd: EmgChannels) -> None:
    """Named EMG channels, each one the live controller reads (else nothing changes)."""
    known = s.controller_spec.emg_channels
    for name in cmd.channels:
        if name not in known:
            raise CommandError(
                "emg",
                f"channels.{name}",
                f"controller {s.controller_spec.name} reads channels {list(known)}",
            )
    if cmd.source == "synthetic":
        ch = cmd.channels
        extra = {k: v for k, v in ch.items() if k not in ("fds", "edc")}
        s.emg.set_slider(ch.get("fds", 0.0), ch.get("edc", 0.0), extra)
    else:
        s.emg.external_channels(cmd.channels, s.plant.time, cmd.stamp)


def _apply_intent(s: Session, cmd: IntentCommand) -> None:
    s.send_intent(cmd.action, cmd.grasp)


def _check_controller(s: Session, cmd: ControllerCommand) -> None:
    """Mode, parameters and motor references against the live controller and hand;
    CommandError naming the field and its range (nothing has changed yet)."""
    spec = s.controller_spec
    try:
        if cmd.mode is not None:
            spec.check_mode(cmd.mode)
        spec.check_params(cmd.params or {})
    except DeclarationError as exc:
        raise CommandError("controller", exc.field, exc.reason) from None
    if cmd.calibrate_emg and not s.emg.can_calibrate():
        raise CommandError(
            "controller",
            "calibrate_emg",
            "the external stream sends processed activations; calibration applies to the "
            "synthetic sliders or to raw blocks (cmd/emg {fs, fds, edc})",
        )
    n = s.limits.n_motors
    lo_hi = s.limits.angle_range
    for i, r in enumerate(cmd.references or ()):
        if r.motor >= n:
            raise CommandError(
                "controller",
                f"references.{i}.motor",
                f"must be in [0, {n - 1}] (hand {s.hand.name} has {n} motors), got {r.motor}",
            )
        lo, hi = (float(v) for v in lo_hi[r.motor])
        if r.q is not None and not lo <= r.q <= hi:
            raise CommandError(
                "controller",
                f"references.{i}.q",
                f"must be in [{lo}, {hi}] rad (motor {r.motor}), got {r.q}",
            )


def _apply_controller(s: Session, cmd: ControllerCommand) -> None:
    _check_controller(s, cmd)
    c = s.controller
    if cmd.params:
        try:
            c.set_params(None, **cmd.params)
        except ParameterError as exc:  # a combination the declaration cannot express
            raise CommandError("controller", "params", str(exc)) from None
        s.event("controller_params", params=dict(s.refresh_params()))
    for r in cmd.references or ():
        c.set_reference(r.q, r.motor)
    if cmd.mode is not None:
        s._mode = cmd.mode
        if not s.safety.active:
            c.set_mode(cmd.mode)
        s.event("mode", mode=cmd.mode)
    if cmd.emg_drift_removal is not None:
        s.emg.set_ext_drift_removal(cmd.emg_drift_removal)
    if cmd.calibrate_emg:
        s.emg.start_calibration()
        s.event("emg_calibration", seconds=CALIBRATION_SECONDS)
    if cmd.haptics is not None:
        s.haptics.set_mode(cmd.haptics)
    if cmd.haptic_gains is not None:
        _apply_haptic_gains(s, cmd.haptic_gains)


def _apply_haptic_gains(s: Session, g: Any) -> None:
    p = s.haptics.params
    vibro = p.vibro
    if g.vibro_gain is not None:
        vibro = dataclasses.replace(vibro, gain=g.vibro_gain)
    if g.vibro_amplification is not None:
        vibro = dataclasses.replace(vibro, amplification=g.vibro_amplification)
    cuff = p.cuff if g.cuff_gain is None else dataclasses.replace(p.cuff, a_cuff=g.cuff_gain)
    try:
        s.haptics.set_params(dataclasses.replace(p, vibro=vibro, cuff=cuff))
    except ParameterError as exc:
        raise CommandError("controller", "haptic_gains", str(exc)) from None
    s.event("haptic_gains", **s.haptic_gains())


def _apply_disturbance(s: Session, cmd: DisturbanceCommand) -> None:
    d = cmd.disturbance
    t = s.plant.time
    if isinstance(d, ForceDisturbance):
        s.disturbances.apply_force(d.magnitude, np.array(d.direction), d.duration)
    elif isinstance(d, MassDisturbance):
        s.disturbances.add_mass(d.add)
    elif isinstance(d, FrictionDisturbance):
        s.disturbances.set_friction(d.mu)
    elif isinstance(d, EmgNoiseDisturbance):
        s.emg.add_noise(d.std, t, d.duration)
    elif isinstance(d, EmgDropoutDisturbance):
        s.emg.dropout(t, d.duration)
    elif isinstance(d, EmgDriftDisturbance):
        s.emg.set_drift(d.rate)
    if isinstance(d, ForceDisturbance | EmgNoiseDisturbance | EmgDropoutDisturbance):
        s._timed.add(d.kind)  # its end is reported even if it ends before the next check
    s.event("disturbance", **d.model_dump(exclude={"id"}))


def _apply_scenario(s: Session, cmd: ScenarioCommand) -> None:
    if cmd.hand is not None or cmd.controller is not None:
        hand = cmd.hand or s.hand.name
        controller = cmd.controller or (None if cmd.hand else s.controller_spec.name)
        old = (s.hand, s.controller_spec, s.disturbance_model)
        try:
            s._select(hand, controller)
        except (ConfigError, ParameterError) as exc:
            s.hand, s.controller_spec, s.disturbance_model = old
            raise CommandError("scenario", "controller", str(exc)) from None
        obj = s.object_name if cmd.object is None else cmd.object
        name = None if obj in (None, "none") else obj
        s.event("scenario_loading", object=obj or "none", hand=hand)
        s._build(name)
        s.emg.clear_disturbances()
        s._reset_runtime()
        s.event(
            "hand_changed",
            hand=s.hand.name,
            controller=s.controller_spec.name,
            motors=list(s.hand.motor_names),
        )
        s.event("controller_params", params=dict(s.controller_params))
        s.event("scenario_loaded", object=obj or "none")
    elif cmd.object is not None:
        name = None if cmd.object == "none" else cmd.object
        s.event("scenario_loading", object=cmd.object)
        s._build(name)
        s.emg.clear_disturbances()
        s._reset_runtime()
        s.event("scenario_loaded", object=cmd.object)
    if cmd.protocol == FRICTION_PROTOCOL and not s.hand.spec.sensors.ft:
        s._protocol, s.protocol_name = [], "none"
        s.event("protocol", name=cmd.protocol)
        s.friction_estimate(no_estimate(s.plant, NO_FT))
        return
    if cmd.protocol is not None:
        s._protocol = list(PROTOCOLS[cmd.protocol])
        s._protocol_index = 0
        s.protocol_name = cmd.protocol
        s.friction_run = None
        if cmd.protocol == FRICTION_PROTOCOL:
            s.friction_run = FrictionRun(s.hand.spec.sensors.ft, s.control_dt)
        if s._protocol:
            try:
                s.next_protocol_step()
            except ConfigError:  # e.g. touch on an empty table: the protocol does not start
                s._protocol, s.protocol_name, s.friction_run = [], "none", None
                raise
        s.event("protocol", name=cmd.protocol)
