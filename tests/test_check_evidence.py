"""The evidence engine of ``check``: the numeric fallback fails when it should, symbolic work is
time-bounded (a hanging simplify never hangs the command), and sampling lands where it claims."""

from __future__ import annotations

import random
import time

import mpmath
import pytest
import sympy
from numpy.testing import assert_allclose

from hybridroute.checks import certify
from hybridroute.checks.domain import box_points, find_chart, project_onto_surface
from hybridroute.checks.evidence import Pair, compile_mpmath, decide, evaluate, simplify_to_zero
from hybridroute.options import CheckOptions
from hybridroute.spec import parse_spec
from hybridroute.symbolic.routh import reduce_spec

x, y = sympy.symbols("x y", real=True)


def points(n: int, seed: int = 0, low: float = 0.2, high: float = 2.0) -> tuple:
    rng = random.Random(seed)
    return tuple((mpmath.mpf(rng.uniform(low, high)),) for _ in range(n))


def test_numeric_fallback_fails_on_a_false_identity() -> None:
    # sin² + cos² = 1 + x·1e-20 is false by 1e-20·x: invisible in double precision, plain at 50 digits
    lhs = sympy.sin(x) ** 2 + sympy.cos(x) ** 2
    rhs = 1 + x / sympy.Integer(10) ** 20
    ev = decide([Pair("trig", lhs, rhs)], [x], points(16), ["x"], digits=50, seconds=0)
    assert ev.holds is False and ev.method == "numeric"
    assert ev.symbolic.timed_out  # seconds=0 allows no symbolic work at all
    ce = ev.numeric.counterexample
    assert ce is not None and ce.component == "trig"
    assert_allclose(ce.residual, ce.point["x"] * 1e-20, rtol=1e-9)
    # the same identity at 15 digits is below the threshold 10^-7: numeric "holds" (evidence, not proof)
    assert decide([Pair("trig", lhs, rhs)], [x], points(16), ["x"], digits=15, seconds=0).holds is True


def test_true_identity_is_proved_or_evidenced() -> None:
    pair = Pair("trig", sympy.sin(x) ** 2 + sympy.cos(x) ** 2, sympy.Integer(1))
    proved = decide([pair], [x], points(8), ["x"], digits=50, seconds=10)
    assert (proved.holds, proved.method, proved.symbolic.proven) == (True, "symbolic+numeric", True)
    sampled = decide([pair], [x], points(8), ["x"], digits=50, seconds=0)
    assert (sampled.holds, sampled.method, sampled.symbolic.proven) == (True, "numeric", False)
    assert sampled.numeric.points == 8 and sampled.numeric.max_residual < 1e-45


def test_points_where_an_expression_is_not_real_are_skipped_and_counted() -> None:
    # log(x²) = 2 log(x) holds for x > 0; for x < 0 the right side is complex, so the point is skipped
    pts = points(20, low=-2.0, high=2.0)
    negative = sum(1 for (v,) in pts if v < 0)
    ev = decide([Pair("log", sympy.log(x**2), 2 * sympy.log(x))], [x], pts, ["x"], digits=50, seconds=0)
    assert ev.holds is True
    assert (ev.numeric.points, ev.numeric.skipped) == (20 - negative, negative)
    assert negative > 0


