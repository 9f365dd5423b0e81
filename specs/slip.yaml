# The 2D one-leg hopper of the paper (§3-4). Routh reduction of the body attitude theta gives the
# spring-loaded inverted pendulum (SLIP): stance phase from mid-stance to lift-off at xi = l0.
hybridroute: 1
name: slip
description: 2D SLIP from the one-leg hopper (paper §3-4), reset Delta = Phi
coordinates: [xi, phi, theta]   # leg length, leg angle from the vertical, body attitude
cyclic: theta
parameters:
  m: 1.0
  g: 9.81
  kappa: 200.0
  l0: 1.0
  I: 0.1
lagrangian: >
  m/2*(xi_dot**2 + xi**2*phi_dot**2) + I/2*theta_dot**2
  - m*g*xi*cos(phi) - kappa/2*(xi - l0)**2
momentum: 0.5
guard:
  h: xi - l0          # the leg reaches its rest length
  direction: rising
reset:                # Delta = Phi: the reset condition holds on all of S
  xi: xi
  phi: -phi
  xi_dot: -xi_dot
  phi_dot: phi_dot
involution:
  xi: xi
  phi: -phi
fixed_point:          # mid-stance: phi = 0 and xi_dot = 0 are completed from Phi(s) = s
  xi: 0.9
  phi_dot: 1.0
simulation:
  periods: 3
  rtol: 1.0e-10
  atol: 1.0e-12
  t_max: 100
# Expected results, each from an independent reference (not from hybridroute's own output):
# t_i, 2 t_i and the advance of theta (theta_dot = mu/I = 5 is constant, so 5 * period) from the plain
# solve_ivp script bench/reference_values.py (slip_period: DOP853, rtol 1e-13, event xi = l0 rising).
# rtol 1e-8: the spec integrates with rtol 1e-10; the impact time is located to about that.
# The spectrum from docs/math.md §5: Delta = Phi on S and Phi(S) = S, so P∘P = id and every one of the
# 2n - 1 = 3 eigenvalues of DP is +1 or -1: Lambda1 = 3, Lambda0 = 0, none outside the unit circle.
# Fix(Phi) = {phi = 0, xi_dot = 0} has r = 2; Delta = Phi maps S onto itself, so beta = 3.
# R depends on phi only through cos(phi) and phi_dot**2 and is even in xi_dot: R∘Phi = R by hand.
expect:
  t_impact: {value: 0.1768275496020596, rtol: 1.0e-8}
  period: {value: 0.3536550992041192, rtol: 1.0e-8}
  theta_advance: {value: 1.768275496020596, rtol: 1.0e-8}
  Lambda0: 0
  Lambda1: 3
  fix_dim: 2
  reset_rank: 3
  certified: true
  verdict: neutrally-stable
  checks:
    routhian_invariant: pass
    vector_field_reversible: pass
    reset_matches_Phi: pass
    zeno_reset_clear: warn    # Delta(S) ⊂ S: the reset lands on the guard (docs/math.md §2 caveat)
# The default family (hybridroute family specs/slip.yaml; hybridroute report runs and judges it):
# three mid-stance orbits. Delta = Phi on all of S for every member, so P∘P = id and each spectrum is
# {-1, 1, 1} (docs/math.md §5, §9): every member is neutrally stable and, all eigenvalues being pinned
# on the unit circle, no stability boundary can lie between them. The member at xi = 0.9 is the
# spec's gamma*: its period is the reference of expect: above (bench/reference_values.py).
family:
  vary: [xi=0.85:0.95:3]
  expect:
    members:
      - at: {xi: 0.9}
        outcome: periodic
        period: {value: 0.3536550992041192, rtol: 1.0e-8}
        Lambda0: 0
        Lambda1: 3
        verdict: neutrally-stable
    stable: 3
    boundary_count: 0
