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
# Expected results from the closed form of the isotropic oscillator (bench/reference_values.py,
# spring_pendulum_closed_form): x = r0 cos(wt), y = (v0/w) sin(wt), w = sqrt(k/m) = 2, v0 = mu/(m r0) = 3,
# so r^2 = A + B cos(2wt) with A = 1.625, B = -0.625, and r(t_i) = r_w gives
# t_i = acos((r_w^2 - A)/B)/(2w); theta advances 2*atan2((v0/w) sin(w t_i), r0 cos(w t_i)) per period.
# rtol 1e-8: the default integrator rtol is 1e-10. Spectrum (docs/math.md §5): Delta = Phi and Phi(S) = S,
# so P∘P = id; with 2n - 1 = 1 eigenvalue (in fact DP = 1: energy fixes |r_dot| on S), Lambda1 = 1.
# Fix(Phi) = {r_dot = 0}: r = 1; Delta flips r_dot on S = {r = r_w}: beta = 1.
expect:
  t_impact: {value: 0.3175735158275543, rtol: 1.0e-8}
  period: {value: 0.6351470316551086, rtol: 1.0e-8}
  theta_advance: {value: 1.6709637479564563, rtol: 1.0e-8}
  Lambda0: 0
  Lambda1: 1
  fix_dim: 1
  reset_rank: 1
  certified: true
  verdict: neutrally-stable
  checks:
    reset_matches_Phi: pass
    vector_field_reversible: pass
