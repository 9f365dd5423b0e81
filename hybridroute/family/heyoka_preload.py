"""The first module the heyoka engine's forkserver imports (:data:`~hybridroute.family.heyoka_engine.PRELOAD`):
heyoka, without its sympy interoperability.

heyoka imports sympy when it can, for ``from_sympy`` and ``to_sympy``: 0.24 s of the 0.55 s a
worker's server spends importing, and a worker never converts expressions (it receives them as
heyoka's, pickled in the :class:`~hybridroute.family.heyoka_engine.Blueprint`). So sympy is
hidden while heyoka is imported, and only then: afterwards ``import sympy`` works in the server
and its workers as anywhere (a forkserver is one per process, and another pool may share it).
"""

from __future__ import annotations

import sys


def import_heyoka_without_sympy() -> None:
    """Import heyoka with sympy hidden, unless sympy or heyoka is already imported."""
    if "heyoka" in sys.modules or "sympy" in sys.modules:
        return
    sys.modules["sympy"] = None  # type: ignore[assignment]  # the import system's "not importable"
    try:
        import heyoka  # noqa: F401
    except ImportError:
        pass  # not installed: the engine says so where it is used (require_heyoka)
    finally:
        del sys.modules["sympy"]


import_heyoka_without_sympy()
