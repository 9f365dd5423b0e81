# hostile: 1if r: Python's SyntaxWarning must not leak onto stderr
# exit: 2
# run: check
hybridroute: 1
coordinates: [r, theta]
cyclic: theta
parameters: {m: 1.0, k: 4.0, r_w: 1.2}
lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2 + 1if r
momentum: 3.0
guard: {h: r - r_w, direction: rising}
reset: {r_dot: -r_dot}
involution: {r: r}
fixed_point: {r: 1.0}
simulation: {periods: 1}
check: {samples: 8}
