"""Import the real ``controllers`` package, not ``tests/controllers``.

``tests/`` is on ``sys.path`` (its conftest), so with the ``pytest`` entry point the folder
``tests/controllers`` would shadow the package as a namespace package (``python -m pytest``,
used by ``make test``, puts the repository first and is unaffected).
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = str(Path(__file__).resolve().parents[3])
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)
_pkg = sys.modules.get("controllers")
if _pkg is not None and getattr(_pkg, "__file__", None) is None:
    for name in [m for m in sys.modules if m == "controllers" or m.startswith("controllers.")]:
        del sys.modules[name]
