"""Specs of growing size for the scaling measurements (issue 11): written as YAML text here, so the
tests and bench/bench_scaling.py build the same systems.

* ``rotor_chain(n)``: a cyclic rotor coupled to n oscillators,
  L = ½Σẋᵢ² + ½(1 + Σxᵢ²)(θ̇ + Σcᵢxᵢẋᵢ)² − ½Σkᵢ(xᵢ − aᵢ)².
  p_θ = (1 + Σx²)(θ̇ + Σcxẋ), so ∂²L/∂ẋ² = I + (1 + Σx²)(cx)(cx)ᵀ while ∂²R/∂ẋ² = I (the term
  μΣcᵢxᵢẋᵢ of R is linear in ẋ): the Hessian of L is wrong here for every n.
  The wall x₁ = w with Δ = Φ (every velocity reversed; F = id), and γ* = (0, ..., 0 | 0, ..., 0):
  the spring of x₁ rests at a₁ = 2 beyond the wall w = 1.
* ``turntable_pendulum(n)``: a planar n-link pendulum (point masses m on massless links of length
  l) hanging from a pivot at distance a from the axis of a free turntable (inertia J) whose angle θ
  is cyclic; the pendulum swings in the turntable's vertical plane. The masses are at horizontal
  distance r_k = a + l Σ_{j≤k} sin φⱼ from the axis and height z_k = −l Σ_{j≤k} cos φⱼ, so
  L = ½Jθ̇² + Σ_k ½m(ṙ_k² + ż_k² + r_k²θ̇²) − Σ_k m g z_k. The wall φ₁ = w with Δ = Φ, F = id;
  γ* has φ₁ = −0.3, the other angles 0, at rest.
* ``particle_turntable()``: a particle (mass m) held by a spring (stiffness k, anchored at (b, 0) on the
  turntable) in the turntable's frame, coordinates (x, y), inside a circular wall of radius r_w on
  the turntable; the turntable (inertia J) turns freely. L = ½Jθ̇² + ½m((ẋ − θ̇y)² + (ẏ + θ̇x)²) − V.
  The wall's impulse is radial, so it reverses the radial velocity and exerts no torque about the
  axis (a reset on TP that keeps p_θ). F(x, y) = (x, −y): the reflection that, with time reversed,
  maps the rotating frame's motions to motions (the gyroscopic term is invariant under Φ).
"""

from __future__ import annotations

from pathlib import Path

ROTOR_MU = 0.5


def _sum(terms: list[str]) -> str:
    return " + ".join(terms)


def rotor_chain(n: int) -> str:
    xs = [f"x{i}" for i in range(1, n + 1)]
    params = {"w": 1.0}
    for i in range(1, n + 1):
        params[f"c{i}"] = round(0.3 + 0.1 * i, 3)
        params[f"k{i}"] = round(1.0 + 0.25 * i, 3)
        params[f"a{i}"] = 2.0 if i == 1 else round(0.5 / i, 4)
    kinetic = _sum([f"{x}_dot**2" for x in xs])
    inertia = _sum(["1"] + [f"{x}**2" for x in xs])
    coupling = _sum(["theta_dot"] + [f"c{i}*{x}*{x}_dot" for i, x in enumerate(xs, 1)])
    potential = _sum([f"k{i}*({x} - a{i})**2" for i, x in enumerate(xs, 1)])
    lines = [
        "hybridroute: 1",
        f"name: rotor_chain_{n}",
        f"description: Cyclic rotor coupled to {n} oscillators (issue 11 scaling spec)",
        f"coordinates: [{', '.join(xs)}, theta]",
        "cyclic: theta",
        "parameters:",
        *[f"  {k}: {v}" for k, v in params.items()],
        f"lagrangian: 1/2*({kinetic}) + 1/2*({inertia})*({coupling})**2 - 1/2*({potential})",
        f"momentum: {ROTOR_MU}",
        "guard:",
        "  h: x1 - w",
        "  direction: rising",
        "reset:",
        *[f"  {x}_dot: -{x}_dot" for x in xs],
        "involution:",
        *[f"  {x}: {x}" for x in xs],
        "fixed_point:",
        *[f"  {x}: 0" for x in xs],
        "simulation:",
        "  periods: 1",
        "",
    ]
    return "\n".join(lines)


TURNTABLE = {"J": 1.0, "m": 1.0, "l": 0.5, "a": 0.3, "g": 9.81, "w": 0.1}
TURNTABLE_MU = 1.0
TURNTABLE_START = -0.3


