"""The heyoka engine (the ``fast`` extra) against the reference engine, member by member.

The reference is :func:`hybridroute.family.member.evaluate_member` (``simulate`` on scipy's
DOP853 with the flow's own event scan); the heyoka engine integrates with a Taylor method and
heyoka's event detection, a second method. Independent references besides: the SLIP's t_i from
plain ``solve_ivp`` (tests/reference_systems.py), its spectrum {−1, 1, 1} (Δ = Φ on S gives
P∘P = id, docs/math.md §5), the near-miss member's t_i from a solve_ivp with a step bound that
cannot step over the excursion, and the bouncing ball's free-fall time and accumulation time in
closed form.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from reference_systems import SLIP_G, SLIP_L0, SLIP_M, leg_length_event, slip_rhs
from scipy.integrate import solve_ivp

import hybridroute as hr
from hybridroute.errors import HybridRouteError
from hybridroute.family.member import MemberResult, evaluate_member
from hybridroute.numeric.compile import compiled_model
from hybridroute.poincare.spectrum import TAU_MAX, TAU_MIN, eigen_distance
from hybridroute.symbolic.routh import reduce_spec
from hybridroute.vocab import Direction

HAVE_HEYOKA = importlib.util.find_spec("heyoka") is not None
needs_heyoka = pytest.mark.skipif(not HAVE_HEYOKA, reason="heyoka is not installed (the optional 'fast' extra)")

#: (ξ*, φ̇*) = (0.924, 1.458) at κ = NEAR_KAPPA: the first rise of ξ passes l₀ = 1 by only 2e-5
#: (found in writing this test by brentq on the peak of ξ, rtol 1e-13). At the spec's κ = 200
#: the same start stays 1.3e-4 *below* l₀ on its first rise; 2e-5 above needs κ ≈ 200.44.
NEAR_KAPPA = 200.43917598897985
NEAR_T = 0.2257293445  # t_i there: the brief excursion, not the crossing at t ≈ 0.509 after it


@pytest.fixture(scope="module")
def slip():
    from hybridroute.family.heyoka_engine import HeyokaEngine

    system = reduce_spec(hr.load_spec("specs/slip.yaml"))
    model = compiled_model(system)
    return model, HeyokaEngine(system), dataclasses.replace(model.options, periods=1)


def _eig(m: MemberResult) -> np.ndarray:
    return np.array([complex(re, im) for re, im in m.eigenvalues])


def assert_same_member(ref: MemberResult, fast: MemberResult) -> None:
    """Same outcome, verdict, counts, bounds; numbers to the accuracy of the reference's integration."""
    assert fast.outcome == ref.outcome, (ref.error, fast.error)
    assert fast.verdict == ref.verdict
    assert (fast.Lambda0, fast.Lambda1) == (ref.Lambda0, ref.Lambda1)
    assert fast.bounds == ref.bounds
    # the reference integrates at rtol 1e-10 and locates the impact by Newton on its dense output; heyoka
    # at tol 1e-12 (min(rtol, atol)): t_i agree to ~5e-11 relative on this grid, 1e-9 is the brief's bound
    for name in ("t_impact", "period", "theta_advance"):
        a, b = getattr(ref, name), getattr(fast, name)
        assert (a is None) == (b is None), name
        if a is not None:
            assert_allclose(b, a, rtol=1e-9, err_msg=name)
    # Δ(s⁻) − Φ(s⁻) is evaluated from the generated code at two s⁻ that agree to ~1e-10: 1e-9 absolute
    if ref.residual is not None:
        assert_allclose(fast.residual, ref.residual, atol=1e-9)
    assert len(fast.eigenvalues) == len(ref.eigenvalues)
    if ref.eigenvalues:
        # matched one to one (eigen_distance): the double eigenvalue 1 of the SLIP is a Jordan block whose
        # computed values move by ~sqrt(error) ~ 1e-5 at rtol 1e-10 in the reference (1e-12 measured here)
        assert eigen_distance(_eig(ref), _eig(fast)) <= 1e-5
        # τ: the same rule on each engine's own finite differences, so both lie in [TAU_MIN, TAU_MAX]
        assert TAU_MIN <= fast.tolerance <= TAU_MAX and TAU_MIN <= ref.tolerance <= TAU_MAX
    if ref.closure_error is not None:
        # both closures are integration error (the orbit is periodic): within the periodicity threshold
        assert fast.closure_error is not None and fast.closure_error <= max(ref.closure_error, 1e-9)


