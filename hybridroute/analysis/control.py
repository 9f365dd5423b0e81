"""What ``simulate`` measures on a controlled spec beyond the hybrid zero dynamics (docs/math.md §7).

The top level of a controlled simulation is the HZD: the closed loop from γ* ∈ Z ∩ Fix(Φ), with
the Poincaré map restricted to W = Z ∩ S (:class:`~hybridroute.numeric.model.ZeroDynamicsSystem`).
Here: how far the run strays from Z (max |y|, |ẏ| along it: integration error only, since Z is
invariant), the peak |u|, and with ``feedback`` the full-order closed loop ÿ = −k_p y − k_d ẏ
from γ* (its Poincaré spectrum on all of S, 2n − 1 eigenvalues: measured, not bounded, since the
closed loop is not reversible off Z) and from a start off Z (whether y → 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybridroute.flow.hybrid import HybridRun, Trajectory, run_hybrid, sample_trajectory
from hybridroute.flow.outcomes import FlowFailure
from hybridroute.numeric.model import NumericModel, ZeroDynamicsSystem
from hybridroute.options import SimulationOptions
from hybridroute.poincare.spectrum import PoincareSpectrum, poincare_spectrum

Array = np.ndarray

PERTURBATION = 1e-2  #: the off-Z start: γ* + PERTURBATION·max(1, |x_a*|) in each actuated coordinate
#: the run off Z converges to Z when max |(y, ẏ)| over the last simulated period is at most
#: CONVERGED × its maximum over the first period (the transverse dynamics contract); undecided
#: (None) with a single period
CONVERGED = 0.1


@dataclass(frozen=True)
class ClosedLoop:
    """The full-order closed loop with the output feedback.

    Attributes:
        gains: (k_p, k_d).
        poincare: the spectrum of P on S (2n − 1 eigenvalues) at the orbit from γ*, or None when
            a flow failed (``failure`` says why).
        perturbation: |(y, ẏ)| at the start off Z.
        max_output_error: max |(y, ẏ)| over the last period of the run from the start off Z.
        converged: whether that is at most :data:`CONVERGED` × the maximum over the first period
            (None with one period).
        peak_input: the peak |u| along the run off Z.
        times, outputs, inputs: y(t) and u(t) along the run off Z, for plots.
    """

    gains: tuple[float, float]
    poincare: PoincareSpectrum | None
    failure: str | None
    perturbation: float
    max_output_error: float | None
    converged: bool | None
    peak_input: float | None
    times: Array
    outputs: Array
    inputs: Array


@dataclass(frozen=True)
class ControlMeasures:
    """The controlled part of a simulation: ``inputs``, the largest |y| and |ẏ| along the HZD
    run (``max_output``, ``max_output_rate``), its peak |u|, and the ``closed_loop`` (None without
    feedback). ``times``, ``outputs`` and ``input_values`` sample y(t) and u(t) along the HZD run."""

    inputs: tuple[str, ...]
    max_output: float
    max_output_rate: float
    peak_input: float
    closed_loop: ClosedLoop | None
    times: Array
    outputs: Array
    input_values: Array

    def to_dict(self) -> dict[str, object]:
        from .result import _num, spectrum_dict

        cl = self.closed_loop
        return {
            "inputs": list(self.inputs),
            "max_abs_y": _num(self.max_output), "max_abs_y_dot": _num(self.max_output_rate),
            "peak_abs_u": _num(self.peak_input),
            "closed_loop": None if cl is None else {
                "gains": {"kp": cl.gains[0], "kd": cl.gains[1]},
                "poincare": None if cl.poincare is None else spectrum_dict(cl.poincare),
                "error": cl.failure,
                "perturbation": _num(cl.perturbation),
                "converged": cl.converged,
                "max_output_error": _num(cl.max_output_error),
                "peak_abs_u": _num(cl.peak_input),
            },
        }


def _along(system: ZeroDynamicsSystem, trajectory: Trajectory, mu: Array) -> tuple[Array, Array]:
    """(y, ẏ) and u at the rows of a sampled trajectory (2k and k columns)."""
    rows = trajectory.state
    outs = np.array([system.outputs(s, m) for s, m in zip(rows, mu, strict=True)]).reshape(len(rows), -1)
    us = np.array([system.control_input(s, m) for s, m in zip(rows, mu, strict=True)]).reshape(len(rows), -1)
    return outs, us


def _mu_rows(run: HybridRun, t: Array) -> Array:
    out = np.empty(len(t))
    for i, ti in enumerate(t):
        seg = run.segment_at(float(ti))
        out[i] = seg.mu if seg is not None else run.segments[-1].mu
    return out


def measure_control(model: NumericModel, hzd: ZeroDynamicsSystem, run: HybridRun, trajectory: Trajectory,
                    start: Array, mu0: float, s_minus: Array | None, options: SimulationOptions,
                    parameters: dict[str, float] | None, tolerance: float | None) -> ControlMeasures:
    """The measures of the module docstring for one controlled simulation (``run`` is the HZD's)."""
    k = hzd.k
    outs, us = _along(hzd, trajectory, _mu_rows(run, trajectory.t)) if len(trajectory.t) else (
        np.zeros((0, 2 * k)), np.zeros((0, k)))
    closed = None
    params = hzd.parameters
    if "kp" in params and "kd" in params:
        closed = _closed_loop(model, parameters, start, mu0, s_minus, options, tolerance)
    return ControlMeasures(
        inputs=model.inputs,
        max_output=float(np.max(np.abs(outs[:, :k]))) if len(outs) else 0.0,
        max_output_rate=float(np.max(np.abs(outs[:, k:]))) if len(outs) else 0.0,
        peak_input=float(np.max(np.abs(us))) if len(us) else 0.0, closed_loop=closed,
        times=trajectory.t, outputs=outs, input_values=us)


def off_z_start(system: ZeroDynamicsSystem, start: Array) -> Array:
    """γ* moved off Z: each actuated coordinate by PERTURBATION·max(1, |x_a*|)."""
    s = np.array(start, dtype=float)
    for name in system.model.inputs:
        i = system.state_names.index(name[len("u_"):])
        s[i] += PERTURBATION * max(1.0, abs(s[i]))
    return s


def _closed_loop(model: NumericModel, parameters: dict[str, float] | None, start: Array, mu0: float,
                 s_minus: Array | None, options: SimulationOptions, tolerance: float | None) -> ClosedLoop:
    full = model.bind(parameters, full_order=True)
    hzd = model.bind(parameters)
    assert isinstance(hzd, ZeroDynamicsSystem)
    gains = (full.parameters["kp"], full.parameters["kd"])
    spectrum, failure = None, None
    if s_minus is not None:
        sp = poincare_spectrum(full, s_minus, mu0, options, tolerance)
        if isinstance(sp, FlowFailure):
            failure = sp.message
        else:
            spectrum = sp
    perturbed = off_z_start(hzd, start)
    initial = float(np.max(np.abs(hzd.outputs(perturbed, mu0))))
    run = run_hybrid(full, perturbed, mu0, options, options.periods)
    empty = np.zeros(0)
    if run.outcome is not None or not run.segments:
        reason = run.outcome.message if run.outcome is not None else "no flow"
        return ClosedLoop(gains, spectrum, failure or f"the run from the start off Z failed: {reason}", initial,
                          None, None, None, empty, np.zeros((0, 2 * hzd.k)), np.zeros((0, hzd.k)))
    trajectory = sample_trajectory(full, run, model.cyclic)
    outs, us = _along(hzd, trajectory, _mu_rows(run, trajectory.t))
    t_end = float(trajectory.t[-1])
    period = t_end / max(1, options.periods)
    first = trajectory.t <= period
    last = trajectory.t >= t_end - period
    final = float(np.max(np.abs(outs[last])))
    converged = None if options.periods < 2 else bool(final <= CONVERGED * float(np.max(np.abs(outs[first]))))
    return ClosedLoop(gains, spectrum, failure, initial, final, converged, float(np.max(np.abs(us))),
                      trajectory.t, outs, us)
