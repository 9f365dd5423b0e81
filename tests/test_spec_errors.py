"""Bad specs: each must give its exact located error lines, exit code 2, no traceback, and run nothing.

Every case is the small valid spec BASE with some lines replaced. The expected lines were written
by hand from the text of the case (line and column are 1-based, and point at the character the
message is about: the key of an unknown field, the character of an expression that is refused,
the value of a field with the wrong type). None of them was copied from the tool's output.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hybridroute.cli.main import app
from hybridroute.errors import EXIT_INPUT, SpecError
from hybridroute.spec import parse_spec

BASE = """\
hybridroute: 1
name: base
coordinates: [r, theta]
cyclic: theta
parameters:
  m: 1.0
  k: 4.0
  r_w: 1.2
lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2
momentum: 1.0
guard:
  h: r - r_w
  direction: rising
reset:
  r_dot: -r_dot
involution:
  r: r
fixed_point:
  r: 1.0
"""

ALLOWED = "numbers, declared names, pi, E, + - * / **, parentheses and the allowed functions"
FUNCS = "sin, cos, tan, asin, acos, atan, atan2, sinh, cosh, tanh, exp, log, sqrt, Abs, sign, Min, Max"
IN_FIX = "a point with F(x) = x and DF(x) x_dot = -x_dot"


def variant(changes: dict[int, str]) -> str:
    """BASE with line ``n`` (1-based) replaced by ``changes[n]`` (which may hold several lines,
    or be empty to delete the line)."""
    lines = BASE.splitlines()
    out = []
    for i, line in enumerate(lines, start=1):
        if i in changes:
            if changes[i]:
                out.append(changes[i])
        else:
            out.append(line)
    return "\n".join(out) + "\n"


# (id, changes, expected lines without the "FILE:" prefix). Columns are worked out in comments
# where they are not obvious.
CASES: list[tuple[str, dict[int, str], list[str]]] = [
    # the value starts at column 13; the outer call (at offset 0) calls an attribute
    ("import-os-system", {9: "lagrangian: __import__('os').system('touch MARKER')"},
     [f"9:13: lagrangian: only the allowed functions may be called ({FUNCS})"]),
    ("dunder-name", {9: "lagrangian: __builtins__"},
     [f"9:13: lagrangian: dunder name '__builtins__' is not allowed ({ALLOWED})"]),
    ("attribute", {9: "lagrangian: r.real"},
     [f"9:13: lagrangian: attribute access is not allowed ({ALLOWED})"]),
    ("subscript", {9: "lagrangian: m*r[0]"},  # r[0] starts at offset 2
     [f"9:15: lagrangian: subscripts are not allowed ({ALLOWED})"]),
    # quoted (': ' would end a plain scalar): the quote is column 13, 'lambda' is at offset 3 -> 13 + 1 + 3
    ("lambda", {9: 'lagrangian: "m*(lambda q: q)"'},
     [f"9:17: lagrangian: lambda expressions are not allowed ({ALLOWED})"]),
    ("string", {9: "lagrangian: m*'abc'"},
     [f"9:15: lagrangian: strings are not allowed ({ALLOWED})"]),
    ("comparison", {9: "lagrangian: r < 1"},
     [f"9:13: lagrangian: comparisons are not allowed ({ALLOWED})"]),
    ("floor-division", {9: "lagrangian: r // 2"},
     [f"9:13: lagrangian: operator '//' is not allowed ({ALLOWED})"]),
    # "r_dot**2 + 9**9**9": 9**9 is computed (387420489), the outer exponent at offset 14 is refused
    ("power-tower", {9: "lagrangian: r_dot**2 + 9**9**9"},
     ["9:27: lagrangian: exponent is too large (|exponent| <= 100)"]),
    ("unknown-function", {9: "lagrangian: m*sinn(r)"},
     ["9:15: lagrangian: function 'sinn' is not allowed (did you mean 'sin'?)"]),
    ("arity", {9: "lagrangian: m*atan2(r)"},
     ["9:15: lagrangian: atan2() takes 2 arguments, got 1 (atan2(x, x))"]),
    ("syntax-error", {9: "lagrangian: m*(r + 1"},
     [f"9:15: lagrangian: syntax error: '(' was never closed ({ALLOWED})"]),
    ("non-ascii", {9: "lagrangian: m*r_dot²"},  # '²' at offset 7
     ["9:20: lagrangian: character '²' (U+00B2) is not allowed (ASCII only: spell names out, e.g. xi for ξ)"]),
    ("mu-in-lagrangian", {9: "lagrangian: m*r_dot**2/2 + mu*r"},  # 'mu' at offset 15
     ["9:28: lagrangian: 'mu' (the value of p_theta) cannot appear here "
      "(L, h and Delta are functions of q and q_dot; mu is given by 'momentum')"]),
    # "r - r_ww": the name is at offset 4 of a value starting at column 6
    ("undeclared-name", {12: "  h: r - r_ww"},
     ["12:10: guard.h: undeclared name 'r_ww' (did you mean 'r_w'?)"]),
    ("acceleration-in-guard", {12: "  h: r_ddot"},
     ["12:6: guard.h: 'r_ddot' cannot appear here (accelerations are not part of the state: use coordinates and velocities)"]),
    ("python-tag", {6: '  m: !!python/object/apply:os.system ["touch MARKER"]'},
     ["6:6: parameters.m: YAML tag '!!python/object/apply:os.system' is not allowed (plain values without tags)"]),
    ("str-tag", {10: "momentum: !!str 1"},
     ["10:11: momentum: YAML tag '!!str' is not allowed (plain values without tags)"]),
    ("non-specific-tag", {10: "momentum: ! 1"},
     ["10:11: momentum: YAML tag '!' is not allowed (plain values without tags)"]),
    ("anchor-alias", {7: "  k: &K 4.0", 8: "  r_w: *K"},
     ["7:6: parameters.k: YAML anchor '&K' is not allowed (write the value out)",
      "8:8: parameters.r_w: YAML alias '*K' is not allowed (write the value out)"]),
    # the merged mapping is not read, so h is missing from guard (whose mapping starts at 12:3)
    ("merge-key", {12: "  <<: {h: r - r_w}"},
     ["12:3: guard.<<: YAML merge key '<<' is not allowed (write the fields out)",
      "12:3: guard.h: missing required field 'h' (the guard function h of the shape coordinates and velocities)"]),
    ("duplicate-key", {10: "momentum: 1.0\nmomentum: 2.0"},
     ["11:1: momentum: duplicate key 'momentum' (each key once; first given at line 10)"]),
    ("octal-looking", {10: "momentum: 010"},
     ["10:11: momentum: '010' is ambiguous (YAML 1.1 reads it as octal) (a number without leading zeros, or 0o... for octal)"]),
    ("wrong-type-list", {10: "momentum: [1]"},
     ["10:11: momentum: expected a number or an expression, got a list (a number or an expression)"]),
    ("wrong-type-bool", {17: "  r: yes"},
     ["17:6: involution.r: expected an expression, got a boolean (an expression)"]),
    ("wrong-type-coordinates", {3: "coordinates: r"},
     ["3:14: coordinates: expected a list of names, got a string (a list of names)"]),
    ("wrong-enum", {13: "  direction: rizing"},
     ["13:14: guard.direction: unknown value 'rizing' (one of: rising, falling, either; did you mean 'rising'?)"]),
    ("wrong-version", {1: "hybridroute: 2"},
     ["1:14: hybridroute: unsupported value 2 (1)"]),
    ("missing-field", {10: ""},  # reported at the document's mapping
     ["1:1: momentum: missing required field 'momentum' "
      "(the value mu of the conserved momentum p_theta = dL/dtheta_dot)"]),
    ("unknown-field", {2: "nmae: base"},
     ["2:1: nmae: unknown field 'nmae' (did you mean 'name'?)"]),
    ("coordinate-twice", {3: "coordinates: [r, r, theta]"},  # the second r is at column 18
     ["3:18: coordinates[1]: coordinate 'r' is named twice (each coordinate once; first at position 1)"]),
    ("keyword-coordinate", {3: "coordinates: [lambda, theta]"},
     ["3:15: coordinates[0]: 'lambda' is a Python keyword (a coordinate name)"]),
    ("reserved-parameter", {8: "  r_w: 1.2\n  pi: 3"},
     ["9:3: parameters.pi: 'pi' is reserved (a parameter name)"]),
    ("cyclic-not-a-coordinate", {4: "cyclic: phi"},
     ["4:9: cyclic: 'phi' is not one of the coordinates (one of: r, theta)"]),
    ("reset-unknown-coordinate", {15: "  q_dot: -r_dot"},
     ["15:3: reset.q_dot: reset names unknown coordinate 'q_dot' (did you mean 'r_dot'?)"]),
    ("involution-of-cyclic", {17: "  theta: -theta"},
     ["17:3: involution.theta: 'theta' is the cyclic coordinate; F acts on the shape coordinates only (one of: r)"]),
    ("parameter-uses-coordinate", {8: "  r_w: 1.2*r"},  # 'r' at offset 4
     ["8:12: parameters.r_w: 'r' cannot appear here "
      "('r' is a coordinate or velocity: numeric fields use numbers and parameters, F uses the shape coordinates)"]),
    ("parameter-uses-later-one", {6: "  m: k/4"},
     ["6:6: parameters.m: 'k' cannot appear here ('k' is not a parameter declared before this one)"]),
    ("parameter-not-finite", {6: "  m: log(0)"},
     ["6:6: parameters.m: 'log(0)' is not finite (division by zero, or log(0)?) (a finite real number)"]),
    ("exp-overflow", {6: "  m: sin(exp(exp(9)))"},  # exp(exp(9)) ~ 1e3519 is a number larger than 700
     ["6:10: parameters.m: exp() of a number larger than 700 overflows (|argument| <= 700)"]),
    # sin(e^70000) would need 30000 digits of pi: exp(700)**100 (offset 14) is refused first
    ("power-overflow", {6: "  m: sin(" + "*".join(["exp(700)**100"] * 60) + ")"},
     ["6:20: parameters.m: power of numbers overflows double precision (a result between 1e-308 and 1e308)"]),
    # Φ(r, r_dot) = (r, -r_dot): Φ(s) - s = -2 r_dot = -1 in r_dot; blamed at the given r_dot
    ("not-in-fix", {19: "  r: 1.0\n  r_dot: 0.5"},
     [f"20:10: fixed_point.r_dot: the given point is not in Fix(Phi): Phi(s) - s is -1 in r_dot ({IN_FIX})"]),
    # F = id leaves r free: Φ(s) = s only says r_dot = 0
    ("fix-undetermined", {19: "  r_dot: 0"},
     [f"19:3: fixed_point: r not determined by Phi(s) = s; give a value ({IN_FIX})"]),
    ("too-many-coordinates", {3: "coordinates: [" + ", ".join(f"q{i}" for i in range(21)) + ", theta]"},
     ["3:14: coordinates: 22 coordinates are too many (at most 20)"]),
    # structural problems that would otherwise cascade into "undeclared name" everywhere
    ("coordinate-not-a-name", {3: "coordinates: [[r], theta]"},
     ["3:15: coordinates[0]: expected a name, got a list (a name)"]),
    ("cyclic-not-a-name", {4: "cyclic: [theta]"},
     ["4:9: cyclic: expected a name, got a list (a name)"]),
    ("parameters-not-a-mapping", {5: "parameters: [1]", 6: "", 7: "", 8: ""},
     ["5:13: parameters: expected a mapping of names to expressions, got a list (a mapping of names to expressions)"]),
    ("checks-not-a-mapping", {19: "  r: 1.0\nexpect: {checks: 5}"},  # crashed with AttributeError before
     ["20:18: expect.checks: expected a mapping of names to values, got an integer (a mapping of names to values)"]),
    ("not-a-mapping", {n: "" for n in range(2, 20)} | {1: "- 1"},
     ["1:1: <document>: the spec must be a mapping of fields, got a list (a YAML mapping)"]),
    ("invalid-yaml", {10: "momentum: [1"},
     ["11:6: <document>: invalid YAML: expected ',' or ']', but got ':' (valid YAML)"]),
    # the 32nd '[' opens level 33 (the document's mapping is level 1): column 6 + 32
    ("deep-nesting", {2: "name: " + "[" * 40 + "1" + "]" * 40},
     ["2:38: <document>: nesting is too deep (at most 32 levels)"]),
    # several problems of one spec, all reported at once, in the order of the file
    ("several", {9: "lagrangien: m/2*r_dot**2", 12: "  h: r - foo", 13: "  direction: rizing"},
     ["1:1: lagrangian: missing required field 'lagrangian' (the Lagrangian L(q, q_dot))",
      "9:1: lagrangien: unknown field 'lagrangien' (did you mean 'lagrangian'?)",
      "12:10: guard.h: undeclared name 'foo' (declare it under coordinates or parameters)",
      "13:14: guard.direction: unknown value 'rizing' (one of: rising, falling, either; did you mean 'rising'?)"]),
]

# problems found by the Routh reduction (the spec itself reads fine)
REDUCTION_CASES: list[tuple[str, dict[int, str], list[str]]] = [
    ("not-cyclic", {9: "lagrangian: m/2*(r_dot**2 + r**2*theta_dot**2) - k/2*r**2 - theta"},
     ["4:9: cyclic: 'theta' is not cyclic: dL/dtheta = -1 is not 0 "
      "(a coordinate on which the lagrangian does not depend; only theta_dot may appear)"]),
    # ½(ṙ + θ̇)²: the velocity Hessian [[1, 1], [1, 1]] is singular, but ∂²L/∂θ̇² = 1
    ("singular", {9: "lagrangian: (r_dot + theta_dot)**2/2 - k/2*r**2"},
     ["9:13: lagrangian: the Lagrangian is singular: det d2L/dq_dot2 = 0 "
      "(a regular Lagrangian, whose velocity Hessian is invertible)"]),
    # ½ṙ² + ṙθ̇: Hessian [[1, 1], [1, 0]] has det -1 (regular), but ∂²L/∂θ̇² = 0
    ("not-G-regular", {9: "lagrangian: r_dot**2/2 + r_dot*theta_dot - k/2*r**2"},
     ["9:13: lagrangian: the Lagrangian is not G-regular: d2L/dtheta_dot2 = 0 "
      "(a Lagrangian with d2L/dtheta_dot2 not 0, e.g. quadratic in theta_dot)"]),
    # L = ½ṙ² + rθ̇ + θ: not cyclic, singular (Hessian [[1, 0], [0, 0]]) and not G-regular, all at once
    ("three-reduction-problems", {9: "lagrangian: r_dot**2/2 + r*theta_dot + theta"},
     ["4:9: cyclic: 'theta' is not cyclic: dL/dtheta = 1 is not 0 "
      "(a coordinate on which the lagrangian does not depend; only theta_dot may appear)",
      "9:13: lagrangian: the Lagrangian is singular: det d2L/dq_dot2 = 0 "
      "(a regular Lagrangian, whose velocity Hessian is invertible)",
      "9:13: lagrangian: the Lagrangian is not G-regular: d2L/dtheta_dot2 = 0 "
      "(a Lagrangian with d2L/dtheta_dot2 not 0, e.g. quadratic in theta_dot)"]),
    # p_θ = -sin(θ̇) = μ = 1 has the real roots -asin(μ) and asin(μ) + π
    ("theta-dot-not-unique", {9: "lagrangian: r_dot**2/2 + cos(theta_dot) - k/2*r**2"},
     ["9:13: lagrangian: p_theta = mu has 2 real solutions for theta_dot, not exactly one "
      "(a Lagrangian whose momentum determines theta_dot uniquely)"]),
]


def run_cli(path: Path) -> tuple[int, str, str]:
    result = CliRunner().invoke(app, ["reduce", str(path)])
    return result.exit_code, result.stdout, result.stderr


@pytest.mark.parametrize(("changes", "expected"), [c[1:] for c in CASES + REDUCTION_CASES],
                         ids=[c[0] for c in CASES + REDUCTION_CASES])
def test_bad_spec_gives_exact_lines_and_exit_2(tmp_path: Path, changes: dict[int, str], expected: list[str]) -> None:
    assert_refused(tmp_path / "bad.yaml", variant(changes), expected)
    assert not (tmp_path / "MARKER").exists()


def assert_refused(path: Path, text: str, expected: list[str]) -> None:
    """The spec ``text``, written to ``path``, is refused with exit 2 and exactly the ``expected``
    lines (each ``LINE:COL: field: message (expected)``, the file's name in front), no traceback."""
    path.write_text(text)
    code, stdout, stderr = run_cli(path)
    assert code == EXIT_INPUT
    assert "Traceback" not in stderr + stdout
    assert stderr.splitlines() == [f"{path}:{line}" for line in expected]


def test_base_spec_is_valid() -> None:
    """The cases above fail because of their change, not because BASE is broken."""
    spec = parse_spec(BASE, "base.yaml")
    assert spec.fixed_point == (1, 0)


def test_library_raises_the_same_problems() -> None:
    """A notebook user gets the problems as data, not only as text."""
    with pytest.raises(SpecError) as info:
        parse_spec(variant({12: "  h: r - r_ww", 13: "  direction: rizing"}), "bad.yaml")
    fields = [(p.line, p.col, p.field) for p in info.value.problems]
    assert fields == [(12, 10, "guard.h"), (13, 14, "guard.direction")]


def test_huge_input_is_refused_before_parsing(tmp_path: Path) -> None:
    path = tmp_path / "huge.yaml"
    path.write_text(BASE + "# " + "x" * (1 << 20) + "\n")
    code, _, stderr = run_cli(path)
    assert code == EXIT_INPUT
    assert stderr.splitlines() == [f"{path}:1:1: <document>: the file is larger than 1 MiB (at most 1048576 bytes)"]


def test_missing_file_and_directory(tmp_path: Path) -> None:
    code, _, stderr = run_cli(tmp_path / "nope.yaml")
    assert code == EXIT_INPUT and "no such file" in stderr
    code, _, stderr = run_cli(tmp_path)
    assert code == EXIT_INPUT and "is a directory" in stderr


def test_control_characters_in_keys_are_escaped(tmp_path: Path) -> None:
    """A double-quoted key may hold a newline or a terminal escape: the error stays one line
    and prints the escape, not the control character."""
    path = tmp_path / "esc.yaml"
    path.write_text(BASE + '"a\\nb\\e[2J": 1\n')
    code, _, stderr = run_cli(path)
    assert code == EXIT_INPUT
    assert "\x1b" not in stderr
    assert stderr.splitlines() == [f"{path}:20:1: a\\nb\\x1b[2J: unknown field 'a\\nb\\x1b[2J' "
                                   "(one of: hybridroute, name, description, coordinates, cyclic, parameters, "
                                   "lagrangian, momentum, guard, reset, involution, fixed_point, control, simulation, "
                                   "check, expect, family)"]


def test_non_printable_yaml_is_located(tmp_path: Path) -> None:
    path = tmp_path / "bell.yaml"
    path.write_bytes(variant({2: "name: a\x07b"}).encode())
    code, _, stderr = run_cli(path)
    assert code == EXIT_INPUT
    assert stderr.splitlines() == [f"{path}:2:8: <document>: character U+0007 is not allowed in YAML (printable text)"]


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes(variant({2: "name: caf\xe9"}).encode("latin-1"))
    code, _, stderr = run_cli(path)
    assert code == EXIT_INPUT
    assert stderr.startswith(f"{path}:1:1: <document>: not UTF-8 text")


@pytest.mark.parametrize("payload", [
    {9: "lagrangian: __import__('os').system('touch MARKER')"},
    {6: '  m: !!python/object/apply:os.system ["touch MARKER"]'},
    {6: '  m: !!python/object/new:os.system ["touch MARKER"]'},
], ids=["expression", "yaml-apply", "yaml-new"])
def test_payloads_execute_nothing_in_a_real_process(tmp_path: Path, payload: dict[int, str]) -> None:
    """Through the installed console script, in a fresh process whose working directory would
    receive the marker file: exit 2, one located line, and no MARKER."""
    path = tmp_path / "evil.yaml"
    path.write_text(variant(payload))
    exe = Path(sys.executable).with_name("hybridroute")
    proc = subprocess.run([str(exe), "reduce", str(path)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120, env={**os.environ, "COLUMNS": "120"})
    assert proc.returncode == EXIT_INPUT
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.splitlines()) == 1 and proc.stderr.startswith(f"{path}:")
    assert not (tmp_path / "MARKER").exists()


def test_slow_numeric_fields_are_stopped(monkeypatch: pytest.MonkeyPatch) -> None:
    """The time bound on evaluating a numeric field, made small enough for a legal but slow-ish
    value (199 sines of numbers near 1e304 take tens of milliseconds, the bound is 1 ms)."""
    import hybridroute.spec.build as spec_module

    monkeypatch.setattr(spec_module, "EVALUATE_SECONDS", 0.001)
    slow = "+".join(f"sin(exp(700)*{k})" for k in range(1, 200))
    with pytest.raises(SpecError) as info:
        parse_spec(variant({6: f"  m: {slow}"}), "slow.yaml")
    assert [str(p) for p in info.value.problems] == [
        "slow.yaml:6:6: parameters.m: could not be evaluated within 0.001 s "
        "(a number or an expression of earlier parameters)"]


def test_refused_constructs_are_reported_even_when_the_names_are_broken() -> None:
    # With a coordinate named twice and an unknown cyclic coordinate, no expression's names can be
    # checked (each would only say "undeclared"), but a refused construct is a problem of its own
    # and belongs to the "every problem at once" report. Lines and columns counted by hand (8:18 is
    # the l of lambda, just inside the quote; 4:26 the start of __import__ after "lagrangian: x_dot**2/2 + ").
    text = (
        "hybridroute: 1\n"
        "coordinates: [x, theta, x]\n"
        "cyclic: thta\n"
        'lagrangian: x_dot**2/2 + __import__("os").system("true")\n'
        "momentum: 1\n"
        "guard: {h: x - 1}\n"
        "reset: {x_dot: -x_dot}\n"
        'involution: {x: "lambda: x"}\n'
        "fixed_point: {x: 0}\n"
    )
    with pytest.raises(SpecError) as info:
        parse_spec(text, "b.yaml")
    lines = [str(p) for p in info.value.problems]
    assert lines == [
        "b.yaml:2:25: coordinates[2]: coordinate 'x' is named twice (each coordinate once; first at position 1)",
        "b.yaml:3:9: cyclic: 'thta' is not one of the coordinates (one of: x, theta)",
        "b.yaml:4:26: lagrangian: only the allowed functions may be called (sin, cos, tan, asin, acos, atan, "
        "atan2, sinh, cosh, tanh, exp, log, sqrt, Abs, sign, Min, Max)",
        "b.yaml:8:18: involution.x: lambda expressions are not allowed (numbers, declared names, pi, E, "
        "+ - * / **, parentheses and the allowed functions)",
    ]