def reference_t_impact(xi: float, phid: float, kappa: float = 200.0, max_step: float = np.inf) -> float:
    sol = solve_ivp(lambda t, s: slip_rhs(t, s, SLIP_M, SLIP_G, kappa, SLIP_L0), (0.0, 10.0), [xi, 0.0, 0.0, phid],
                    method="DOP853", rtol=1e-12, atol=1e-13, max_step=max_step, events=leg_length_event(+1, True))
    return float(sol.t_events[0][0])


@needs_heyoka
@pytest.mark.slow
def test_slip_grid_member_by_member(slip) -> None:
    model, engine, options = slip
    for xi in np.linspace(0.85, 0.95, 5):
        for phid in np.linspace(0.8, 1.4, 5):
            point = {"xi": float(xi), "phi_dot": float(phid)}
            ref, fast = evaluate_member(model, point, options), engine.evaluate(model, [point], options)[0]
            assert_same_member(ref, fast)
            assert fast.outcome == "periodic" and fast.verdict == "neutrally-stable"
            # independently: plain solve_ivp's lift-off time, and P∘P = id gives {−1, 1, 1}
            assert_allclose(fast.t_impact, reference_t_impact(float(xi), float(phid)), rtol=1e-9)
            assert_allclose(sorted(_eig(fast).real), [-1.0, 1.0, 1.0], atol=1e-6)
    assert engine.fallbacks == 0


@needs_heyoka
@pytest.mark.slow
def test_three_periods(slip) -> None:
    model, engine, options = slip
    # the spec's own periods: 3 (closure over 2, 4, 6 t_i; the run continues to the impact after 6 t_i)
    options = dataclasses.replace(options, periods=3)
    for point in ({"xi": 0.9, "phi_dot": 1.0}, {"xi": 0.87, "phi_dot": 1.35, "mu": 0.3}):
        ref, fast = evaluate_member(model, point, options), engine.evaluate(model, [point], options)[0]
        assert_same_member(ref, fast)
        assert fast.outcome == "periodic"


@needs_heyoka
@pytest.mark.slow
def test_near_miss_inside_one_step(slip) -> None:
    model, engine, options = slip
    point = {"xi": 0.924, "phi_dot": 1.458, "kappa": NEAR_KAPPA}
    # the claim: a plain solve_ivp at the spec's rtol steps over the excursion and finds the later crossing ...
    plain = solve_ivp(lambda t, s: slip_rhs(t, s, SLIP_M, SLIP_G, NEAR_KAPPA, SLIP_L0), (0.0, 10.0),
                      [0.924, 0.0, 0.0, 1.458], method="DOP853", rtol=1e-10, atol=1e-12,
                      events=leg_length_event(+1, True))
    assert plain.t_events[0][0] > 0.5
    # ... while steps of at most 1e-3 cannot: the excursion above l0 lasts 4.9e-3 (ξ̈ ≈ −6.7 there,
    # 2·sqrt(2·2e-5/6.7) = 4.9e-3, measured on a dense solution at rtol 1e-13)
    t_true = reference_t_impact(0.924, 1.458, NEAR_KAPPA, max_step=1e-3)
    assert_allclose(t_true, NEAR_T, rtol=1e-9)
    ref, fast = evaluate_member(model, point, options), engine.evaluate(model, [point], options)[0]
    assert_same_member(ref, fast)
    assert_allclose(fast.t_impact, t_true, rtol=1e-9)
    assert fast.outcome == "periodic"


