"""Terminal output at 80 and 120 columns: no line is wider than the terminal, the pretty-printed
equations are folded by sympy (not re-wrapped by the terminal renderer), and the check table loses
no evidence. The width is fixed per test through COLUMNS (conftest fixes 120 for the others)."""

from __future__ import annotations

import pytest
import sympy
from conftest import SPECS
from rich.cells import cell_len
from typer.testing import CliRunner

from hybridroute.checks import certify_spec
from hybridroute.cli.main import app
from hybridroute.cli.render import PANEL_FRAME, display_names
from hybridroute.spec import load_spec, parse_spec
from hybridroute.symbolic.routh import reduce_spec

# one shape coordinate in a polynomial potential of degree 15: R = ẋ²/2 − μ²/2 − Σ cᵢ xⁱ is about 160
# columns wide in 2-D, and reduces in a moment
WIDE = f"""\
hybridroute: 1
name: wide_potential
coordinates: [x, theta]
cyclic: theta
parameters: {{{", ".join(f"c{i}: {i / 100}" for i in range(2, 16))}}}
lagrangian: x_dot**2/2 + theta_dot**2/2 - {" - ".join(f"c{i}*x**{i}" for i in range(2, 16))}
momentum: 0.5
guard: {{h: x - 1, direction: rising}}
reset: {{x_dot: -x_dot}}
involution: {{x: x}}
fixed_point: {{x: 0.5}}
"""

WIDTHS = (80, 120)


def _run(columns: int, *args: str) -> str:
    result = CliRunner().invoke(app, list(args), env={"COLUMNS": str(columns)})
    assert result.exit_code in (0, 1), result.output
    return result.stdout


def _widest(text: str) -> int:
    return max(cell_len(line) for line in text.splitlines())


def _panel_lines(text: str) -> list[str]:
    """The inside of a rich Panel: the text between '│ ' and ' │', trailing blanks removed."""
    return [line[2:-2].rstrip() for line in text.splitlines() if line.startswith("│") and line.endswith("│")]


@pytest.mark.parametrize("columns", WIDTHS)
def test_reduce_folds_wide_equations(tmp_path, columns):
    path = tmp_path / "wide.yaml"
    path.write_text(WIDE)
    out = _run(columns, "reduce", str(path))
    assert _widest(out) <= columns
    # the Routhian appears as sympy folds it for the panel's inner width, line for line: the terminal
    # renderer did not re-wrap (and so mangle) any line of the 2-D picture
    spec = parse_spec(WIDE, str(path))
    system = reduce_spec(spec)
    expected = sympy.pretty(sympy.Eq(sympy.Symbol("R"), system.routhian.xreplace(display_names(spec))),
                            use_unicode=True, wrap_line=True, num_columns=columns - PANEL_FRAME)
    assert _widest(expected) > columns - PANEL_FRAME - 2  # it is wide: the test exercises the folding
    want = [line.rstrip() for line in expected.splitlines()]
    inner = _panel_lines(out)
    starts = [i for i in range(len(inner)) if inner[i:i + len(want)] == want]
    assert starts, "the folded Routhian is not shown line for line"


def _evidence_cells(text: str) -> list[str]:
    """The last cell of each row of the check table, its lines joined."""
    rows: list[list[str]] = []
    current: list[str] = []
    for line in text.splitlines():
        if line.startswith("│"):
            current.append(line.strip("│").split("│")[-1])
        elif line.startswith(("├", "└")) and current:
            rows.append(current)
            current = []
    return [" ".join(r) for r in rows]


@pytest.mark.parametrize("columns", WIDTHS)
def test_check_table_fits_and_keeps_every_word(columns):
    out = _run(columns, "check", str(SPECS / "slip.yaml"))
    assert _widest(out) <= columns
    cert = certify_spec(load_spec(SPECS / "slip.yaml"))
    cells = _evidence_cells(out)
    assert len(cells) == len(cert.checks)
    for cell, check in zip(cells, cert.checks, strict=True):
        # whitespace aside, the whole detail is there (nothing cropped at the terminal's edge)
        assert "".join(check.detail.split()) in "".join(cell.split()), check.id


@pytest.mark.parametrize("columns", WIDTHS)
def test_simulate_fits(columns):
    out = _run(columns, "simulate", str(SPECS / "slip.yaml"))
    assert _widest(out) <= columns
