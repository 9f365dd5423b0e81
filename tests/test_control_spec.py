"""The ``control:`` section: refused inputs give their exact located line, exit 2, no traceback;
a valid one gives γ* completed in Z ∩ Fix(Φ) and the gains as parameters.

The base is the shipped controlled SLIP; each case replaces lines of it (1-based). The expected
lines were written by hand from the case: line and column point at the item, key or value the
message is about (``actuated: [theta]`` has ``theta`` at column 14 of line 31; a key of
``virtual_constraints`` at column 5 of its line; its value at column 9).
"""

from __future__ import annotations

from pathlib import Path

import pytest
import sympy
from typer.testing import CliRunner

from hybridroute.cli.main import app
from hybridroute.errors import EXIT_INPUT
from hybridroute.spec import parse_spec

SPEC = Path(__file__).resolve().parents[1] / "specs" / "slip_hzd.yaml"
BASE = SPEC.read_text().splitlines()


def variant(changes: dict[int, str]) -> str:
    lines = list(BASE)
    for number, text in changes.items():
        lines[number - 1] = text
    return "\n".join(lines) + "\n"


CASES = [
    ("input-on-cyclic", {31: "  actuated: [theta]"},
     ["31:14: control.actuated[0]: 'theta' is the cyclic coordinate, which must stay unactuated (the theorem of "
      "docs/math.md §7 assumes no input on theta) (one of the shape coordinates: xi, phi)"]),
    ("unknown-actuated", {31: "  actuated: [xj]"},
     ["31:14: control.actuated[0]: 'xj' is not a shape coordinate (one of: xi, phi)"]),
    ("all-actuated", {31: "  actuated: [xi, phi]"},
     ["31:13: control.actuated: every shape coordinate is actuated (2 of 2) (at least one unactuated shape "
      "coordinate: the zero dynamics live on it)"]),
    ("constraint-on-unactuated", {33: "    phi: a + b*xi**2"},
     ["33:5: control.virtual_constraints.phi: 'phi' is not actuated: a virtual constraint x_a = h(x_u) is imposed "
      "by an input on x_a (a constraint for each actuated coordinate: xi)"]),
    ("constraint-with-velocity", {33: "    xi: a + b*phi_dot**2"},
     ["33:9: control.virtual_constraints.xi: the virtual constraint depends on the velocities phi_dot (a holonomic "
      "constraint h(x_u) of the unactuated coordinates phi and parameters)"]),
    ("constraint-on-actuated", {33: "    xi: a + b*xi**2"},
     ["33:9: control.virtual_constraints.xi: the virtual constraint depends on xi, which are not unactuated shape "
      "coordinates (a holonomic constraint h(x_u) of the unactuated coordinates phi and parameters)"]),
    ("unknown-constraint", {33: "    zeta: 1"},
     ["33:5: control.virtual_constraints.zeta: 'zeta' is not an actuated coordinate (one of the actuated "
      "coordinates: xi)"]),
    ("too-few-constraints", {32: "  virtual_constraints: {}", 33: ""},
     ["32:24: control.virtual_constraints: 1 actuated coordinates but 0 virtual constraints (none for xi) (one "
      "constraint per actuated coordinate)"]),
    ("gain-clashes", {11: "  m: 1.0\n  kp: 3"},
     ["35:18: control.feedback.kp: the gain becomes the parameter 'kp', a name the spec already declares (another "
      "name for the spec's own 'kp')"]),
    ("negative-gain", {34: "  feedback: {kp: -1, kd: 40}"},
     ["34:18: control.feedback.kp: -1 is too small (at least 0)"]),
    ("unknown-field", {34: "  feedbak: {kp: 1, kd: 40}"},
     ["34:3: control.feedbak: unknown field 'feedbak' (did you mean 'feedback'?)"]),
]


@pytest.mark.parametrize(("changes", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_control_gives_located_lines_and_exit_2(tmp_path: Path, changes: dict[int, str],
                                                    expected: list[str]) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(variant(changes))
    result = CliRunner().invoke(app, ["reduce", str(path)])
    assert result.exit_code == EXIT_INPUT
    assert "Traceback" not in result.stderr + result.stdout
    assert result.stderr.splitlines() == [f"{path}:{line}" for line in expected]


def test_fixed_point_is_completed_in_Z_and_Fix_Phi() -> None:
    # Fix(Phi) = {phi = 0, xi_dot = 0}; on Z, xi = a + b*0 = a = 9/10 and xi_dot = 2 b phi phi_dot = 0
    spec = parse_spec(SPEC.read_text(), str(SPEC))
    assert spec.fixed_point == (sympy.Rational(9, 10), 0, 0, 1)
    assert spec.fixed_point_given == frozenset({"phi_dot"})
    assert spec.control is not None and spec.control.inputs == ("u_xi",)
    assert dict(spec.parameters)["kp"] == 400 and dict(spec.parameters)["kd"] == 40


def test_fixed_point_off_Z_is_refused(tmp_path: Path) -> None:
    # xi = 0.8 with phi = 0 from Fix(Phi) is off Z (h(0) = 0.9): no point of Z ∩ Fix(Phi) has it
    path = tmp_path / "off.yaml"
    path.write_text(variant({36: "  phi_dot: 1.0\n  xi: 0.8"}))
    result = CliRunner().invoke(app, ["reduce", str(path)])
    assert result.exit_code == EXIT_INPUT
    assert result.stderr.startswith(f"{path}:36:3: fixed_point: the given components are not in Z ∩ Fix(Phi)")


def test_a_declared_family_lives_in_Z_and_Fix_Phi(tmp_path: Path) -> None:
    # Fix(Phi) = {phi = 0, xi_dot = 0} leaves xi and phi_dot free, but on Z xi = h(0) = a: the family of
    # the hybrid zero dynamics has phi_dot (and the parameters, which move Z) only. The section is
    # appended after the last line (BASE has 61 lines: the family key is line 62, its vary item line 63,
    # column 10, after the 9 characters of "  vary: [").
    assert len(BASE) == 61
    good = variant({61: BASE[60] + "\nfamily:\n  vary: [phi_dot=0.9:1.1:3]"})
    spec = parse_spec(good, "good.yaml")
    assert spec.family is not None and [a.name for a in spec.family.vary] == ["phi_dot"]
    path = tmp_path / "xi.yaml"
    path.write_text(variant({61: BASE[60] + "\nfamily:\n  vary: [xi=0.85:0.95:3]"}))
    result = CliRunner().invoke(app, ["reduce", str(path)])
    assert result.exit_code == EXIT_INPUT and "Traceback" not in result.stderr + result.stdout
    [line] = result.stderr.splitlines()
    assert line.startswith(f"{path}:63:10: family.vary[0]: ") and "'xi'" in line
