"""``hybridroute check``: certify the hypotheses of the period theorem, with evidence (docs/math.md §2–5).

    cert = certify(reduce_spec(load_spec("specs/slip.yaml")))
    cert.ok, cert.check("vector_field_reversible").status, cert.fix_dim, cert.bounds

Each hypothesis is one check (:data:`CHECK_IDS`); each says ``pass``/``fail``/``warn``/``undecided``,
how it was decided (an exact proof, numeric residuals, or both) and, when it fails, where.
"""

from __future__ import annotations

from .certify import certify, certify_spec
from .result import CHECK_IDS, METHODS, Certification, CheckResult, Counterexample, Impact

__all__ = ["CHECK_IDS", "METHODS", "Certification", "CheckResult", "Counterexample", "Impact", "certify",
           "certify_spec"]
