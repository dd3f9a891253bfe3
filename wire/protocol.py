"""The wire protocol: key expressions, schema version, rates and the one JSON codec.

Every Zenoh key of an engine instance lives under ``teleimpedance/<instance>/``; the
documentation of each key (payload, rate, units) is docs/protocol.md. Nothing else in the
code spells a key string: use :class:`Keys`.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from typing import Any

import msgspec

#: Version of every payload schema on the bus (state, haptics, events, commands, info).
SCHEMA = 2
#: Root of all key expressions.
ROOT = "teleimpedance"
#: Default instance id.
DEFAULT_INSTANCE = "sim0"
#: Default engine listen endpoint (loopback only).
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"

#: Publication rates [Hz] of the engine's output streams (control runs at 1 kHz).
STATE_HZ = 100.0
CUFF_HZ = 250.0
VIBRO_BLOCK_HZ = 100.0
VIZ_HZ = 50.0

#: Command suffixes under ``cmd/`` accepted by the engine.
COMMANDS = ("emg", "controller", "disturbance", "scenario", "arm", "reset", "intent", "record")

#: Largest accepted command payload [bytes] (a 200 ms raw EMG block is ~10 kB of JSON).
MAX_COMMAND_BYTES = 65536

_INSTANCE_RE = re.compile(r"^[A-Za-z0-9_\-]{1,64}$")


def check_instance(instance: str) -> str:
    """Validate an instance id (letters, digits, ``_``, ``-``; 1-64 chars)."""
    if not _INSTANCE_RE.match(instance):
        raise ValueError(f"instance id {instance!r} invalid: use 1-64 letters, digits, '_' or '-'")
    return instance


@dataclass(frozen=True)
class Keys:
    """All key expressions of one engine instance.

    Attributes:
        instance: Instance id (default ``sim0``).
    """

    instance: str = DEFAULT_INSTANCE

    def __post_init__(self) -> None:
        check_instance(self.instance)

    @property
    def prefix(self) -> str:
        return f"{ROOT}/{self.instance}"

    @property
    def state(self) -> str:
        return f"{self.prefix}/state"

    @property
    def cuff(self) -> str:
        return f"{self.prefix}/haptics/cuff"

    @property
    def vibro(self) -> str:
        return f"{self.prefix}/haptics/vibro"

    @property
    def viz(self) -> str:
        return f"{self.prefix}/viz"

    @property
    def events(self) -> str:
        return f"{self.prefix}/events"

    @property
    def info(self) -> str:
        return f"{self.prefix}/info"

    @property
    def alive(self) -> str:
        return f"{self.prefix}/alive/engine"

    def cmd(self, name: str) -> str:
        """Key of command `name` (one of :data:`COMMANDS`)."""
        if name not in COMMANDS:
            raise ValueError(f"unknown command {name!r}; choose one of {list(COMMANDS)}")
        return f"{self.prefix}/cmd/{name}"

    @property
    def cmd_all(self) -> str:
        return f"{self.prefix}/cmd/*"

    def command_of(self, key: str) -> str | None:
        """Command name of a received key, or None if `key` is not a command key."""
        head = f"{self.prefix}/cmd/"
        if key.startswith(head) and key[len(head) :] in COMMANDS:
            return key[len(head) :]
        return None

    def published(self) -> dict[str, str]:
        """Name -> key of every stream the engine publishes."""
        return {
            "state": self.state,
            "haptics/cuff": self.cuff,
            "haptics/vibro": self.vibro,
            "viz": self.viz,
            "events": self.events,
        }


def _clean(x: Any) -> Any:
    """Replace non-finite floats by None, recursively (JSON has no NaN)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    return x


def _builtin(x: Any) -> Any:
    """msgspec's hook for what it does not encode itself: numpy scalars (``np.float64`` is a
    float to :mod:`json` but not to msgspec) become Python numbers."""
    item = getattr(x, "item", None)
    if callable(item):
        return item()
    raise TypeError(f"cannot encode {type(x).__name__}")


#: msgspec's C encoder: ~4 us for a state message where :func:`json.dumps` takes ~30 us
#: (~125 us with the engine loop's cold caches, docs/engine.md "Staggered periodic jobs").
#: Non-finite floats become ``null`` as :func:`_clean` makes them; dict keys become strings.
_ENCODER = msgspec.json.Encoder(enc_hook=_builtin)


def encode(message: dict[str, Any]) -> bytes:
    """The one codec of the bus: compact UTF-8 JSON, non-finite floats as ``null``. Encoded by
    msgspec; what it refuses (an integer beyond 64 bits, an object it does not know) goes
    through :mod:`json` as before, so both give the same decoded message."""
    try:
        return _ENCODER.encode(message)
    except (TypeError, OverflowError, ValueError, msgspec.MsgspecError):
        pass
    try:
        return json.dumps(message, separators=(",", ":"), allow_nan=False).encode()
    except ValueError:
        return json.dumps(_clean(message), separators=(",", ":"), allow_nan=False).encode()


def decode(payload: bytes) -> Any:
    """Inverse of :func:`encode` (raises ValueError on invalid JSON)."""
    return json.loads(payload)
