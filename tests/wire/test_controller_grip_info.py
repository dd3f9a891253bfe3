"""``info.controller.grip`` on the wire (wire/messages.py ``GripInfo``): every registered
controller's declaration validates against the typed model and against the published JSON
Schema of ``info``; an out-of-range or incomplete grip does not; an ``info`` without it (an
engine from before the field) still validates."""

from __future__ import annotations

from typing import Any

import jsonschema
import pydantic
import pytest

from controllers.registry import controller_names, get_controller
from wire.messages import ControllerInfo, message_schemas


def _controller_info(name: str) -> dict[str, Any]:
    """The ``info.controller`` block the engine publishes for controller `name`
    (server/engine_loop.py: the declaration plus ``haptics_modes``)."""
    return {**get_controller(name).as_dict(), "haptics_modes": ["off", "cuff"]}


def _schema() -> dict[str, Any]:
    """The JSON Schema of ``info.controller`` (its ``$defs`` from the ``info`` schema)."""
    info = message_schemas()["info"]
    return {**info["$defs"]["ControllerInfo"], "$defs": info["$defs"]}


@pytest.mark.parametrize("name", controller_names())
def test_every_controllers_grip_validates(name: str) -> None:
    block = _controller_info(name)
    model = ControllerInfo.model_validate(block)
    assert model.grip is not None
    assert model.grip.model_dump() == block["grip"]
    jsonschema.validate(block, _schema())


BAD = [
    ("close_emg", {"fds": 11.0}),
    ("close_emg", {"fds": -0.1}),
    ("open_emg", {"edc": 1.5}),
    ("close_intent", 3),
    ("doc", None),
]


@pytest.mark.parametrize(("field", "value"), BAD, ids=[f"{f}={v}" for f, v in BAD])
def test_a_bad_grip_does_not_validate(field: str, value: Any) -> None:
    block = _controller_info("slip_reflex")
    block["grip"] = {**block["grip"], field: value}
    with pytest.raises(pydantic.ValidationError, match=f"grip.{field}"):
        ControllerInfo.model_validate(block)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(block, _schema())


def test_a_grip_missing_a_field_or_with_an_unknown_one_does_not_validate() -> None:
    block = _controller_info("teleimpedance")
    del block["grip"]["close_emg"]
    with pytest.raises(pydantic.ValidationError, match="grip.close_emg"):
        ControllerInfo.model_validate(block)
    block = _controller_info("teleimpedance")
    block["grip"]["squeeze"] = 1.0
    with pytest.raises(pydantic.ValidationError, match="grip.squeeze"):
        ControllerInfo.model_validate(block)


def test_an_info_without_grip_still_validates() -> None:
    block = _controller_info("teleimpedance")
    del block["grip"]
    assert ControllerInfo.model_validate(block).grip is None
    jsonschema.validate(block, _schema())
