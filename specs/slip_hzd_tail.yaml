# A controlled system with two unactuated shape coordinates (docs/math.md §7): the SLIP of
# slip_hzd.yaml carrying a passive torsional oscillator psi (inertia J) whose spring stiffens with the
# leg length, k_psi*(1 + xi). Only the leg length xi is actuated; the virtual constraint
# xi = a + b*phi**2 + c*psi**2 depends on both unactuated coordinates and is even in phi, and F leaves
# psi alone, so Phi(Z) = Z. The zero dynamics live in (phi, psi, phi_dot, psi_dot): n - k = 2, and the
# restricted Poincare map on W = Z ∩ S has 2(n - k) - 1 = 3 eigenvalues.
hybridroute: 1
name: slip_hzd_tail
description: controlled SLIP with a passive torsional oscillator, two unactuated coordinates
coordinates: [xi, phi, psi, theta]
cyclic: theta
parameters:
  m: 1.0
  g: 9.81
  kappa: 200.0
  l0: 1.0
  I: 0.1
  J: 0.05
  k_psi: 2.0
  a: 0.9
  b: 0.5
  c: 0.5
lagrangian: >
  m/2*(xi_dot**2 + xi**2*phi_dot**2) + J/2*psi_dot**2 + I/2*theta_dot**2
  - m*g*xi*cos(phi) - kappa/2*(xi - l0)**2 - k_psi/2*(1 + xi)*psi**2
momentum: 0.5
guard:
  h: xi - l0
  direction: rising
reset:                # Delta = Phi
  phi: -phi
  xi_dot: -xi_dot
  psi_dot: -psi_dot
involution:
  phi: -phi
control:
  actuated: [xi]
  virtual_constraints:
    xi: a + b*phi**2 + c*psi**2
fixed_point:          # phi = 0, xi_dot = psi_dot = 0 from Phi(s) = s; xi = a + c*psi**2 from Z
  psi: 0.2
  phi_dot: 1.0
# Expected from docs/math.md §7 and §5, not from hybridroute's output: Z ∩ Fix(Phi) = {phi = 0, psi_dot = 0,
# xi = a + c psi**2, xi_dot = 0} has r = dim Fix(Phi|Z) = 2 (psi, phi_dot); Delta = Phi on W and Phi(W) = W,
# so P∘P = id on W and its 2(n - k) - 1 = 3 eigenvalues are ±1 (Lambda1 = 3, Lambda0 = 0); Delta = Phi is
# invertible, so beta = rank(DDelta|TW) = 3.
expect:
  Lambda0: 0
  Lambda1: 3
  fix_dim: 2
  reset_rank: 3
  certified: true
  verdict: neutrally-stable
  checks:
    zero_dynamics_Phi_invariant: pass
    hybrid_invariant: pass
    zeno_reset_clear: warn
