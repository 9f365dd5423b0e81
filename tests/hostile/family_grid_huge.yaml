# hostile: family: a grid of 10^18 members (10^12 values on one axis: numpy would need 8 TB for it)
# exit: 2
# run: check
hybridroute: 1
coordinates: [r, theta]
cyclic: theta
parameters: {m: 1.0, k: 4.0, r_w: 1.2}
lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2
momentum: 3.0
guard: {h: r - r_w, direction: rising}
reset: {r_dot: -r_dot}
involution: {r: r}
fixed_point: {r: 1.0}
family:
  vary: [r=0.5:1.1:1000000000000, k=1:5:1000000]
  expect:
    members:
      - at: {r: 0.9, k: 2}
