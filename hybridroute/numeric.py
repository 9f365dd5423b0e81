"""The numeric system: a :class:`~hybridroute.symbolic.routh.ReducedSystem` compiled to fast callables.

Parameters are replaced by their values; the momentum μ stays an *argument*, because a
full-space reset changes it (μ⁺ = p_θ(Δ(s⁻))) and the flow after the impact uses R^{μ⁺}
(MATH.md §2). Every callable takes ``(s, mu)`` with ``s`` in state order (``system.state``:
all x, then all ẋ) and returns floats or numpy float arrays.

Code generation never sees the user's names: the state, μ and θ are replaced (``xreplace``)
by generated :class:`sympy.Dummy` symbols, and the functions are lambdified in the fixed
argument order ``(s, mu)`` taken from the model's tuples, with common subexpressions
eliminated (``cse=True``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy

from .errors import SpecError, SpecProblem
from .symbolic.routh import ReducedSystem
from .symbolic.tools import as_sympy

Array = np.ndarray
State = Sequence[float] | np.ndarray  #: a state s in state order (a list or a numpy array)


class ThetaDependenceError(SpecError):
    """The guard or the reset depends on the cyclic coordinate θ.

    A simple hybrid Routhian system needs a cyclic guard and a reset that commutes with shifts
    of θ (MATH.md §2); otherwise the reduced system on TP does not exist.
    """


def _refuse(system: ReducedSystem, field: str, what: str) -> ThetaDependenceError:
    spec = system.spec
    loc = spec.where(field)
    return ThetaDependenceError([SpecProblem(
        spec.file, loc.line, loc.col, field,
        f"{what} depends on the cyclic coordinate '{spec.cyclic}', so it does not reduce to TP",
        f"an expression free of {spec.cyclic} (only {spec.cyclic}_dot may appear, through p_{spec.cyclic})")])


@dataclass(frozen=True)
class NumericSystem:
    """Fast numeric callables of the reduced system (MATH.md notation).

    Attributes:
        n: number of shape coordinates (the state has dimension 2n).
        state_names: names of the state components, in state order.
        mu0: the spec's momentum μ₀.
        fixed_point: γ*, as floats.
        direction: which crossings of h = 0 are impacts ('rising', 'falling', 'either').
        full_space_reset: whether Δ names θ or θ̇ (then μ may change at impacts).
        guard_gradient: ∇h when it is constant (h affine in s, as xi - l0), else None.

    Methods (``s``: a state, ``mu``: the momentum of the current flow):
        f(s, mu): X(s), the Routh vector field. jac(s, mu): DX(s).
        h(s, mu): the guard h(s). grad_h(s, mu): ∇h(s). h_lie(s, mu): (h(s), L_X h(s)) at once.
        reset(s, mu): Δ(s). reset_jac(s, mu): DΔ(s).
        phi(s): Φ(s). phi_jac(s): DΦ(s).
        theta_dot(s, mu): Θ(s; μ), the reconstruction θ̇ = Θ.
        mu_plus(s, mu): μ⁺ = p_θ after a full-space reset at s; None for a reset on TP.
        theta_plus(s, theta, mu): θ⁺ after a full-space reset that names θ; None otherwise.
        variational(z, mu): the right-hand side of the variational system ż = (X(s), DX(s)·W) for
            z = (s, W flattened row by row), W a 2n × (2n − 1) matrix (the images Y·DΔ·U of a
            basis U of TS, which is all the monodromy needs), in one generated function.
    """

    n: int
    state_names: tuple[str, ...]
    mu0: float
    fixed_point: Array
    direction: str
    full_space_reset: bool
    guard_gradient: Array | None
    _f: Callable[..., Any]
    _jac: Callable[..., Any]
    _h: Callable[..., Any]
    _grad_h: Callable[..., Any]
    _h_lie: Callable[..., Any]
    _reset: Callable[..., Any]
    _reset_jac: Callable[..., Any]
    _phi: Callable[..., Any]
    _phi_jac: Callable[..., Any]
    _theta_dot: Callable[..., Any]
    _mu_plus: Callable[..., Any] | None
    _theta_plus: Callable[..., Any] | None
    _f_ode: Callable[..., Any]
    _variational_ode: Callable[..., Any]

    def f(self, s: State, mu: float) -> Array:
        return np.array(self._f(_floats(s), mu), dtype=float)

    def jac(self, s: State, mu: float) -> Array:
        return np.array(self._jac(_floats(s), mu), dtype=float)

    def h(self, s: State, mu: float) -> float:
        return float(self._h(_floats(s), mu))

    def grad_h(self, s: State, mu: float) -> Array:
        return np.array(self._grad_h(_floats(s), mu), dtype=float)

    def h_lie(self, s: State, mu: float) -> tuple[float, float]:
        h, lie = self._h_lie(_floats(s), mu)
        return float(h), float(lie)

    def reset(self, s: State, mu: float) -> Array:
        return np.array(self._reset(_floats(s), mu), dtype=float)

    def reset_jac(self, s: State, mu: float) -> Array:
        return np.array(self._reset_jac(_floats(s), mu), dtype=float)

    def phi(self, s: State) -> Array:
        return np.array(self._phi(_floats(s)), dtype=float)

    def phi_jac(self, s: State) -> Array:
        return np.array(self._phi_jac(_floats(s)), dtype=float)

    def theta_dot(self, s: State, mu: float) -> float:
        return float(self._theta_dot(_floats(s), mu))

    def mu_plus(self, s: State, mu: float) -> float | None:
        if self._mu_plus is None:
            return None
        return float(self._mu_plus(_floats(s), mu))

    def theta_plus(self, s: State, theta: float, mu: float) -> float | None:
        if self._theta_plus is None:
            return None
        return float(self._theta_plus(_floats(s), theta, mu))

    def variational(self, z: State, mu: float) -> Array:
        return np.array(self._variational_ode(mu, 0.0, _floats(z)), dtype=float)

    @property
    def dim(self) -> int:
        """The state dimension 2n."""
        return 2 * self.n


def _floats(s: State) -> Sequence[float]:
    """A state as Python floats: generated code is much faster on them than on numpy scalars."""
    return s.tolist() if isinstance(s, np.ndarray) else s


def _lambdify(args: list[Any], exprs: Any, cse: bool) -> Callable[..., Any]:
    """Lambdify ``exprs`` in ``args`` (Dummy symbols only), for scalar float arguments.

    The ``math`` module is used (it is several times faster than numpy on scalars and raises
    on domain errors instead of warning); an expression ``math`` cannot print falls back to
    numpy. Either way the result is checked to be callable code, not evaluated here.
    """
    try:
        return sympy.lambdify(args, exprs, modules="math", cse=cse, docstring_limit=0)
    except (NameError, TypeError, KeyError):  # pragma: no cover - functions math has no name for
        return sympy.lambdify(args, exprs, modules="numpy", cse=cse, docstring_limit=0)


def compile_system(system: ReducedSystem, cse: bool = True) -> NumericSystem:
    """Compile ``system`` to a :class:`NumericSystem`.

    Args:
        system: the reduced system.
        cse: eliminate common subexpressions (the default; ``False`` exists so a test can check
            that both give the same numbers).

    Returns:
        the numeric system.

    Raises:
        ThetaDependenceError: when the guard or the reduced reset depends on θ.
    """
    spec = system.spec
    if system.guard_depends_on_theta:
        raise _refuse(system, "guard.h", "the guard")
    if system.reset_depends_on_theta:
        bad = next((name for name, e in spec.reset if spec.theta in e.free_symbols), None)
        raise _refuse(system, f"reset.{bad}" if bad else "reset", "the reset")

    dim = 2 * system.n
    s_d = [sympy.Dummy(f"s{i}") for i in range(dim)]
    mu_d = sympy.Dummy("mu")
    theta_d = sympy.Dummy("theta")
    rename: dict[sympy.Basic, sympy.Basic] = dict(zip(system.state, s_d, strict=True))
    rename[system.mu] = mu_d
    rename[spec.theta] = theta_d
    values = {spec.symbols[name]: v for name, v in spec.parameters}

    def prep(e: sympy.Expr) -> sympy.Expr:
        out = as_sympy(e).xreplace(values).xreplace(rename)
        stray = out.free_symbols - set(s_d) - {mu_d, theta_d}
        if stray:  # pragma: no cover - the reduction leaves only the state, parameters and mu
            raise AssertionError(f"unexpected symbols {stray} in a compiled expression")
        return out

    S = sympy.Matrix(s_d)
    X = sympy.Matrix([prep(e) for e in system.vector_field])
    DX = X.jacobian(S)
    h = prep(system.guard)
    grad = sympy.Matrix([sympy.diff(h, v) for v in s_d])
    lie = (grad.T * X)[0, 0]
    D = sympy.Matrix([prep(e) for e in system.reset])
    Phi = sympy.Matrix([prep(e) for e in system.phi])
    theta_dot = prep(system.theta_dot)

    args = [s_d, mu_d]

    def rows(M: sympy.Matrix) -> list[list[sympy.Expr]]:
        return [list(M.row(i)) for i in range(M.rows)]

    # the variational system in one function: (X, DX·W) with W's entries as arguments
    y_d = [sympy.Dummy(f"y{i}") for i in range(dim * (dim - 1))]
    XY = DX * sympy.Matrix(dim, dim - 1, y_d)
    # X and the variational system in the solver's signature (mu, t, y): functools.partial(fn, mu)
    # is then the right-hand side itself, without a Python wrapper frame per evaluation
    t_d = sympy.Dummy("t")
    f_ode = _lambdify([mu_d, t_d, s_d], list(X), cse)
    variational_ode = _lambdify([mu_d, t_d, s_d + y_d], list(X) + list(XY), cse)

    mu_plus = None if system.mu_plus is None else _lambdify(args, prep(system.mu_plus), cse)
    theta_plus = None if system.theta_reset is None else \
        _lambdify([s_d, theta_d, mu_d], prep(system.theta_reset), cse)
    return NumericSystem(
        n=system.n,
        state_names=tuple(system.state_names),
        mu0=float(spec.momentum),
        fixed_point=np.array([float(v) for v in system.fixed_point], dtype=float),
        direction=spec.guard_direction,
        full_space_reset=spec.full_space_reset,
        guard_gradient=np.array([float(e) for e in grad], dtype=float)
        if all(e.free_symbols.isdisjoint(set(s_d) | {mu_d}) for e in grad) else None,
        _f=_lambdify(args, list(X), cse),
        _jac=_lambdify(args, rows(DX), cse),
        _h=_lambdify(args, h, cse),
        _grad_h=_lambdify(args, list(grad), cse),
        _h_lie=_lambdify(args, [h, lie], cse),
        _reset=_lambdify(args, list(D), cse),
        _reset_jac=_lambdify(args, rows(D.jacobian(S)), cse),
        _phi=_lambdify([s_d], list(Phi), cse),
        _phi_jac=_lambdify([s_d], rows(Phi.jacobian(S)), cse),
        _theta_dot=_lambdify(args, theta_dot, cse),
        _mu_plus=mu_plus,
        _theta_plus=theta_plus,
        _f_ode=f_ode,
        _variational_ode=variational_ode,
    )
