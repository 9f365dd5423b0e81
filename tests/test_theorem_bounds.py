"""The rule that decides which of the theorem's bounds apply (docs/math.md §5), from the facts of an orbit."""

from __future__ import annotations

import pytest
from conftest import SPECS

from hybridroute.checks import certify_spec
from hybridroute.spec import parse_spec
from hybridroute.symbolic.theorem import (
    CROSSES_FIRST,
    MOMENTUM_CHANGES,
    MOMENTUM_UNKNOWN,
    NO_IMPACT,
    OrbitFacts,
    bounds_for,
)


def facts(**changes: object) -> OrbitFacts:
    """The SLIP's facts (n = 2, r = 2, β = 3, Δ = Φ on all of S, p_θ conserved), changed."""
    base = {"n": 2, "r": 2, "beta": 3, "reset_holds_near_impact": True, "impact": True,
            "crosses_before_impact": False, "momentum_conserved": True}
    return OrbitFacts(**{**base, **changes})  # type: ignore[arg-type]


def test_every_hypothesis_holds_both_bounds_apply() -> None:
    b = bounds_for(facts())
    # Λ₀ ≥ (2n − 1) − β = 3 − 3, Λ₁ ≥ r = 2
    assert (b.Lambda0_min, b.Lambda1_min) == (0, 2)
    b = bounds_for(facts(n=3, r=3, beta=2))
    assert (b.Lambda0_min, b.Lambda1_min) == (3, 3)


@pytest.mark.parametrize(("change", "reason"), [
    ({"momentum_conserved": False}, MOMENTUM_CHANGES),
    ({"momentum_conserved": None}, MOMENTUM_UNKNOWN),
    ({"crosses_before_impact": True}, CROSSES_FIRST),
    # the crossing is the earlier hypothesis: it is the reason when both fail
    ({"crosses_before_impact": True, "momentum_conserved": False}, CROSSES_FIRST),
])
def test_lambda1_is_withheld_without_its_hypotheses(change: dict[str, object], reason: str) -> None:
    b = bounds_for(facts(**change))
    assert b.Lambda1_min is None and b.Lambda1_reason == reason
    assert b.Lambda0_min == 0  # Λ₀ ≥ (2n − 1) − β needs only β


def test_reset_condition_and_r_come_first_and_no_impact_withholds_both() -> None:
    assert "does not hold" in bounds_for(facts(reset_holds_near_impact=False, momentum_conserved=False)).Lambda1_reason
    assert bounds_for(facts(r=None)).Lambda1_reason == "dim Fix(Phi) unknown"
    b = bounds_for(facts(impact=False, beta=None))
    assert (b.Lambda0_min, b.Lambda1_min, b.Lambda0_reason, b.Lambda1_reason) == (None, None, NO_IMPACT, NO_IMPACT)


def test_check_withholds_lambda1_for_a_retro_reflecting_reset() -> None:
    # The spring pendulum with the reset r_dot -> -r_dot, theta_dot -> -theta_dot (a retro-reflection).
    # p_theta = m r^2 theta_dot, so after the reset p_theta = -mu = -3 != mu: the reset changes the
    # momentum (momentum_preserved fails), and the theorem, which holds mu fixed, gives no Lambda1 bound.
    # On TP the reset is still (r, r_dot) -> (r, -r_dot) = Phi, so without the momentum fact the
    # bound Lambda1 >= r = 1 would be claimed. Lambda0 >= (2n - 1) - beta = 1 - 1 = 0 stays.
    text = (SPECS / "spring_pendulum.yaml").read_text()
    retro = text.replace("reset:\n  r_dot: -r_dot\n", "reset:\n  r_dot: -r_dot\n  theta_dot: -theta_dot\n")
    assert retro != text
    cert = certify_spec(parse_spec(retro, "retro.yaml"))
    momentum = cert.check("momentum_preserved")
    assert momentum.status == "fail" and momentum.counterexample is not None
    assert momentum.counterexample.residual == pytest.approx(6.0, rel=1e-12)  # |-mu - mu| = 2 mu
    assert cert.bounds["Lambda1_min"] is None and cert.bounds["Lambda1_reason"] == MOMENTUM_CHANGES
    assert cert.bounds["Lambda0_min"] == 0 and cert.fix_dim == 1


def test_the_check_texts_of_a_momentum_changing_reset_agree_with_what_the_orbit_does() -> None:
    """Issue: reset_matches_Phi promised a periodic orbit from every gamma* while momentum_preserved said
    the orbit cannot close; both false for a retro-reflection. What is true (docs/math.md §8): Delta = Phi
    holds, the period theorem does not apply (mu+ = -mu), and the orbit does close after two impacts
    (tests/test_simulate_periodicity.py shows it against the closed form). So neither text may promise
    the theorem's orbit, and the momentum check may not say the orbit cannot close."""
    from hybridroute.analysis.simulate import simulate
    from hybridroute.symbolic.routh import reduce_spec

    text = (SPECS / "spring_pendulum.yaml").read_text(encoding="utf-8").split("\nexpect:")[0] + "\n"
    retro = text.replace("reset:\n  r_dot: -r_dot\n", "reset:\n  r_dot: -r_dot\n  theta_dot: -theta_dot\n")
    spec = parse_spec(retro, "retro.yaml")
    checks = {c.id: c for c in certify_spec(spec).checks}
    assert checks["momentum_preserved"].status == "fail"
    assert checks["reset_matches_Phi"].status == "pass"
    assert "every gamma*" not in checks["reset_matches_Phi"].detail
    assert "no periodic orbit" in checks["reset_matches_Phi"].detail
    assert "cannot close" not in checks["momentum_preserved"].detail
    assert simulate(reduce_spec(spec)).period_multiple == 2  # it does close, after two impacts
