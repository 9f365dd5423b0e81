"""Fuzzing the spec reader with hypothesis: grammar-aware expressions, mutated expression text,
and mutated specs. The invariant (fuzz_strategies.outcome): every input ends with a value or the
project's own error, every problem located, within its CPU-time budget; a value is finite and
real. Profiles are in conftest.py (``ci`` by default: 3 x 800 examples; ``manual`` by
HYBRIDROUTE_FUZZ_PROFILE=manual); bench/fuzz_spec.py runs 10^5 inputs and counts the outcomes.
"""

from __future__ import annotations

from fuzz_strategies import EXPRESSIONS, expression_outcome, mutated_specs, mutated_text, spec_outcome
from hypothesis import given


@given(EXPRESSIONS)
def test_generated_expressions_end_with_a_value_or_a_located_refusal(text: str) -> None:
    expression_outcome(text)


@given(mutated_text(EXPRESSIONS))
def test_mutated_expressions_end_with_a_value_or_a_located_refusal(text: str) -> None:
    expression_outcome(text)


@given(mutated_specs())
def test_mutated_specs_end_with_a_spec_or_located_problems(text: str) -> None:
    spec_outcome(text)
