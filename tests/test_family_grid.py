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

SPECS = [*(p for p in shipped_specs() if "control:" not in p.read_text()), ROOT / "tests" / "specs" / "gain_oscillators.yaml"]
#: controlled specs: the family lives on Z ∩ Fix(Phi) (docs/math.md §7); the components that vary on it,
#: by hand: Fix(Phi) frees (xi, phi_dot) for the SLIP and Z fixes xi = h(0) = a; for the tail Fix(Phi) frees
#: (xi, psi, phi_dot) and Z ties xi = a + c psi**2, which varies with psi at psi* = 0.2 (2 c psi* != 0)
CONTROLLED = {"slip_hzd.yaml": ("phi_dot",), "slip_hzd_asymmetric.yaml": ("phi_dot",),
              "slip_hzd_tail.yaml": ("xi", "psi", "phi_dot")}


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


@pytest.mark.parametrize("name", sorted(CONTROLLED))
def test_free_components_of_a_controlled_spec_are_those_of_Z_and_Fix_Phi(name: str) -> None:
    model = load_model(ROOT / "specs" / name)
    assert free_components(model) == CONTROLLED[name]
    if name == "slip_hzd_tail.yaml":  # xi and psi are one coordinate of Z ∩ Fix(Phi): not both axes
        with pytest.raises(FamilyInputError, match="not independent"):
            check_names(model, ["xi", "psi"], "--vary")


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
