"""The spec: YAML text → a validated, immutable :class:`Spec`.

Modules: :mod:`.yamlio` (strict YAML with locations), :mod:`.format` (the field table that
generates both the structural validation and the JSON Schema), :mod:`.expr` (expressions through
an ``ast`` allow-list), :mod:`.model` (the :class:`Spec`), :mod:`.build` (meaning: names,
values, γ*, every problem at once).
"""

from .build import load_spec, parse_spec
from .model import MU, Expectations, FamilyDeclaration, FamilyExpectations, Spec, Tolerance

__all__ = ["MU", "Expectations", "FamilyDeclaration", "FamilyExpectations", "Spec", "Tolerance", "load_spec",
           "parse_spec"]
