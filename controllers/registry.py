"""The controller registry: name -> module whose ``SPEC`` declares the controller.

Adding a controller is one module with a ``SPEC`` (:class:`~controllers.declaration.
ControllerSpec`) and one line here; the engine, the wire schema and the console read only the
declaration. Modules are imported on first use.
"""

from __future__ import annotations

import importlib

from controllers.declaration import ControllerSpec
from controllers.errors import ParameterError

#: name -> module path (each defines ``SPEC``).
CONTROLLERS: dict[str, str] = {
    "teleimpedance": "controllers.teleimpedance_spec",
    "position": "controllers.position",
    "ih2_force_slip": "controllers.ih2_force_slip",
    "grasp_phases": "controllers.grasp_phases",
    "max_force": "controllers.max_force",
    "slip_reflex": "controllers.slip_reflex_spec",
    "sensorimotor": "controllers.sensorimotor",
}


def controller_names() -> tuple[str, ...]:
    """Registered controller names."""
    return tuple(CONTROLLERS)


def get_controller(name: str) -> ControllerSpec:
    """The declaration of controller `name`; ParameterError lists the valid names."""
    if name not in CONTROLLERS:
        raise ParameterError(f"controller must be one of {list(CONTROLLERS)}, got {name!r}")
    spec = importlib.import_module(CONTROLLERS[name]).SPEC
    assert isinstance(spec, ControllerSpec)
    return spec
