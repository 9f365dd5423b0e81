"""The expectations written into the shipped specs are the independent references of
bench/reference_values.py (plain scipy and closed forms, no hybridroute), and those references are
themselves cross-checked here by a second method. ``hybridroute report specs/`` then holds the tool
to them; the last test runs it."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from hybridroute.report import run_report
from hybridroute.spec import load_spec

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("reference_values", ROOT / "bench" / "reference_values.py")
assert _spec is not None and _spec.loader is not None
ref = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ref)


def _expected(name: str) -> dict[str, float]:
    e = load_spec(ROOT / "specs" / f"{name}.yaml").expect
    assert e is not None
    return {k: getattr(e, k).value for k in ("t_impact", "period", "theta_advance") if getattr(e, k) is not None}


def test_slip_expectations_are_the_plain_scipy_reference():
    got = ref.slip_period()
    # the reference integrates at rtol 1e-13 and comes back to gamma* after Delta = Phi and t_i more
    assert got["closure"] < 1e-11
    expected = _expected("slip")
    for key in ("t_impact", "period", "theta_advance"):
        # the spec holds the reference's digits (rtol 1e-15: printing and reading a float)
        assert_allclose(expected[key], got[key], rtol=1e-15, atol=0)


def test_spring_pendulum_expectations_are_the_closed_form():
    spec = load_spec(ROOT / "specs" / "spring_pendulum.yaml")
    p = {n: float(v) for n, v in spec.parameters}
    closed = ref.spring_pendulum_closed_form(p["m"], p["k"], p["r_w"], float(spec.momentum), float(spec.fixed_point[0]))
    expected = _expected("spring_pendulum")
    for key in ("t_impact", "period", "theta_advance"):
        assert_allclose(expected[key], closed[key], rtol=1e-15, atol=0)


def test_spring_pendulum_closed_form_against_cartesian_solve_ivp():
    # second method: integrate the oscillator in Cartesian coordinates (no polar form, no closed form)
    m, k, r_w, mu, r0 = 1.0, 4.0, 1.2, 3.0, 1.0
    closed = ref.spring_pendulum_closed_form(m, k, r_w, mu, r0)

    def wall(t: float, y: np.ndarray) -> float:
        return math.hypot(y[0], y[1]) - r_w

    wall.terminal, wall.direction = True, 1  # type: ignore[attr-defined]
    sol = solve_ivp(lambda t, y: [y[2], y[3], -k / m * y[0], -k / m * y[1]], (0, 5), [r0, 0, 0, mu / (m * r0)],
                    method="DOP853", rtol=1e-13, atol=1e-14, events=wall)
    t_i = sol.t_events[0][0]
    x, y = sol.y_events[0][0][:2]
    # both are accurate to ~1e-13; 1e-10 leaves room for the event location
    assert_allclose(2 * t_i, closed["period"], rtol=1e-10, atol=0)
    assert_allclose(2 * math.atan2(y, x), closed["theta_advance"], rtol=1e-10, atol=0)


def test_the_closed_form_refuses_a_wall_that_is_never_reached():
    # with mu = 1, r0 = 1 is the largest radius of the free orbit (r in [0.5, 1]): no impact at r_w = 1.2
    with pytest.raises(ValueError, match="not reached"):
        ref.spring_pendulum_closed_form(1.0, 4.0, 1.2, 1.0, 1.0)


@pytest.mark.slow
def test_report_on_the_shipped_specs_passes(tmp_path):
    # what the project's CI runs: every shipped spec is certified (or as its expect: says) and meets
    # its expectations, which come from the references above and from hand derivations in the specs
    report = run_report([ROOT / "specs"], tmp_path, jobs=2, plots=False)
    failures = {r.path: [c.message for c in r.failures] or r.error for r in report.failed}
    assert report.ok, failures
    doc = json.loads((tmp_path / "results.json").read_text())
    assert doc["total"] == len(list((ROOT / "specs").glob("*.yaml"))) and doc["failed"] == 0
