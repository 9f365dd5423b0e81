"""Short ``repr`` and notebook ``_repr_html_`` of the pipeline's results: :class:`~hybridroute.spec.Spec`,
:class:`~hybridroute.symbolic.routh.ReducedSystem` and :class:`~hybridroute.checks.Certification`.

A ``repr`` is one line that says what the object is and its few defining facts; the HTML is a
small well-formed XHTML fragment (a ``<div>`` with a table; the Routhian as MathML), so Jupyter
shows it and a test can parse it. The full content stays in the attributes and in ``to_dict()``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from html import escape
from typing import Any

#: longest expression text in a repr before it is cut with "..."
REPR_EXPR = 60


def _short(text: object, limit: int = REPR_EXPR) -> str:
    s = " ".join(str(text).split())
    return s if len(s) <= limit else s[: limit - 3] + "..."


def _table(title: str, rows: Sequence[tuple[str, str]], raw: frozenset[int] = frozenset()) -> str:
    """A titled two-column table; the values of the rows whose index is in ``raw`` are markup already."""
    body = "".join(f"<tr><th style=\"text-align:left\">{escape(k)}</th>"
                   f"<td style=\"text-align:left\">{v if i in raw else escape(v)}</td></tr>"
                   for i, (k, v) in enumerate(rows))
    return f"<div><strong>{escape(title)}</strong><table>{body}</table></div>"


# -- Spec ------------------------------------------------------------------------------------------

def spec_repr(spec: Any) -> str:
    return (f"<Spec {spec.name!r} ({spec.file}): coordinates ({', '.join(spec.coordinates)}), cyclic {spec.cyclic}, "
            f"mu = {spec.momentum}, guard {_short(spec.guard, 40)} {spec.guard_direction}>")


def spec_html(spec: Any) -> str:
    rows = [("file", spec.file), ("coordinates", ", ".join(spec.coordinates)), ("cyclic", spec.cyclic),
            ("parameters", ", ".join(f"{n} = {v}" for n, v in spec.parameters)), ("momentum mu", str(spec.momentum)),
            ("Lagrangian", str(spec.lagrangian)), ("guard", f"h = {spec.guard} ({spec.guard_direction})"),
            ("reset", ", ".join(f"{k} -> {e}" for k, e in spec.reset)),
            ("gamma*", ", ".join(f"{n} = {v}" for n, v in zip(spec.state_names, spec.fixed_point, strict=True)))]
    if spec.description:
        rows.insert(0, ("description", spec.description))
    return _table(f"Spec {spec.name}", rows)


# -- ReducedSystem ---------------------------------------------------------------------------------

def system_repr(system: Any) -> str:
    return (f"<ReducedSystem {system.spec.name!r}: n = {system.n}, state ({', '.join(system.state_names)}), "
            f"R = {_short(system.routhian)}>")


def system_html(system: Any) -> str:
    from hybridroute.symbolic.mathml import routhian_mathml, to_mathml

    spec = system.spec
    rows = [("state", ", ".join(system.state_names)),
            ("Routhian", routhian_mathml(system)),
            (f"{spec.cyclic}_dot = Theta", to_mathml(system.theta_dot, spec, spec.theta_dot, display="inline")),
            ("accelerations", "<br/>".join(to_mathml(e, spec, a, display="inline")
                                          for a, e in zip(spec.xddot, system.accelerations, strict=True))
             if system.accelerations is not None else
             f"mass-matrix form M x_ddot = f (n = {system.n}), solved numerically"),
            ("guard", to_mathml(system.guard, spec, display="inline") + f" = 0 ({escape(spec.guard_direction)})")]
    if not system.complete:
        rows.append(("note", "some simplifications ran out of time: correct but not simplified"))
    return _table(f"ReducedSystem {spec.name} (reduction of {spec.cyclic})", rows, frozenset({1, 2, 3, 4}))


# -- Certification ---------------------------------------------------------------------------------

def certification_repr(cert: Any) -> str:
    counts = Counter(c.status for c in cert.checks)
    tally = ", ".join(f"{counts[s]} {s}" for s in ("pass", "warn", "fail", "undecided") if counts[s])
    return (f"<Certification {cert.spec!r}: {'certified' if cert.ok else 'NOT certified'} "
            f"({len(cert.checks)} checks: {tally}), r = {cert.fix_dim}, beta = {cert.reset_rank}>")


def certification_html(cert: Any) -> str:
    colour = {"pass": "#1a7f37", "fail": "#cf222e", "warn": "#9a6700", "undecided": "#8250df"}
    head = "".join(f"<th style=\"text-align:left\">{h}</th>" for h in ("check", "status", "method", "evidence"))
    rows = "".join(
        f"<tr><td style=\"text-align:left\">{escape(c.id)}</td>"
        f"<td style=\"text-align:left;color:{colour[c.status]}\">{escape(c.status)}</td>"
        f"<td style=\"text-align:left\">{escape(c.method)}</td><td style=\"text-align:left\">{escape(c.detail)}</td></tr>"
        for c in cert.checks)
    verdict = "certified" if cert.ok else "NOT certified"
    facts = f"r = dim Fix(Phi) = {cert.fix_dim}, beta = rank DDelta|TS = {cert.reset_rank}"
    return (f"<div><strong>{escape(cert.spec)}: {verdict}</strong> ({escape(facts)})"
            f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table></div>")


def _simulation_facts(r: Any) -> list[tuple[str, str]]:
    """What a simulation established, in the words of the terminal table."""
    rows = [("outcome", "periodic" if r.periodic else (r.outcome.kind.name if r.outcome is not None
                                                       else "not periodic"))]
    if r.t_impact is not None:
        rows.append(("t_i", f"{r.t_impact:.12g}"))
    if r.periodic:
        k = f" ({r.period_multiple} impacts)" if r.period_multiple and r.period_multiple > 1 else ""
        rows.append(("period", f"{r.period:.12g}{k}"))
        rows.append(("closure error", f"{r.closure_error:.2e}"))
    sp = r.spectrum
    if sp is not None:
        eig = ", ".join(f"{complex(v).real:+.6g}{complex(v).imag:+.3g}i" for v in sp.eigenvalues)
        n = len(sp.eigenvalues)
        rows.append((f"{n} eigenvalue{'s' if n != 1 else ''} of DP", eig))
        rows.append(("Lambda0, Lambda1 (tau)", f"{sp.Lambda0}, {sp.Lambda1} ({sp.tolerance:.1e})"))
        rows.append(("verdict", str(sp.verdict)))
    elif r.spectrum_withheld:
        rows.append(("spectrum", f"withheld: {r.spectrum_withheld}"))
    return rows


def simulation_repr(r: Any) -> str:
    facts = dict(_simulation_facts(r))
    keep = [f"{k}={facts[k]}" for k in ("outcome", "period", "verdict") if k in facts]
    return f"SimulationResult({r.spec!r}, {', '.join(keep)})"


def simulation_html(r: Any) -> str:
    return _table(f"SimulationResult {r.spec}", _simulation_facts(r))


def model_repr(model: Any) -> str:
    params = ", ".join(f"{k}={v:g}" for k, v in zip(model.parameter_names, model.parameter_values, strict=True))
    return (f"NumericModel({model.name!r}, n={model.n}, state=({', '.join(model.state_names)}), {params}, "
            f"{len(model.source.splitlines())} lines of generated code)")
