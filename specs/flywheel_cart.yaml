# A cart (mass m) on a spring bounces off a wall. It carries a flywheel (inertia J) on a free
# bearing inside a pinion of radius rho that rolls on a rack fixed to the ground: the pinion turns
# by x/rho, and theta is the flywheel's angle relative to the pinion, so the flywheel's absolute
# angular velocity is theta_dot + x_dot/rho. This couples x_dot and theta_dot:
#   p_theta = J (theta_dot + x_dot/rho),   R = m x_dot^2/2 - mu^2/(2J) + mu x_dot/rho - V(x),
# so d2R/dx_dot2 = m while d2L/dx_dot2 = m + J/rho^2 (the paper's Hessian-of-L slip would be wrong
# here), and the gyroscopic term mu x_dot/rho breaks R o Phi = R although X stays reversible
# (in one dimension it is a total derivative): x_ddot = -k (x - x0)/m.
# The spring's rest point x0 lies beyond the wall at x = w, so from rest at x = 0 the cart reaches
# the wall: x(t) = x0 (1 - cos(omega t)), omega = sqrt(k/m), first impact when cos(omega t) = 1 - w/x0.
# With these numbers omega = 2 and cos(2 t_i) = 1/2: t_i = pi/6, period pi/3. The impact on the
# cart exerts no torque on the flywheel, so p_theta is conserved: a reset on TP (x_dot -> -x_dot).
hybridroute: 1
name: flywheel_cart
description: Cart on a spring with a geared flywheel (x_dot theta_dot coupling), bouncing off a wall
coordinates: [x, theta]
cyclic: theta
parameters:
  m: 1.0
  J: 0.25
  rho: 0.5
  k: 4.0
  x0: 2.0
  w: 1.0
lagrangian: m/2*x_dot**2 + J/2*(theta_dot + x_dot/rho)**2 - k/2*(x - x0)**2
momentum: 0.5
guard:
  h: x - w
  direction: rising
reset:
  x_dot: -x_dot
involution:
  x: x
fixed_point:
  x: 0
simulation:
  periods: 3
expect:
  t_impact: {value: 0.5235987755982988, rtol: 1.0e-7}   # pi/6
  period: {value: 1.0471975511965976, rtol: 1.0e-7}     # pi/3
  theta_advance: {value: 2.0943951023931953, rtol: 1.0e-7}   # (mu/J) * period, since x returns
