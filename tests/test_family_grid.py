"""The grid's names: which components of gamma* are free in Fix(Phi), against the symbolic
parametrisation of Fix(Phi) (hybridroute.symbolic.involution.fixed_set, a sympy solve of Phi(s) = s,
independent of the numeric projector (I + DPhi)/2 the family uses); and the axes' values."""

from __future__ import annotations

import pytest
from conftest import ROOT, shipped_specs
from numpy.testing import assert_allclose

import hybridroute.spec  # noqa: F401  (the spec reader before the symbolic stage: import order)
from hybridroute.analysis.simulate import start_state
from hybridroute.cache import load_model, reduce_file
from hybridroute.family.grid import Axis, FamilyInputError, Grid, check_names, free_components, parse_vary
from hybridroute.symbolic.involution import fixed_set

SPECS = [*shipped_specs(), ROOT / "tests" / "specs" / "gain_oscillators.yaml"]


@pytest.mark.parametrize("path", SPECS, ids=lambda p: p.stem)
def test_free_components_are_the_parametrisation_s(path) -> None:
    model = load_model(path)
    param = fixed_set(reduce_file(path)).parametrisation
    assert param is not None
    assert free_components(model) == param.free
    # the completion a member uses (start_state) is the parametrised point of Fix(Phi); both are
    # exact up to rounding (a linear involution: one Gauss-Newton step)
    values = [v + 0.01 * (k + 1) for k, v in enumerate(model.fixed_point[model.state_names.index(n)]
                                                      for n in param.free)]
    given = dict(zip(param.free, values, strict=True))
    assert_allclose(start_state(model.bind(), model, given), param(*values), atol=1e-12)


def test_dependent_components_together() -> None:
    model = load_model(ROOT / "specs" / "slip.yaml")
    check_names(model, ["xi", "phi_dot", "mu", "kappa"], "--vary")
    with pytest.raises(FamilyInputError, match="named twice"):
        check_names(model, ["xi", "xi"], "--vary")


def test_axis_values_and_grid_order() -> None:
    a = parse_vary("xi=0.8:0.9:3")
    assert a == Axis("xi", 0.8, 0.9, 3)
    assert_allclose(a.values, [0.8, 0.85, 0.9], rtol=0, atol=1e-15)
    assert parse_vary(" mu = 1:1:1 ".replace(" ", "")).values == (1.0,)
    g = Grid((parse_vary("a=0:1:2"), parse_vary("b=0:2:3")))
    assert list(g.indices()) == [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2)]
    assert g.point((1, 2)) == {"a": 1.0, "b": 2.0} and g.size == 6


def test_pool_workers_need_no_sympy() -> None:
    # the pool's forkserver imports hybridroute.family.engines (and the worker rebuilds the model from
    # plain data): neither may pull in sympy, which costs ~1 s per process and is not needed
    import subprocess
    import sys

    code = ("import sys, hybridroute.family.engines, hybridroute.processes; "
            "from hybridroute.numeric.model import NumericModel; print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
