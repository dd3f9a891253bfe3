"""The benchmarks (``make bench`` = ``teleimpedance bench``; results in docs/benchmarks.md):
the plant and the suite runner (:mod:`bench.suite`), controller ticks
(:mod:`bench.controllers`), the haptics chain (:mod:`bench.haptics`), the engine headless and
paced (:mod:`bench.engine`), restarts (:mod:`bench.faults`), the engine under load
(:mod:`bench.load`), the viser console (:mod:`bench.console`) and a real browser
(:mod:`bench.browser`).

Not a runtime package: nothing in ``server/``, ``web_ui/``, ``wire/``, ``sim/`` or
``controllers/`` imports it (tests/test_layering.py); it drives them as their users do.
"""