@needs_heyoka
@pytest.mark.slow
def test_guard_not_reached(slip) -> None:
    model, engine, options = slip
    # φ̇* = 0: φ stays 0 and ξ oscillates about l0 − m g/κ = 0.95095 with amplitude 0.02095 from
    # ξ* = 0.93, so ξ never reaches l0 = 1 (by hand)
    options = dataclasses.replace(options, t_max=5.0)
    point = {"xi": 0.93, "phi_dot": 0.0}
    ref, fast = evaluate_member(model, point, options), engine.evaluate(model, [point], options)[0]
    assert fast.outcome == ref.outcome == "guard_not_reached"
    assert fast.error == ref.error  # the same message, with t_max and h at the end (3 digits)
    assert fast.t_impact is None and fast.eigenvalues == ()


@needs_heyoka
@pytest.mark.slow
def test_crossing_against_the_guard_direction(slip) -> None:
    model, _, options = slip
    from hybridroute.family.heyoka_engine import HeyokaEngine

    # the SLIP with a falling guard: from mid-stance ξ first rises through l0 (against 'falling'),
    # then falls back through it (the impact); simulate calls it not periodic (docs/math.md §4)
    falling = dataclasses.replace(model, direction=Direction.falling)
    engine = HeyokaEngine(reduce_spec(hr.load_spec("specs/slip.yaml")), direction=Direction.falling)
    point = {"xi": 0.9, "phi_dot": 1.0}
    ref, fast = evaluate_member(falling, point, options), engine.evaluate(falling, [point], options)[0]
    assert_same_member(ref, fast)
    assert fast.outcome == "not-periodic" and fast.verdict == "not-periodic"
    assert fast.bounds["Lambda1_min"] is None


@needs_heyoka
@pytest.mark.slow
def test_bouncing_ball_is_zeno() -> None:
    from hybridroute.family.heyoka_engine import HeyokaEngine

    system = reduce_spec(hr.load_spec("specs/bouncing_ball.yaml"))
    model = compiled_model(system)
    engine = HeyokaEngine(system)
    g, e = 9.81, 0.5
    for y0 in (1.0, 2.0):
        point = {"y": y0}
        ref, fast = evaluate_member(model, point, model.options), engine.evaluate(model, [point], model.options)[0]
        assert fast.outcome == ref.outcome == "zeno"
        assert fast.error == ref.error  # impacts counted and accumulation time estimated by flow.hybrid's rule
        t1 = math.sqrt(2 * y0 / g)  # free fall
        assert_allclose(fast.t_impact, t1, rtol=1e-12)
        # t_inf = t1 (1 + e)/(1 − e); the estimate extrapolates the last spacing ratio, exact for a geometric
        # sequence, so it agrees to the accuracy of the impact times (~1e-9 after 16 impacts)
        t_inf = float(fast.error.split("accumulation time t = ")[1].split()[0])
        assert_allclose(t_inf, t1 * (1 + e) / (1 - e), rtol=1e-8)


def test_missing_heyoka_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    from hybridroute.family import heyoka_engine

    monkeypatch.setitem(sys.modules, "heyoka", None)  # import heyoka now raises ImportError
    with pytest.raises(HybridRouteError, match=r"pip install 'hybridroute\[fast\]'"):
        heyoka_engine.require_heyoka()
    # from the command line: exit 2 (an option that cannot be used here), one line, no traceback
    from typer.testing import CliRunner

    from hybridroute.cli.main import app

    result = CliRunner().invoke(app, ["family", "specs/slip.yaml", "--vary", "xi=0.85:0.95:3", "--engine", "heyoka"])
    assert result.exit_code == 2, result.output
    assert "pip install 'hybridroute[fast]'" in result.output and "Traceback" not in result.output


@needs_heyoka
@pytest.mark.parametrize(("spec", "point"), [("specs/slip_touchdown.yaml", {"xi": 0.88, "phi_dot": 1.1}),
                                             ("specs/bouncing_ball.yaml", {"y": 1.0})])
