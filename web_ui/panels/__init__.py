"""The console's control panels, one module per panel (each builds its controls into the
current GUI container and mirrors the engine's ``state`` into them with ``sync``); composed
into tabs by :class:`web_ui.controls.Controls`. The shared pieces (range-checked controls,
the write gate) are :mod:`web_ui.panels.widgets`."""
