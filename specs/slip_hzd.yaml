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
