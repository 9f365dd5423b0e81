"""Per-call cost of the generated right-hand side in the mass-matrix form (issue 11).

For each system of tests/scaling_specs.py in the mass-matrix form, in one process and interleaved:

* ``ldl``: the solver's ``fun(t, y)`` (``CompiledSystem.rhs``), which calls the generated
  ``mf_acc`` (M ẍ = f solved by the unrolled LDLᵀ in the generated code);
* ``numpy``: the same field the way it was computed before, the generated ``mf`` (M and f) and
  ``numpy.linalg.solve`` (what the model still falls back to for a matrix that is not positive
  definite);

and the same two for the fused variational field (X, DX·W) with W of dim − 1 columns
(``mf_var_ode`` against ``mf`` + ``mf_jac`` + two numpy solves + a product). The explicit SLIP
(specs/slip.yaml, ẍ written out) is the floor. Times are the best of 5 repeats of N calls, in
microseconds per call; the ratio is numpy / ldl. Both results are compared (they must agree to
rounding) so the bench cannot time a wrong field.

Run:  python bench/bench_rhs.py [N]
"""

from __future__ import annotations

import os
import sys
import timeit
from functools import partial
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import scaling_specs  # noqa: E402  (tests/ is not a package)

from hybridroute.numeric.compile import compile_system  # noqa: E402
from hybridroute.spec import load_spec, parse_spec  # noqa: E402
from hybridroute.symbolic.routh import reduce_spec  # noqa: E402


def best(fn, number: int) -> float:
    """Microseconds per call of ``fn()``: the best of 5 repeats of ``number`` calls."""
    return min(timeit.repeat(fn, number=number, repeat=5)) / number * 1e6


def numpy_paths(cs):
    """The field and the fused variational field through ``mf``/``mf_jac`` and numpy solves."""
    fns, n, p, mu0 = cs.model.functions, cs.n, cs.p, cs.model.mu0
    dim, k = 2 * n, n * (n + 1) // 2
    upper = np.triu_indices(n)

    def solve(s, mu):
        values = fns["mf"](s, mu, p)
        M = np.empty((n, n))
        M[upper] = values[:k]
        M.T[upper] = values[:k]
        return M, np.linalg.solve(M, values[k:])

    def field(t, y):
        s = y.tolist()
        _, a = solve(s, mu0)
        return s[n:] + a.tolist()

    def variational(t, y):
        s = y[:dim].tolist()
        M, a = solve(s, mu0)
        G = np.array(fns["mf_jac"](s, a.tolist(), mu0, p), dtype=float).reshape(n, dim)
        A = np.linalg.solve(M, G)
        W = y[dim:].reshape(dim, dim - 1)
        return s[n:] + a.tolist() + np.concatenate((W[n:], A @ W)).ravel().tolist()

    return field, variational


def main() -> None:
    number = int(sys.argv[1]) if len(sys.argv) > 1 else 20000
    print(f"load average {os.getloadavg()[0]:.2f}; microseconds per call, best of 5 x {number}")
    print(f"{'system':22} {'n':>2} {'rhs ldl':>8} {'rhs numpy':>10} {'ratio':>6} {'var ldl':>8} {'var numpy':>10} {'ratio':>6}")
    slip = compile_system(reduce_spec(load_spec(ROOT / "specs" / "slip.yaml")))
    y = np.array(slip.model.fixed_point) + 0.01
    fun = slip.rhs(slip.model.mu0)
    var = slip.variational_rhs(slip.model.mu0, slip.dim - 1)
    yv = np.concatenate((y, np.ones(slip.dim * (slip.dim - 1))))
    print(f"{'slip (explicit)':22} {slip.n:>2} {best(partial(fun, 0.0, y), number):8.2f} {'':>10} {'':>6} "
          f"{best(partial(var, 0.0, yv), number // 5):8.2f}")
    texts = {"particle_turntable": scaling_specs.particle_turntable(),
             **{f"turntable_pendulum_{n}": scaling_specs.turntable_pendulum(n) for n in (2, 3, 5)},
             **{f"rotor_chain_{n}": scaling_specs.rotor_chain(n) for n in (3, 6)}}
    rng = np.random.default_rng(0)
    for name, text in texts.items():
        cs = compile_system(reduce_spec(parse_spec(text, f"{name}.yaml")))
        d, mu = cs.dim, cs.model.mu0
        y = rng.uniform(-0.3, 0.3, d)
        yv = np.concatenate((y, rng.normal(size=d * (d - 1))))
        fun, var = cs.rhs(mu), cs.variational_rhs(mu, d - 1)
        np_fun, np_var = numpy_paths(cs)
        # the bench times the same field both ways: rounding-level agreement
        assert np.allclose(fun(0.0, y), np_fun(0.0, y), rtol=1e-10, atol=1e-12)
        assert np.allclose(var(0.0, yv), np_var(0.0, yv), rtol=1e-10, atol=1e-12)
        r_ldl, r_np = best(partial(fun, 0.0, y), number), best(partial(np_fun, 0.0, y), number)
        v_ldl, v_np = best(partial(var, 0.0, yv), number // 5), best(partial(np_var, 0.0, yv), number // 5)
        print(f"{name:22} {cs.n:>2} {r_ldl:8.2f} {r_np:10.2f} {r_np / r_ldl:6.1f} {v_ldl:8.2f} {v_np:10.2f} "
              f"{v_np / v_ldl:6.1f}", flush=True)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