def test_batched_reset_condition_is_the_reference(spec: str, point: dict[str, float]) -> None:
    from hybridroute.family.heyoka_engine import HeyokaEngine
    from hybridroute.poincare.impact import reset_condition

    system = reduce_spec(hr.load_spec(spec))
    model = compiled_model(system)
    worker = HeyokaEngine(system).local
    outcome, _, s_minus, _, _ = worker.impact(model, point, model.options)
    assert outcome == "impact" and s_minus is not None
    hs = model.bind()
    ref = reset_condition(hs, s_minus, model.mu0, model.options)
    fast = worker._reset_condition(hs, s_minus, model.mu0, model.options)
    # the same points of S (same random directions, same Newton): Δ − Φ there agrees to rounding
    assert (fast.holds_at_impact, fast.holds_near_impact) == (ref.holds_at_impact, ref.holds_near_impact)
    assert_allclose([fast.residual, fast.near_residual], [ref.residual, ref.near_residual], rtol=1e-12, atol=1e-15)
    assert fast.tol == ref.tol and fast.radius == ref.radius
    assert ref.near_residual > 1e-3  # the test has teeth: Δ ≠ Φ near s⁻ in both systems


@needs_heyoka
@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("hybridroute.family.engines") is None,
                    reason="the family framework (hybridroute.family.engines) is not on this branch yet")
def test_impacts_match_the_reference_first_impact(slip) -> None:
    from hybridroute.family import engines

    model, engine, options = slip
    # the engine parses points that share their names column by column and groups them by their
    # parameters: mixed names and orders, two κ groups, μ given, and bad values beside good ones
    # (each bad point must get its own per-point message, as the reference's)
    points = [{"xi": 0.9, "phi_dot": 1.0}, {"xi": 0.924, "phi_dot": 1.458, "kappa": NEAR_KAPPA},
              {"xi": 0.93, "phi_dot": 0.0}, {"nonsense": 1.0}, {"phi_dot": 1.1, "xi": 0.88},
              {"xi": 0.91, "phi_dot": 1.2, "kappa": 180.0}, {"xi": 0.89, "phi_dot": 0.9, "kappa": NEAR_KAPPA},
              {"xi": 0.9, "phi_dot": float("nan")}, {"xi": 0.9, "phi_dot": "fast"}, {"xi": 0.87, "phi_dot": 1.0},
              {"xi": 0.9, "phi_dot": 1.0, "mu": 0.3}, {"xi": 0.9, "phi_dot": 1.0, "mu": float("inf")}]
    options = dataclasses.replace(options, t_max=5.0)
    for ref, fast in zip([engines.first_impact(model, p, options) for p in points],
                         engine.impacts(model, points, options), strict=True):
        assert fast.outcome == ref.outcome and fast.error == ref.error
        if ref.ok:
            assert_allclose(fast.t_impact, ref.t_impact, rtol=1e-9)  # as in assert_same_member
            assert_allclose(fast.s_minus, ref.s_minus, atol=1e-9)
        assert (fast.start is None) == (ref.start is None)
    outcomes = [i.outcome for i in engine.impacts(model, points, options)]
    assert outcomes.count("error") == 4 and outcomes.count("impact") >= 6  # the test has teeth both ways


@needs_heyoka
def test_decimal_constants_in_the_spec(tmp_path) -> None:
    """A decimal such as 0.3 is the rational 3/10 for sympy, which heyoka's from_sympy refuses:
    the engine hands it over as its nearest double (binary_rationals)."""
    from hybridroute.family.heyoka_engine import HeyokaEngine

    text = Path("specs/slip.yaml").read_text(encoding="utf-8")
    assert "kappa/2*(xi - l0)**2" in text
    spec = tmp_path / "slip_decimal.yaml"
    spec.write_text(text.replace("kappa/2*(xi - l0)**2", "0.3*kappa*(xi - l0)**2"), encoding="utf-8")
    system = reduce_spec(hr.load_spec(str(spec)))
    model = compiled_model(system)
    options = dataclasses.replace(model.options, periods=1)
    point = {"xi": 0.9, "phi_dot": 1.0}
    fast = HeyokaEngine(system).evaluate(model, [point], options)[0]
    assert_same_member(evaluate_member(model, point, options), fast)
    # independently: the spring is 0.3 κ (xi − l0)² = (0.6 κ)/2 (xi − l0)², plain solve_ivp at κ = 120
    assert_allclose(fast.t_impact, reference_t_impact(0.9, 1.0, kappa=0.6 * 200.0), rtol=1e-9)


