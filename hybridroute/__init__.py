"""hybridroute: periodic orbits of simple hybrid Routhian systems, computed, not assumed.

The pipeline (one frozen dataclass to the next; see docs/math.md for the notation)::

    spec = hybridroute.load_spec("specs/slip.yaml")      # YAML -> Spec
    system = hybridroute.reduce_spec(spec)               # Routh reduction -> ReducedSystem

Attributes are imported lazily so that ``hybridroute --help`` does not pay for sympy and scipy.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: public name -> module that defines it
_PUBLIC = {
    "load_spec": "hybridroute.spec",
    "parse_spec": "hybridroute.spec",
    "Spec": "hybridroute.spec",
    "reduce_spec": "hybridroute.symbolic.routh",
    "ReducedSystem": "hybridroute.symbolic.routh",
    "certify": "hybridroute.checks.certification",
    "Certification": "hybridroute.checks.result",
    "compile_system": "hybridroute.numeric.compile",
    "compiled_model": "hybridroute.numeric.compile",
    "NumericModel": "hybridroute.numeric.model",
    "HybridSystem": "hybridroute.numeric.system",
    "simulate": "hybridroute.analysis.simulate",
    "SimulationResult": "hybridroute.analysis.result",
    "parse_expression": "hybridroute.spec.expr",
    "json_schema": "hybridroute.spec.format",
    "HybridRouteError": "hybridroute.errors",
    "SpecError": "hybridroute.errors",
    "SpecProblem": "hybridroute.errors",
}

__all__ = sorted(_PUBLIC) + ["__version__"]


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'hybridroute' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
