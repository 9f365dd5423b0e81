# A ball bouncing on the floor y = 0 with restitution e < 1, moving horizontally (x is cyclic, its
# momentum m x_dot is conserved). Each bounce keeps the fraction e of the vertical speed, so the
# flight times shrink geometrically and the impacts accumulate (Zeno) at
#   t_inf = t_1 (1 + e) / (1 - e),  t_1 = sqrt(2 y0 / g),
# after which the hybrid flow does not continue. hybridroute simulate reports this as an outcome.
hybridroute: 1
name: bouncing_ball
description: Bouncing ball with restitution 0.5 (Zeno), horizontal cyclic coordinate
coordinates: [y, x]
cyclic: x
parameters:
  m: 1.0
  g: 9.81
  e: 0.5
lagrangian: m/2*(y_dot**2 + x_dot**2) - m*g*y
momentum: 1.0
guard:
  h: y
  direction: falling
reset:
  y_dot: -e*y_dot
involution:
  y: y
fixed_point:      # released at rest from y = 1 (y_dot = 0 is completed from Phi(s) = s)
  y: 1.0
simulation:
  periods: 3
expect:
  simulation: zeno    # an expected failure: the accumulation of impacts is detected and reported
  fix_dim: 1          # Fix(Phi) = {y_dot = 0}
  reset_rank: 1       # DDelta on TS = span(e_y_dot) is multiplication by -e
  # Delta(y_dot) = -e*y_dot equals Phi(y_dot) = -y_dot only where y_dot = 0, and the impact of gamma* has
  # y_dot = -sqrt(2 g y0) != 0: the reset condition fails (by hand), so the spec is not certified.
  certified: false
  checks: {reset_matches_Phi: fail}
  t_impact: {value: 0.4515236409857309, rtol: 1.0e-8}   # free fall from y0 = 1: sqrt(2 y0 / g)
