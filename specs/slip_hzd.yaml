# The paper's §5: the SLIP of §3-4 with an input on the leg length xi and the virtual constraint
# xi = h(phi) = a + b*phi**2, which is even in phi, so Z is invariant under Phi; Delta = Phi.
# The hybrid zero dynamics (docs/math.md §7) live on Z, in (phi, phi_dot):
#   phi_ddot = (g sin(phi) - 2 h'(phi) phi_dot**2) / h(phi)
hybridroute: 1
name: slip_hzd
description: controlled SLIP (paper §5), virtual constraint xi = a + b*phi**2, Delta = Phi
coordinates: [xi, phi, theta]
cyclic: theta
parameters:
  m: 1.0
  g: 9.81
  kappa: 200.0
  l0: 1.0
  I: 0.1
  a: 0.9
  b: 0.5
lagrangian: >
  m/2*(xi_dot**2 + xi**2*phi_dot**2) + I/2*theta_dot**2
  - m*g*xi*cos(phi) - kappa/2*(xi - l0)**2
momentum: 0.5
guard:
  h: xi - l0
  direction: rising
reset:
  phi: -phi
  xi_dot: -xi_dot
involution:
  phi: -phi
control:
  actuated: [xi]                  # u_xi: a force along the leg
  virtual_constraints:
    xi: a + b*phi**2
  feedback: {kp: 400, kd: 40}
fixed_point:                      # phi = 0, xi_dot = 0 from Phi(s) = s; xi = h(0) = a from Z
  phi_dot: 1.0
# Expected results, each from an independent reference (not from hybridroute's own output):
# the HZD has the first integral (1/2)(h^2 phi_dot)^2 - int_0^phi g h^3 sin, so with p0 = h(0)^2 phi_dot* the
# impact time (h(phi_i) = l0, phi_i = sqrt((l0 - a)/b)) is t_i = int_0^phi_i h^2 / sqrt(p0^2 + 2 G(phi)) dphi,
# evaluated by scipy quad (epsrel 1e-12; tests/test_control_simulate.py recomputes it); theta_dot = mu/I = 5.
# rtol 1e-8: the spec integrates with rtol 1e-10; the impact time is located to about that.
# Delta = Phi on W = Z ∩ S, so the restricted map is P = id on W (dim 2(n - k) - 1 = 1): eigenvalue 1;
# Fix(Phi|Z) = {phi = 0, xi = a, xi_dot = 0} has r = 1, and Delta = Phi maps W onto itself: beta = 1.
expect:
  t_impact: {value: 0.3765989161843416, rtol: 1.0e-8}
  period: {value: 0.7531978323686832, rtol: 1.0e-8}
  theta_advance: {value: 3.765989161843416, rtol: 1.0e-8}
  Lambda0: 0
  Lambda1: 1
  fix_dim: 1
  reset_rank: 1
  certified: true
  verdict: neutrally-stable
  checks:
    decoupling_regular: pass
    zero_dynamics_Phi_invariant: pass
    input_reversal: pass
    feedback_equivariant: pass
    hybrid_invariant: pass
    reset_matches_Phi: pass
    zeno_reset_clear: warn    # Delta(S) ⊂ S: the reset lands on the guard (docs/math.md §2 caveat)
