# The SLIP of specs/slip.yaml with a fixed touchdown angle: at lift-off (xi = l0) the leg is placed
# at the angle -phi0, Delta(xi, phi, xi_dot, phi_dot) = (l0, -phi0, -xi_dot, phi_dot). This reset has
# rank 2 and equals Phi only on the locus phi = phi0 of S (docs/math.md §5), so the period theorem applies
# only to the gamma* whose impact lands there. phi0 is the lift-off angle of the orbit from this
# gamma* = (0.9, 0, 0, 1), computed by the independent plain-scipy script bench/slip_touchdown_angle.py
# (solve_ivp DOP853, rtol 1e-13, atol 1e-15, event xi = l0 rising; stable to 7e-13 from rtol 1e-11):
# phi0 = 0.17079382759323089 rad.
hybridroute: 1
name: slip_touchdown
description: SLIP with a fixed touchdown angle (rank-2 reset; Delta = Phi on the locus phi = phi0)
coordinates: [xi, phi, theta]   # leg length, leg angle from the vertical, body attitude
cyclic: theta
parameters:
  m: 1.0
  g: 9.81
  kappa: 200.0
  l0: 1.0
  I: 0.1
  phi0: 0.17079382759323089
lagrangian: >
  m/2*(xi_dot**2 + xi**2*phi_dot**2) + I/2*theta_dot**2
  - m*g*xi*cos(phi) - kappa/2*(xi - l0)**2
momentum: 0.5
guard:
  h: xi - l0
  direction: rising
reset:
  xi: l0
  phi: -phi0
  xi_dot: -xi_dot
  phi_dot: phi_dot
involution:
  xi: xi
  phi: -phi
fixed_point:
  xi: 0.9
  phi_dot: 1.0
simulation:
  periods: 3
  rtol: 1.0e-10
  atol: 1.0e-12
expect:
  simulation: completed
  # t_i and 2 t_i from bench/slip_touchdown_angle.py (plain solve_ivp, rtol 1e-13)
  t_impact: {value: 0.17682754960208857, rtol: 1.0e-8}
  period: {value: 0.35365509920417714, rtol: 1.0e-8}
  fix_dim: 2          # Fix(Phi) = {phi = 0, xi_dot = 0}
  reset_rank: 2       # DDelta kills the phi direction of TS: beta = 2, so Lambda0 >= 3 - 2 = 1
  # confirmed by the finite-difference reference in tests/test_simulate.py (plain solve_ivp):
  # eigenvalues of DP {1.58818..., 1, 0}
  Lambda0: 1
  Lambda1: 1
  verdict: unstable
# The default family: gamma* = (xi, 0, 0, phi_dot) with phi_dot solved so that the impact lands on the
# locus phi = phi0 (Delta = Phi there), for three leg lengths. At xi = 0.9 the solution is phi_dot = 1,
# the gamma* that phi0 was computed from (bench/slip_touchdown_angle.py, plain solve_ivp); rtol 1e-7:
# the solve stops at |Delta - Phi| <= 10 (rtol (1 + |s-|) + atol) ~ 3e-9 and d(phi)/d(phi_dot) at the
# impact is of order 0.1, so phi_dot is within ~3e-8. Its period and spectrum are the expect: above.
family:
  vary: [xi=0.86:0.9:3]
  solve: [phi_dot]
  expect:
    members:
      - at: {xi: 0.9}
        outcome: periodic
        solved: {phi_dot: {value: 1.0, rtol: 1.0e-7}}
        period: {value: 0.35365509920417714, rtol: 1.0e-8}
        Lambda0: 1
        Lambda1: 1
        verdict: unstable