def _spin(seconds: float) -> None:
    """Burn CPU for ``seconds`` of wall time: the bounds count CPU time, which a sleep does not use."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        pass


def test_a_hanging_simplify_is_cut_off(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sympy, "simplify", lambda e, *a, **k: _spin(60))
    started = time.monotonic()
    out = simplify_to_zero([("a", sympy.sin(x) ** 2 + sympy.cos(x) ** 2 - 1), ("b", sympy.tan(x) - 1)], 0.3)
    # 0.3 s for the whole attempt; 5 s of slack for a loaded 2-core machine
    assert time.monotonic() - started < 5
    assert out.timed_out and not out.proven and len(out.remaining) == 2


# R has the term μ(sin²x + cos²x − 1)ẋ, zero only by a trigonometric identity: with a sleeping simplify
# the symbolic proof of R∘Φ = R runs out of time and numeric evidence decides.
TRIG = """\
hybridroute: 1
name: trig_zero
coordinates: [x, theta]
cyclic: theta
parameters: {k: 4.0, xw: 0.3}
lagrangian: x_dot**2/2 + (theta_dot + (sin(x)**2 + cos(x)**2 - 1)*x_dot)**2/2 - k*x**2/2
momentum: 0.8
guard: {h: x - xw}
reset: {x_dot: -x_dot}
involution: {x: x}
fixed_point: {x: -0.5}
check: {timeout: 0.2, samples: 16}
"""


@pytest.mark.slow
def test_certify_with_a_hanging_simplify_finishes_on_numeric_evidence(monkeypatch: pytest.MonkeyPatch) -> None:
    spec = parse_spec(TRIG, "trig.yaml")
    monkeypatch.setattr(sympy, "simplify", lambda e, *a, **k: _spin(60))
    started = time.monotonic()
    system = reduce_spec(spec, seconds=0.2)
    cert = certify(system)
    # about 15 bounded attempts of 0.2 s plus the flow; 40 s is generous for a loaded machine
    assert time.monotonic() - started < 40
    inv = cert.check("routhian_invariant")
    assert inv.status == "pass" and inv.method == "numeric" and inv.timed_out
    assert inv.points == 16 and inv.max_residual is not None and inv.max_residual < 1e-40
    assert cert.ok


def test_tiny_timeout_still_certifies_on_numeric_evidence() -> None:
    spec = parse_spec(TRIG, "trig.yaml")
    cert = certify(reduce_spec(spec, seconds=0.2), CheckOptions(timeout=1e-3, samples=16))
    assert cert.ok
    assert cert.check("routhian_invariant").method in ("numeric", "symbolic+numeric")


def test_cse_and_plain_lambdify_agree() -> None:
    exprs = [sympy.sin(x * y) ** 2 + sympy.exp(x) * sympy.sin(x * y), sympy.sqrt(x**2 + y**2) / (1 + x * y)]
    with_cse = compile_mpmath([x, y], exprs, cse=True)
    without = compile_mpmath([x, y], exprs, cse=False)
    rng = random.Random(1)
    for _ in range(10):
        p = (mpmath.mpf(rng.uniform(-2, 2)), mpmath.mpf(rng.uniform(-2, 2)))
        a, b = evaluate(with_cse, p, 50), evaluate(without, p, 50)
        assert a is not None and b is not None
        # same operations in a different order: equal to the 50-digit rounding
        assert all(abs(u - v) <= mpmath.mpf(10) ** -45 * max(1, abs(u)) for u, v in zip(a, b, strict=True))


def test_compile_refuses_stray_symbols() -> None:
    with pytest.raises(ValueError, match="not variables"):
        compile_mpmath([x], [x + y])


def test_projected_points_lie_on_a_curved_surface() -> None:
    h = x**2 + 2 * y**2 - 1  # an ellipse: no variable has a unique closed-form solution
    starts = box_points([0.5, 0.5], [0.4, 0.4], 20, random.Random(0))
    on_s, failed = project_onto_surface(h, [x, y], starts, 50)
    assert failed == 0 and len(on_s) == 20
    for px, py in on_s:
        assert abs(px**2 + 2 * py**2 - 1) < mpmath.mpf(10) ** -40
    assert find_chart(h, [x, y], 1.0) is None  # x = ±sqrt(1 − 2y²): two branches
    chart = find_chart(x - 3 * y + 1, [x, y], 1.0)
    assert chart is not None and chart.variable == x and chart.solution == 3 * y - 1


def test_numeric_evidence_that_runs_too_long_is_undecided(monkeypatch: pytest.MonkeyPatch) -> None:
    from hybridroute.checks import evidence

    monkeypatch.setattr(evidence, "numeric_seconds", lambda seconds: 0.3)
    monkeypatch.setattr(evidence, "residuals", lambda *a, **k: _spin(60))
    started = time.monotonic()
    ev = decide([Pair("trig", sympy.sin(x) ** 2, 1 - sympy.cos(x) ** 2)], [x], points(4), ["x"], digits=50,
                seconds=0)
    assert time.monotonic() - started < 5  # 0.3 s bound, slack for a loaded machine
    assert (ev.holds, ev.method) == (None, "none")
    assert "numeric evaluation ran out of time" in ev.note
