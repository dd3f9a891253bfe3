"""The processes and their entry points: the ``teleimpedance`` CLI (:mod:`launcher.cli`),
``teleimpedance serve`` (:mod:`launcher.supervisor`: the engine as a supervised child plus the
console process) and the console process itself (:mod:`launcher.console_process`: REST API
and viser console on one bus client).

The only package that imports both ``server/`` and ``web_ui/``: it composes them, so that
neither has to import the other (tests/test_layering.py).
"""
