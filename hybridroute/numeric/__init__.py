"""The numeric stage: the hybrid-system interface (:mod:`.system`), the sympy-free model of
generated code and its compiled systems (:mod:`.model`), code generation (:mod:`.codegen`) and
compilation from a reduced system (:mod:`.compile`, which needs sympy).

Names are imported lazily, so that ``hybridroute.numeric.model`` costs no sympy import.
"""

from __future__ import annotations

import importlib
from typing import Any

_PUBLIC = {
    "HybridSystem": "hybridroute.numeric.system",
    "NumericModel": "hybridroute.numeric.model",
    "CompiledSystem": "hybridroute.numeric.model",
    "compile_system": "hybridroute.numeric.compile",
    "compile_model": "hybridroute.numeric.compile",
    "compiled_model": "hybridroute.numeric.compile",
    "ThetaDependenceError": "hybridroute.numeric.compile",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'hybridroute.numeric' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


def __dir__() -> list[str]:
    return __all__
