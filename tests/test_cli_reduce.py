"""``hybridroute reduce`` (rich, --latex, --json), the notebook API, and a fast ``--help``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest
import sympy
from typer.testing import CliRunner

import hybridroute
from hybridroute.cli.main import app
from hybridroute.spec import MU, load_spec
from hybridroute.spec.expr import parse_expression
from hybridroute.symbolic.routh import ReducedSystem, reduce_spec

SPECS = Path(__file__).resolve().parent.parent / "specs"
PAPER_SPECS = ["slip", "spring_pendulum", "flywheel_cart"]


@cache
def reduced(name: str) -> ReducedSystem:
    return reduce_spec(load_spec(SPECS / f"{name}.yaml"))


def invoke(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(app, list(args))
    return result.exit_code, result.stdout, result.stderr


def read_back(text: str, system: ReducedSystem) -> sympy.Expr:
    """A --json string read with the safe parser and the spec's own names (plus mu)."""
    names = dict(system.spec.symbols)
    names["mu"] = MU
    return parse_expression(text, names)


@pytest.mark.parametrize("name", PAPER_SPECS)
def test_json_reads_back_to_the_library_objects(name: str, monkeypatch) -> None:
    # The objects to read back to are those the command printed: its own reduction, recorded as it
    # returns. Each simplification of a reduction has a CPU-time bound, so a second, separate
    # reduction is not guaranteed to be the same tree on a loaded machine (it is the same system).
    made: list[ReducedSystem] = []

    def recording(spec, *args, **kwargs):
        made.append(reduce_spec(spec, *args, **kwargs))
        return made[-1]

    monkeypatch.setattr("hybridroute.symbolic.routh.reduce_spec", recording)
    code, out, err = invoke("reduce", "--json", str(SPECS / f"{name}.yaml"))
    assert code == 0, err
    assert len(made) == 1
    system = made[0]
    data = json.loads(out)
    assert data["simplified"] is system.complete
    assert data["state"] == list(system.state_names)
    # exact equality of the expression trees: str() then the safe parser is a faithful round trip
    assert read_back(data["routhian"], system) == system.routhian
    assert read_back(data["theta_dot"], system) == system.theta_dot
    assert list(data["accelerations"]) == [f"{c}_ddot" for c in system.spec.shape]
    for (key, text), acc in zip(data["accelerations"].items(), system.accelerations, strict=True):
        assert read_back(text, system) == acc, key
    for text, eq in zip(data["routh_equations"], system.routh_equations, strict=True):
        assert read_back(text, system) == eq
    assert data["mu_plus"] is None


def test_json_of_a_full_space_reset_has_mu_plus(tmp_path: Path) -> None:
    text = (SPECS / "flywheel_cart.yaml").read_text().replace("reset:\n  x_dot: -x_dot\n",
                                                               "reset:\n  x_dot: -x_dot\n  theta_dot: 0\n")
    path = tmp_path / "locked.yaml"
    path.write_text(text)
    system = reduce_spec(load_spec(path))
    code, out, _ = invoke("reduce", "--json", str(path))
    assert code == 0
    assert read_back(json.loads(out)["mu_plus"], system) == system.mu_plus


@pytest.mark.parametrize("name", PAPER_SPECS)
def test_latex_is_an_align_block_with_every_equation(name: str) -> None:
    system = reduced(name)
    code, out, _ = invoke("reduce", "--latex", str(SPECS / f"{name}.yaml"))
    assert code == 0
    lines = out.strip().splitlines()
    assert lines[0] == r"\begin{align*}" and lines[-1] == r"\end{align*}"
    rows = lines[1:-1]
    n = system.n
    assert len(rows) == 3 + 2 * n  # p_theta, theta_dot, R, n Routh equations, n accelerations
    assert all(r.endswith(r", \\") for r in rows[:-1]) and rows[-1].endswith(".")
    assert all(r.count("&=") == 1 for r in rows)
    body = "\n".join(rows)
    assert body.count("{") == body.count("}")
    assert "_dot" not in body and "mu" not in body.replace(r"\mu", "")  # names are typeset
    assert rows[2] == r"R^{\mu} &= " + sympy.latex(system.routhian, symbol_names=_latex_names(system)) + r", \\"


def _latex_names(system: ReducedSystem) -> dict[sympy.Symbol, str]:
    from hybridroute.cli.render import latex_names

    return latex_names(system.spec)


def test_rich_output_shows_routhian_equations_and_theta() -> None:
    code, out, _ = invoke("reduce", str(SPECS / "slip.yaml"))
    assert code == 0
    for text in ("Routhian", "Routh equations", "Reconstruction", "Hessian of R", "p_θ", "Guard"):
        assert text in out


def test_spec_name_is_not_rich_markup(tmp_path: Path) -> None:
    """A name like "[/x]" is text: rich would raise MarkupError on it as markup (exit 3 before)."""
    text = (SPECS / "spring_pendulum.yaml").read_text().replace("name: spring_pendulum", 'name: "[/x] [bold]y"')
    path = tmp_path / "markup.yaml"
    path.write_text(text)
    code, out, err = invoke("reduce", str(path))
    assert code == 0, err
    assert "[/x] [bold]y" in out


def test_latex_and_json_together_is_a_usage_error() -> None:
    code, _, err = invoke("reduce", "--latex", "--json", str(SPECS / "slip.yaml"))
    assert code == 2
    assert "choose one of --latex and --json" in err and "internal error" not in err


def test_help_texts_teach() -> None:
    code, out, _ = invoke("--help")
    assert code == 0 and "Exit codes" in out and "hybridroute reduce specs/slip.yaml" in out
    code, out, _ = invoke("reduce", "--help")
    assert code == 0 and "Example" in out and "Exit codes" in out
    code, out, _ = invoke("schema", "--help")
    assert code == 0 and "Example" in out


def test_help_imports_neither_sympy_nor_scipy() -> None:
    """In a fresh interpreter: import the CLI and run --help; the heavy libraries stay unloaded."""
    code = (
        "import sys\n"
        "from hybridroute.cli.main import app\n"
        "try:\n    app(['--help'])\nexcept SystemExit:\n    pass\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'sympy', 'scipy', 'numpy', 'mpmath', 'matplotlib'})\n"
        "print('HEAVY', heavy)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "COLUMNS": "120"})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "HEAVY []"


def test_notebook_api() -> None:
    """Everything the CLI shows, as Python values, without the CLI."""
    spec = hybridroute.load_spec(SPECS / "spring_pendulum.yaml")
    system = hybridroute.reduce_spec(spec)
    assert isinstance(system, hybridroute.ReducedSystem) and isinstance(spec, hybridroute.Spec)
    r, r_dot = spec.symbols["r"], spec.symbols["r_dot"]
    values = {n: v for n, v in spec.parameters}
    m, k, mu = values["m"], values["k"], spec.momentum
    # the paper's R = ½(mṙ² − kr² − μ²/(mr²)) with the spec's numbers
    assert sympy.simplify(system.numeric(system.routhian) - (m * r_dot**2 - k * r**2 - mu**2 / (m * r**2)) / 2) == 0
    assert hybridroute.parse_expression("2*r", {"r": r}) == 2 * r
    assert hybridroute.json_schema()["title"].startswith("hybridroute spec")
    with pytest.raises(hybridroute.SpecError) as info:
        hybridroute.parse_spec("hybridroute: 1\n", "x.yaml")
    assert all(isinstance(p, hybridroute.SpecProblem) for p in info.value.problems)
    assert "reduce_spec" in dir(hybridroute)
