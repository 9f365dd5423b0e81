"""Every field set to every kind of wrong value gives a SpecError (or a valid Spec), never a crash.

A systematic sweep rather than hand-picked cases: this is how ``expect: {checks: 5}`` was found to
raise AttributeError.
"""

from __future__ import annotations

import copy
from typing import Any

import pytest
import yaml
from test_spec_errors import BASE

from hybridroute.errors import SpecError
from hybridroute.spec import Spec, parse_spec
from hybridroute.spec.format import field_paths

VALUES: list[Any] = [None, 0, -3, 1.5, True, "", "x", "r_dot", "__import__('os')", "1/0", [], [1], ["r"],
                     {}, {"a": 1}, {"value": "x"}]

BASE_DATA = yaml.safe_load(BASE)
BASE_DATA.update({"simulation": {"periods": 2}, "check": {"samples": 4}, "expect": {"period": 1.0}})
PATHS = [p for p, _ in field_paths()] + ["parameters.m", "reset.r_dot", "involution.r", "fixed_point.r"]


def with_value(path: str, value: Any) -> dict[str, Any]:
    data = copy.deepcopy(BASE_DATA)
    node = data
    *parents, last = path.split(".")
    for p in parents:
        if not isinstance(node.get(p), dict):
            node[p] = {}
        node = node[p]
    node[last] = value
    return data


@pytest.mark.parametrize("path", PATHS)
def test_wrong_values_never_crash(path: str) -> None:
    for value in VALUES:
        text = yaml.safe_dump(with_value(path, value), sort_keys=False)
        try:
            result = parse_spec(text, "sweep.yaml")
        except SpecError as exc:
            assert exc.problems and all(p.line >= 1 and p.col >= 1 for p in exc.problems)
        else:
            assert isinstance(result, Spec)


@pytest.mark.parametrize("lagrangian", [
    "0", "r", "r_dot", "theta_dot", "r*theta_dot", "theta_dot**2", "r_dot**2", "exp(theta_dot)",
    "theta_dot**3", "r_dot**2 + theta_dot**2 + theta", "1/r_dot + theta_dot**2", "r_dot**2/2 + Abs(theta_dot)",
    "r_dot**2/2 + sqrt(theta_dot)", "r_dot**2/2 + theta_dot**4/4", "(r_dot*theta_dot)**2",
])
def test_odd_lagrangians_reduce_or_give_a_spec_error(lagrangian: str) -> None:
    """Degenerate Lagrangians end in a located SpecError from the reduction, never a crash."""
    from hybridroute.symbolic.routh import ReducedSystem, reduce_spec

    spec = parse_spec(BASE.replace("lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2",
                                   f"lagrangian: {lagrangian}"), "odd.yaml")
    try:
        assert isinstance(reduce_spec(spec, seconds=2.0), ReducedSystem)
    except SpecError as exc:
        assert all(p.line >= 1 for p in exc.problems)