def turntable_pendulum(n: int) -> str:
    phis = [f"phi{i}" for i in range(1, n + 1)]
    terms = []
    for k in range(1, n + 1):
        r = "a + l*(" + _sum([f"sin({p})" for p in phis[:k]]) + ")"
        rdot = "l*(" + _sum([f"cos({p})*{p}_dot" for p in phis[:k]]) + ")"
        zdot = "l*(" + _sum([f"sin({p})*{p}_dot" for p in phis[:k]]) + ")"
        z = "-l*(" + _sum([f"cos({p})" for p in phis[:k]]) + ")"
        terms.append(f"m/2*(({rdot})**2 + ({zdot})**2 + ({r})**2*theta_dot**2) - m*g*({z})")
    lines = [
        "hybridroute: 1",
        f"name: turntable_pendulum_{n}",
        f"description: Planar {n}-link pendulum hanging from a free turntable (issue 11 scaling spec)",
        f"coordinates: [{', '.join(phis)}, theta]",
        "cyclic: theta",
        "parameters:",
        *[f"  {k}: {v}" for k, v in TURNTABLE.items()],
        "lagrangian: J/2*theta_dot**2 + " + " + ".join(terms),
        f"momentum: {TURNTABLE_MU}",
        "guard:",
        "  h: phi1 - w",
        "  direction: rising",
        "reset:",
        *[f"  {p}_dot: -{p}_dot" for p in phis],
        "involution:",
        *[f"  {p}: {p}" for p in phis],
        "fixed_point:",
        f"  phi1: {TURNTABLE_START}",
        *[f"  {p}: 0" for p in phis[1:]],
        "simulation:",
        "  periods: 1",
        "  t_max: 20",
        "",
    ]
    return "\n".join(lines)


PARTICLE = {"J": 2.0, "m": 1.0, "k": 1.0, "b": 0.2, "r_w": 1.0}
PARTICLE_MU = 1.0


def particle_turntable() -> str:
    lines = [
        "hybridroute: 1",
        "name: particle_turntable",
        "description: Particle on springs on a free turntable inside a circular wall (issue 11 scaling spec)",
        "coordinates: [x, y, theta]",
        "cyclic: theta",
        "parameters:",
        *[f"  {k}: {v}" for k, v in PARTICLE.items()],
        "lagrangian: J/2*theta_dot**2 + m/2*((x_dot - theta_dot*y)**2 + (y_dot + theta_dot*x)**2)"
        " - k/2*((x - b)**2 + y**2)",
        f"momentum: {PARTICLE_MU}",
        "guard:",
        "  h: x**2 + y**2 - r_w**2",
        "  direction: rising",
        "reset:   # the radial velocity reversed: v - 2 (v.n) n, n = (x, y)/r",
        "  x_dot: x_dot - 2*(x*x_dot + y*y_dot)*x/(x**2 + y**2)",
        "  y_dot: y_dot - 2*(x*x_dot + y*y_dot)*y/(x**2 + y**2)",
        "involution:",
        "  x: x",
        "  y: -y",
        "fixed_point:",
        "  x: 0.5",
        "  y_dot: 2.0",
        "simulation:",
        "  periods: 1",
        "",
    ]
    return "\n".join(lines)


def three_coordinates(name: str, lagrangian: str, guard: str, reset: str, fixed_point: str,
                      involution: str = "{x1: x1, x2: x2, x3: x3}", parameters: str = "") -> str:
    """A spec on coordinates (x1, x2, x3, θ) with μ = 0.5 (n = 3: the mass-matrix form), for the
    small hand-derived systems of the tests; the arguments are YAML flow text."""
    lines = ["hybridroute: 1", f"name: {name}", "coordinates: [x1, x2, x3, theta]", "cyclic: theta"]
    lines += [f"parameters: {parameters}"] if parameters else []
    lines += [f"lagrangian: {lagrangian}", "momentum: 0.5", f"guard: {guard}", f"reset: {reset}",
              f"involution: {involution}", f"fixed_point: {fixed_point}", ""]
    return "\n".join(lines)


def write_all(folder: Path, rotor: tuple[int, ...] = (1, 2, 3, 4, 5, 6),
              turntable: tuple[int, ...] = (2, 3, 5)) -> dict[str, Path]:
    """Write every scaling spec into ``folder``; returns name → path."""
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    texts = {f"rotor_chain_{n}": rotor_chain(n) for n in rotor}
    texts.update({f"turntable_pendulum_{n}": turntable_pendulum(n) for n in turntable})
    texts["particle_turntable"] = particle_turntable()
    for name, text in texts.items():
        path = folder / f"{name}.yaml"
        path.write_text(text, encoding="utf-8")
        out[name] = path
    return out
