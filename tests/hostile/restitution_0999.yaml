# hostile: a bounce with restitution 0.999: Zeno within its budget
# exit: 0 1
# run: simulate
# slow
hybridroute: 1
coordinates: [y, x]
cyclic: x
parameters: {m: 1.0, g: 9.81, e: 0.999}
lagrangian: m/2*(y_dot**2 + x_dot**2) - m*g*y
momentum: 1.0
guard: {h: y, direction: falling}
reset: {y_dot: -e*y_dot}
involution: {y: y}
fixed_point: {y: 1.0}
simulation: {periods: 1000}