@needs_heyoka
@pytest.mark.slow
def test_worker_processes_give_the_same_members_bit_for_bit(slip) -> None:
    from concurrent.futures import ProcessPoolExecutor

    from hybridroute.family.heyoka_engine import PRELOAD, HeyokaEngine, evaluate_chunk
    from hybridroute.processes import context

    model, engine, options = slip
    odd = [(0.86, 0.9), (0.9, 1.0), (0.93, 0.0), (0.94, 1.3)]
    points = [{"xi": float(x), "phi_dot": float(p)} for x, p in odd + [(0.85 + 0.004 * k, 1.0) for k in range(20)]]
    options = dataclasses.replace(options, t_max=5.0)  # the guard-not-reached member gives up sooner
    local = engine.evaluate(model, points, options)
    # 3 chunks of 8: this process and one worker share them
    pooled = HeyokaEngine(reduce_spec(hr.load_spec("specs/slip.yaml")), jobs=2, pool_from=1).evaluate(
        model, points, options)
    with ProcessPoolExecutor(max_workers=1, mp_context=context(PRELOAD)) as pool:  # all of them in a worker
        worker = pool.submit(evaluate_chunk, engine.blueprint, model.to_data(), points[::-1], options, None).result()
    # each member is computed from its point alone (the integrators' state is overwritten and their
    # cooldowns reset per flow; the batched linear algebra and compiled calls are row by row), so
    # neither another process nor other members in the same call can change a bit
    assert [m.to_dict() for m in pooled] == [m.to_dict() for m in local]
    assert [m.to_dict() for m in worker[::-1]] == [m.to_dict() for m in local]
    assert [m.outcome for m in local[:4]] == ["periodic", "periodic", "guard_not_reached", "periodic"]


# A free particle x(t) = t from γ* = (0, 1) (as in tests/test_flow.py): the guard h = ±((x − 50)² + δ)
# touches S tangentially at t = 50 without crossing it, from below (−) and from above (+). With δ = 0,
# heyoka reports the double root of h as a crossing from the wrong side, and the engine's side check
# redoes the flow by the reference; with 0 < δ = 1e-12 < eps (the rounding band, 1.2e-9 here) h has no
# root, and the band's lower and upper edges find the touch. A wall at the oscillator's largest radius: r² = A + B cos 2wt with A + |B| = 1 = r_w
# (tests/test_flow.py, spring_impact_time), touched at 2wt = π, t = π/4, where ṙ = 0.
TOUCHING = [("""
hybridroute: 1
coordinates: [x, theta]
cyclic: theta
parameters: {{delta: {delta}}}
lagrangian: x_dot**2/2 + theta_dot**2/2
momentum: 1
guard: {{h: "{sign}((x - 50)**2 + delta)", direction: either}}
reset: {{x_dot: -x_dot}}
involution: {{x: -x}}
fixed_point: {{x: 0, x_dot: 1}}
simulation: {{t_max: 100}}
""", {"sign": s, "delta": d}, {"x_dot": 1.0}, 50.0) for s in ("-", "+") for d in ("0.0", "1e-12")] + [("""
hybridroute: 1
coordinates: [r, theta]
cyclic: theta
parameters: {{m: 1.0, k: 4.0, r_w: 1.0}}
lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2
momentum: 1.0
guard: {{h: r - r_w, direction: rising}}
reset: {{r_dot: -r_dot}}
involution: {{r: r}}
fixed_point: {{r: 0.5}}
""", {}, {"r": 0.5}, math.pi / 4)]


