# Two uncoupled oscillators and a flywheel, for family tests with a stability boundary known in
# closed form (tests/test_family_boundaries.py). x1 (frequency 1) is the clock: from
# gamma* = (x1*, x2*, 0, 0) with x1* < 0 it reaches the guard x1 = 0 at t_i = pi/2, and every
# return takes pi. x2 (frequency w) is reset with a gain a and a coupling q about c0:
# x2+ = c0 + a (x2 - c0), x2_dot+ = -x2_dot + q (x2 - c0), which equals Phi (x, -x_dot) exactly on
# the locus x2 = c0 of S.
hybridroute: 1
name: gain_oscillators
description: two oscillators, a reset with gain a and coupling q equal to Phi on x2 = c0
coordinates: [x1, x2, theta]
cyclic: theta
parameters:
  w: 0.5
  a: 0.3
  q: 0.0
  c0: 0.1
lagrangian: >
  (x1_dot**2 + x2_dot**2)/2 - x1**2/2 - w**2*x2**2/2 + theta_dot**2/2
momentum: 0.0
guard:
  h: x1
  direction: rising
reset:
  x1: x1
  x2: c0 + a*(x2 - c0)
  x1_dot: -x1_dot
  x2_dot: -x2_dot + q*(x2 - c0)
involution:
  x1: x1
  x2: x2
fixed_point:
  x1: -1.0
  x2: 0.14142135623730950
simulation:
  periods: 1
  rtol: 1.0e-10
  atol: 1.0e-12
