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
