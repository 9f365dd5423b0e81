# hostile: an expanded high power in L: the reduction's determinant is bounded
# exit: 1 2
# run: check
# slow
hybridroute: 1
coordinates: [r, s, theta]
cyclic: theta
parameters: {m: 1.0, k: 4.0, r_w: 1.2}
lagrangian: m/2*(r_dot**2 + s_dot**2 + r**2*theta_dot**2) + (r_dot*s_dot + r*s*theta_dot + r_dot + s)**12 - k/2*r**2
momentum: 3.0
guard: {h: r - r_w, direction: rising}
reset: {r_dot: -r_dot}
involution: {r: r, s: s}
fixed_point: {r: 1.0, s: 0.1}
simulation: {periods: 1}
check: {samples: 8}
