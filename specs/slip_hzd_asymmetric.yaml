# A counterexample to the hypotheses of the paper's §5 (docs/math.md §7): the SLIP of slip_hzd.yaml
# with the virtual constraint xi = h(phi) = a + b*phi**2 + c*phi**3, which is not even in phi. Since
# h'(0) = 0, gamma* = (a, 0, 0, phi_dot*) is still in Z ∩ Fix(Phi), but Phi(Z) is not Z:
# y(Phi(s)) = h(phi) - h(-phi) = 2 c phi**3 on Z. So zero_dynamics_Phi_invariant fails, and so do
# hybrid_invariant (at s- on W, y(Delta(s-)) = 2 c phi**3 != 0), feedback_equivariant and the
# reversibility of the closed loop: the §5 theorem does not apply and the spec is not certified.
hybridroute: 1
name: slip_hzd_asymmetric
description: "controlled SLIP, virtual constraint not even in phi (Z is not Phi-invariant)"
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
  c: 0.3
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
    xi: a + b*phi**2 + c*phi**3
  feedback: {kp: 400, kd: 40}
fixed_point:                      # phi = 0, xi_dot = 0 from Phi(s) = s; xi = h(0) = a from Z
  phi_dot: 1.0
# Kept as a counterexample: the report expects the §5 hypotheses to fail (their failure is the point),
# and the orbit from gamma* not to close (without Phi-invariance of Z nothing makes it periodic).
expect:
  certified: false
  verdict: not-periodic
  checks:
    zero_dynamics_Phi_invariant: fail
    hybrid_invariant: fail
    feedback_equivariant: fail
    vector_field_reversible: fail
    reset_matches_Phi: pass      # Delta = Phi holds on W; what fails is that W is not mapped into Z
    zeno_reset_clear: warn
