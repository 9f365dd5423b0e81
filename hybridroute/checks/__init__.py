"""``hybridroute check``: certify the hypotheses of the period theorem, with evidence (docs/math.md §2–5).

    cert = certify(reduce_spec(load_spec("specs/slip.yaml")))
    cert.ok, cert.check("vector_field_reversible").status, cert.fix_dim, cert.bounds

Each hypothesis is one check, registered once in :mod:`.registry` (:data:`CHECK_IDS`, in table
order); each says pass/fail/warn/undecided, how it was decided (an exact proof, numeric residuals,
or both) and, when it fails, where. The results (:mod:`.result`) are plain data and import no
library; attributes are imported lazily, so that showing a stored certification needs no sympy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .certification import certify, certify_spec
    from .registry import CHECK_IDS, REGISTRY
    from .result import Certification, CheckResult, Counterexample, FirstImpact

#: public name -> module that defines it
_PUBLIC = {
    "CHECK_IDS": "hybridroute.checks.registry",
    "REGISTRY": "hybridroute.checks.registry",
    "Certification": "hybridroute.checks.result",
    "CheckResult": "hybridroute.checks.result",
    "Counterexample": "hybridroute.checks.result",
    "FirstImpact": "hybridroute.checks.result",
    "certify": "hybridroute.checks.certification",
    "certify_spec": "hybridroute.checks.certification",
}

__all__ = ["CHECK_IDS", "REGISTRY", "Certification", "CheckResult", "Counterexample", "FirstImpact", "certify",
           "certify_spec"]


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'hybridroute.checks' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
