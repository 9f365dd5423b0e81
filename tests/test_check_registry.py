"""The registry of checks, the certification as plain data, and the warm ``check`` without sympy."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from types import SimpleNamespace

import pytest
from conftest import ROOT, SPECS

from hybridroute.checks import CHECK_IDS, REGISTRY, Certification, CheckResult, Counterexample, certify_spec
from hybridroute.checks.registry import Check, Input, Registry, Run
from hybridroute.spec import load_spec
from hybridroute.vocab import CheckStatus, Evidence

#: the stable ids, in table order, as README.md documents them (users filter on them in CI)
DOCUMENTED_IDS = ("lagrangian_regular", "cyclic_coordinate", "g_regular", "guard_cyclic", "reset_equivariant",
                  "momentum_preserved", "involution_F", "involution_Phi", "routhian_invariant",
                  "vector_field_reversible", "reset_matches_Phi", "guard_regular", "guard_transversal",
                  "first_crossing_is_impact", "zeno_reset_clear", "fixed_point_valid",
                  # controlled specs only (docs/math.md §7)
                  "decoupling_regular", "zero_dynamics_Phi_invariant", "input_reversal", "feedback_equivariant",
                  "hybrid_invariant")


def test_registered_ids_are_the_documented_ones_in_order() -> None:
    assert CHECK_IDS == DOCUMENTED_IDS == REGISTRY.ids
    readme = (ROOT / "README.md").read_text()
    assert all(f"`{cid}`" in readme for cid in CHECK_IDS)


def _fake(check_id: str, seen: list[str]) -> CheckResult:
    seen.append(check_id)
    return CheckResult(check_id, "pass", "symbolic", "holds")


def test_one_registration_adds_a_check_that_applies_to_some_specs() -> None:
    registry = Registry()
    seen: list[str] = []
    registry.register(Check("second", 20, lambda run: _fake("second", seen)))
    registry.register(Check("first", 10, lambda run: _fake("first", seen)))
    registry.register(Check("controlled_only", 15, lambda run: _fake("controlled_only", seen),
                            applies=lambda spec: spec.name.startswith("controlled")))
    plain, controlled = SimpleNamespace(name="slip"), SimpleNamespace(name="controlled_slip")
    assert [c.id for c in registry.for_spec(plain)] == ["first", "second"]  # type: ignore[arg-type]
    assert [c.id for c in registry.for_spec(controlled)] == ["first", "controlled_only", "second"]  # type: ignore[arg-type]
    run = Run(SimpleNamespace(system=object()), registry)  # type: ignore[arg-type]
    results = run.run_all(registry.for_spec(controlled))  # type: ignore[arg-type]
    assert [r.id for r in results] == ["first", "controlled_only", "second"] == seen


def test_registration_refuses_what_would_be_ambiguous() -> None:
    registry = Registry()
    registry.register(Check("a", 10, lambda run: _fake("a", [])))
    with pytest.raises(ValueError, match="already registered"):
        registry.register(Check("a", 20, lambda run: _fake("a", [])))
    with pytest.raises(ValueError, match="taken by 'a'"):
        registry.register(Check("b", 10, lambda run: _fake("b", [])))
    with pytest.raises(ValueError, match="unregistered"):
        registry.register(Check("c", 30, lambda run: _fake("c", []), reads=("zzz",)))


def test_a_check_reads_only_what_it_declared_and_is_undecided_without_a_reduction() -> None:
    registry = Registry()
    registry.register(Check("a", 10, lambda run: _fake("a", [])))
    # reads the result of "a" without declaring it
    registry.register(Check("b", 20, lambda run: run.result("a")))
    # needs the system (declared): not run when the reduction failed
    registry.register(Check("c", 30, lambda run: _fake("c", []), needs=frozenset({Input.system})))
    run = Run(SimpleNamespace(system=None, reduction_error="theta is not cyclic"), registry)  # type: ignore[arg-type]
    with pytest.raises(RuntimeError, match="without declaring it"):
        run.run_all(registry.checks)
    out = run.run_all([registry.get("a"), registry.get("c")])
    assert out[1].status == CheckStatus.undecided and out[1].method == Evidence.none
    assert "the Routh reduction failed (theta is not cyclic)" in out[1].detail


def test_check_result_takes_the_user_facing_strings_and_refuses_others() -> None:
    r = CheckResult("x", "warn", "symbolic+numeric", "d")
    assert r.status is CheckStatus.warn and r.method is Evidence.both
    assert r.to_dict()["status"] == "warn" and type(r.to_dict()["method"]) is str
    with pytest.raises(ValueError):
        CheckResult("x", "passed", "symbolic", "d")
    with pytest.raises(ValueError):
        CheckResult("x", "pass", "exact", "d")


@pytest.fixture(scope="module")
def bouncing_ball() -> Certification:
    # a certification with a failing check (reset_matches_Phi, with a counterexample), an impact
    # point, a warning and both kinds of bounds: every part of the data
    return certify_spec(load_spec(SPECS / "bouncing_ball.yaml"))


def test_certification_round_trips_through_json_exactly(bouncing_ball: Certification) -> None:
    cert = bouncing_ball
    assert any(c.counterexample is not None for c in cert.checks) and cert.impact is not None
    text = json.dumps(cert.to_dict())
    back = Certification.from_dict(json.loads(text))
    assert back == cert
    assert json.dumps(back.to_dict()) == text
    # non-finite residuals (fixed_point_valid reports inf where X is undefined) survive too
    odd = CheckResult("fixed_point_valid", "fail", "symbolic", "X undefined",
                      Counterexample({"x": -0.0}, math.inf, "x_dot"), max_residual=1e-300, min_value=5e-324)
    assert CheckResult.from_dict(json.loads(json.dumps(odd.to_dict()))) == odd
    with pytest.raises(KeyError):
        Certification.from_dict({"spec": "x"})


def test_warm_check_imports_neither_sympy_nor_mpmath_nor_scipy(tmp_path) -> None:
    """The second ``hybridroute check specs/slip.yaml`` shows the stored certification; the
    process, at the end of the command, has not imported the symbolic or numeric libraries."""
    code = (
        "import json, sys\n"
        "from hybridroute.cli.main import main\n"
        "sys.argv = ['hybridroute', 'check', sys.argv[1]]\n"
        "try:\n    main()\nexcept SystemExit:\n    pass\n"
        "print('MODULES ' + json.dumps(sorted({m.split('.')[0] for m in sys.modules})))\n"
    )
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path), "COLUMNS": "120"}
    env.pop("HYBRIDROUTE_NO_CACHE", None)
    runs = [subprocess.run([sys.executable, "-c", code, str(SPECS / "slip.yaml")], capture_output=True, text=True,
                           env=env, timeout=300, cwd=ROOT) for _ in range(2)]
    for out in runs:
        assert out.returncode == 0, out.stderr
    modules = [set(json.loads(out.stdout.rsplit("MODULES ", 1)[1])) for out in runs]
    assert "sympy" in modules[0]  # the first run certified the spec: the test can see an import
    assert "stored result" in runs[1].stdout
    assert not modules[1] & {"sympy", "mpmath", "scipy"}
    # what is shown from the cache is what the first run showed (wall times aside)
    first, second = (out.stdout.split("MODULES ")[0].split("(stored result")[0] for out in runs)
    # the last line of a table gives the wall time of the certification, the same number in both
    assert first.rstrip() == second.rstrip()
