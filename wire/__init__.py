"""The engine's wire protocol, shared by every side of the bus (engine, REST API, console,
tests, tools): Zenoh keys, schema version and codec (:mod:`wire.protocol`), the commands and
their validation (:mod:`wire.commands`), the typed outbound messages ``state``/``info``/
``events`` (:mod:`wire.messages`) and the bus client (:mod:`wire.bus`).

Imports no ``server`` and no ``web_ui`` module (tests/test_layering.py); the engine's own side
of the bus is :mod:`server.engine_bus`.
"""