@needs_heyoka
@pytest.mark.parametrize(("text", "fmt", "point", "t_touch"), TOUCHING)
def test_a_tangential_touch_is_grazing_as_in_the_reference(text: str, fmt: dict[str, str], point: dict[str, float],
                                                           t_touch: float) -> None:
    from hybridroute.family import engines
    from hybridroute.family.heyoka_engine import HeyokaEngine
    from hybridroute.spec import parse_spec

    system = reduce_spec(parse_spec(text.format(**fmt)))
    model = compiled_model(system)
    engine = HeyokaEngine(system)
    before = engine.fallbacks  # per process and blueprint (the two δ share one)
    ref = engines.first_impact(model, point, model.options)
    fast = engine.impacts(model, [point], model.options)[0]
    assert ref.outcome == fast.outcome == "grazing", (ref.error, fast.error)
    assert (engine.fallbacks > before) == (fmt.get("delta") == "0.0")  # see TOUCHING
    # the touch time: the middle of the stay in the band |h| <= eps (eps ~ 1e-9 here): h = ±(t − 50)² stays
    # there for ±sqrt(eps) ~ 3e-5; r_w − r ≈ 2 (t − π/4)² for ~2e-5, or heyoka reports the double root of h
    # as a crossing whose L_X h ~ 1e-7 is grazing; 1e-4 relative covers both and the reference's dip
    assert_allclose(float(re.search(r"t = ([-+0-9.e]+)", fast.error)[1]), t_touch, rtol=1e-4)
    member, reference = engine.evaluate(model, [point], model.options)[0], evaluate_member(model, point, model.options)
    assert member.outcome == reference.outcome == "grazing"


@needs_heyoka
def test_a_cached_blueprint_gives_the_members_of_the_reduction(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:
    """`family --engine heyoka` builds its engine from the cached Blueprint (no reading or
    reducing of the spec when warm): the same expressions, so the same members to the bit."""
    from hybridroute import cache
    from hybridroute.family.heyoka_engine import Blueprint, HeyokaEngine

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    spec = "specs/slip.yaml"
    first = cache.load_blueprint(spec)
    assert len(list((tmp_path / "hybridroute").glob("*.pickle"))) == 2  # the reduction and the blueprint
    calls = []
    monkeypatch.setattr(cache, "reduce_file", lambda p: calls.append(p))  # a hit must not reduce
    again = cache.load_blueprint(spec)
    assert isinstance(again, Blueprint) and not calls and again.key == first.key
    system = reduce_spec(hr.load_spec(spec))
    model = compiled_model(system)
    options = dataclasses.replace(model.options, periods=1)
    points = [{"xi": 0.9, "phi_dot": 1.0}, {"xi": 0.87, "phi_dot": 1.3}]
    a = HeyokaEngine(system).evaluate(model, points, options)
    b = HeyokaEngine(again).evaluate(model, points, options)
    assert [m.to_dict() for m in a] == [m.to_dict() for m in b]
    assert HeyokaEngine(again, direction="falling").blueprint.direction == "falling"


@needs_heyoka
def test_the_workers_preload_imports_heyoka_without_sympy_and_leaves_sympy_importable() -> None:
    # a fresh process, as the forkserver is: heyoka usable, sympy not imported by it, and importable after
    code = ("import sys, hybridroute.family.heyoka_preload\n"
            "assert 'heyoka' in sys.modules and 'sympy' not in sys.modules\n"
            "import heyoka as hy\n"
            "x, v = hy.make_vars('x', 'v')\n"
            "ta = hy.taylor_adaptive([(x, v), (v, -x)], [0.0, 1.0], tol=1e-15)\n"
            "ta.propagate_until(1.0)\n"
            "import math, sympy\n"
            "print(abs(ta.state[0] - math.sin(1.0)), sympy.__name__)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    err, name = out.stdout.split()
    assert float(err) < 1e-13 and name == "sympy"  # x(1) = sin 1 of the oscillator, to the Taylor tolerance
