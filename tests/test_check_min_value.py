"""The non-vanishing checks report the smallest value of their quantity as ``min_value``, not as
``max_residual`` (that field is the largest |lhs - rhs| of an identity). References by hand for the
SLIP of specs/slip.yaml: L = m/2 (xi_dot^2 + xi^2 phi_dot^2) + I/2 theta_dot^2 - V, so
d2L/dq_dot2 = diag(m, m xi^2, I), det = m^2 I xi^2 = 0.1 xi^2 (m = 1, I = 0.1); d2L/dtheta_dot2 = I = 0.1;
h = xi - l0 gives grad h = (1, 0, 0, 0), |grad h| = 1; the ROUTHIAN's mass matrix is diag(m, m xi^2),
det = xi^2."""

from __future__ import annotations

from conftest import ROOT
from numpy.testing import assert_allclose

from hybridroute.checks import certify
from hybridroute.checks.context import build_context
from hybridroute.checks.impact import find_impact
from hybridroute.spec import load_spec
from hybridroute.symbolic.routh import reduce_spec


def test_non_vanishing_checks_report_a_minimum_not_a_residual():
    spec = load_spec(ROOT / "specs" / "slip.yaml")
    system = reduce_spec(spec)
    cert = certify(system)
    evidence = {c["id"]: c["evidence"] for c in cert.to_dict()["checks"]}
    for cid in ("lagrangian_regular", "g_regular", "guard_regular", "guard_transversal", "zeno_reset_clear"):
        assert evidence[cid]["max_residual"] is None, cid  # no identity is tested: no residual
        assert evidence[cid]["min_value"] is not None, cid
    # identities keep their residual and have no minimum
    assert evidence["vector_field_reversible"]["max_residual"] is not None
    assert evidence["vector_field_reversible"]["min_value"] is None

    # the points of the orbit (the flow from gamma* to s- and its mirror image under Phi, which keeps xi),
    # the determinants by hand: the smaller of 0.1 xi^2 (TQ) and xi^2 (TP), i.e. 0.1 min xi^2. The spring
    # is compressed at gamma* (xi = 0.9 < l0) and pushes xi up to l0 monotonically: the minimum is at gamma*.
    ctx = build_context(spec, system, spec.check)
    xi = [s[0] for s in find_impact(ctx).orbit]
    assert xi[0] == 0.9 and all(b >= a for a, b in zip(xi[:-1], xi[1:], strict=True))
    # rtol 1e-12: exact expressions evaluated in mpmath at 50 digits, compared as floats
    assert_allclose(evidence["lagrangian_regular"]["min_value"], 0.1 * 0.9**2, rtol=1e-12)
    assert_allclose(evidence["g_regular"]["min_value"], 0.1, rtol=1e-12)
    assert_allclose(evidence["guard_regular"]["min_value"], 1.0, rtol=1e-12)
    # |L_X h(s-)| = |xi_dot(s-)| for h = xi - l0
    assert_allclose(evidence["guard_transversal"]["min_value"], abs(cert.impact.state["xi_dot"]), rtol=1e-9)
