# The spring pendulum of the paper's §2 example: a mass on a zero-length spring, in polar
# coordinates (r, theta). Here it moves inside a circular wall of radius r_w and bounces off it
# elastically: r_dot -> -r_dot at r = r_w. With F = id, Phi(r, r_dot) = (r, -r_dot), so the
# bounce is Delta = Phi and every start with r_dot = 0 gives a periodic orbit.
hybridroute: 1
name: spring_pendulum
description: Spring pendulum (paper §2) bouncing inside a circular wall
coordinates: [r, theta]
cyclic: theta
parameters:
  m: 1.0
  k: 4.0
  r_w: 1.2
lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2
# mu = 3: the circular orbit has radius (mu^2/(m k))^(1/4) = 1.22 > r0 = 1, so from gamma* (r0 = 1,
# r_dot = 0, the orbit's smallest radius) r grows to 1.5 and meets the wall r_w = 1.2. (With mu = 1,
# r0 = 1 is the largest radius of the free orbit and the wall is never reached.)
momentum: 3.0
guard:
  h: r - r_w
  direction: rising
reset:
  r_dot: -r_dot
involution:
  r: r
fixed_point:
  r: 1.0
simulation:
  periods: 3
