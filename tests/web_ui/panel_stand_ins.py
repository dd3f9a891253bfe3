"""Stand-ins for the console's controls in the tests that drive ``web_ui`` scripts without a
viser server (the pick-and-lift tests): only the attributes the scripts touch."""

from __future__ import annotations


class Slider:
    """A panel slider (``web_ui/panels/widgets.py``) as the scripts use it: a ``value`` and
    ``set_quietly`` (show a value without sending it).

    Args:
        v: Initial value (the slider's units, e.g. EMG activation in [0, 1]).
    """

    def __init__(self, v: float) -> None:
        self.value = v

    def set_quietly(self, v: float) -> None:
        self.value = v
