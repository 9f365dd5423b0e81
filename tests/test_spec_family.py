"""The spec's ``family:`` section: what it reads, and its located errors (exit 2, one line each).

The spec is BASE of test_spec_errors.py (the spring pendulum: state (r, r_dot), F = id, so
Phi(r, r_dot) = (r, -r_dot) and Fix(Phi) = {r_dot = 0}: r is free, r_dot is fixed; parameters m,
k, r_w) with a family: section from line 20. Every expected line was written by hand from the text
of the case: line and column point at the list item, key or value the message is about.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from test_schema import VALIDATOR
from test_spec_errors import BASE, assert_refused

from hybridroute.family.axes import AXIS_SYNTAX, Axis, axis_problem, name_problems, projector
from hybridroute.family.grid import FamilyInputError, check_names
from hybridroute.spec import parse_spec

ALLOWED = "free components of gamma* (r), 'mu', or parameters (m, k, r_w)"


def spec_with(section: str) -> str:
    return BASE + section


CASES = [
    ("names-and-axes", """\
family:
  vary: [r=0.9:1.1:3, r_dot=0:1:2, zz=1:2:2, k=1:2]
  solve: [r, m, m]
""", [
        f"21:23: family.vary[1]: 'r_dot' is not free in Fix(Phi): Phi(s) = s fixes it once the free components are "
        f"given, see docs/math.md §3 ({ALLOWED})",
        f"21:36: family.vary[2]: 'zz' is not a name of base ({ALLOWED})",
        f"21:46: family.vary[3]: 'k=1:2': 2 field(s) after '=', not 3 ({AXIS_SYNTAX})",
        "22:11: family.solve[0]: 'r' is also varied (a name is either swept (vary) or solved for (solve))",
        "22:17: family.solve[2]: 'm' is named twice (each name once)",
    ]),
    ("counts-and-ranges", """\
family:
  vary: [r=0.9:0.9:2, mu=0:1:0, k=1:x:2, m=1:2:1.5]
  periods: 0
""", [
        f"21:10: family.vary[0]: 'r=0.9:0.9:2': START equals STOP with COUNT > 1 ({AXIS_SYNTAX})",
        f"21:23: family.vary[1]: 'mu=0:1:0': COUNT must be at least 1 ({AXIS_SYNTAX})",
        f"21:33: family.vary[2]: 'k=1:x:2': START and STOP must be numbers ({AXIS_SYNTAX})",
        f"21:42: family.vary[3]: 'm=1:2:1.5': COUNT '1.5' is not a whole number ({AXIS_SYNTAX})",
        "22:12: family.periods: 0 is too small (at least 1)",
    ]),
    ("expectations", """\
family:
  vary: [r=0.9:1.1:3, k=1:2:1]
  expect:
    members:
      - at: {r: 0.95, zz: 1}
      - at: {k: 1}
        solved: {m: 1}
    boundaries:
      - {axis: k, kind: fold, within: [1, 2]}
      - {axis: r, kind: flip, within: [2, 1]}
      - {axis: r, kind: flip, within: [2, 3]}
    stable: 4
""", [
        "24:13: family.expect.members[0].at: names no value of the axis k (a value of every axis)",
        "24:17: family.expect.members[0].at.r: 0.95 is not a value of the axis r (one of its grid values: 0.9, 1, 1.1)",
        "24:23: family.expect.members[0].at.zz: 'zz' is not an axis of the family (one of: r, k)",
        "25:13: family.expect.members[1].at: names no value of the axis r (a value of every axis)",
        "26:18: family.expect.members[1].solved.m: 'm' is not solved for (one of the family's solve names: none "
        "(the family has no solve))",
        "28:16: family.expect.boundaries[0].axis: the axis k has one value: no boundary can be located on it "
        "(an axis of two values or more)",
        "29:39: family.expect.boundaries[1].within: [2, 1] is empty ([low, high] with low < high)",
        "30:39: family.expect.boundaries[2].within: [2, 3] lies outside the axis r (a range that meets 0.9 .. 1.1)",
        "31:13: family.expect.stable: 4 stable members of a family of 3 (at most 3)",
    ]),
    ("shape", """\
family:
  solve: r
  expect:
    members: [{verdict: stable}]
    boundaries: [{axis: r, kind: fold, within: [1]}]
""", [
        "21:3: family.vary: missing required field 'vary' (the axes, each NAME=START:STOP:COUNT as for --vary "
        "(COUNT values from START to STOP; NAME a free component of gamma*, mu, or a parameter); several make a "
        "grid, the first axis slowest)",
        "21:10: family.solve: expected a list of names, got a string (a list of names)",
        "23:15: family.expect.members[0].at: missing required field 'at' (the member: a value of every axis, one of "
        "the axis's grid values)",
        "23:25: family.expect.members[0].verdict: unknown value 'stable' (one of: asymptotically-stable, "
        "neutrally-stable, unstable, not-periodic; did you mean 'unstable'?)",
        "24:48: family.expect.boundaries[0].within: 1 value(s), not 2 ([low, high])",
    ]),
    ("too-large", """\
family:
  vary: [r=0.9:1.1:1001, k=1:2:1000, m=1:2:1000001]
""", [
        # 1001 x 1000 = 1 001 000 members, and one COUNT alone above the bound of 10^6
        f"21:38: family.vary[2]: 'm=1:2:1000001': COUNT must be at most 1000000 ({AXIS_SYNTAX})",
    ]),
    ("too-large-grid", """\
family:
  vary: [r=0.9:1.1:1001, k=1:2:1000]
""", [
        "21:9: family.vary: a grid of 1001000 members is too large (at most 1000000 members: fewer or coarser axes)",
    ]),
]


@pytest.mark.parametrize(("section", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_a_bad_family_section_gives_exact_located_lines_and_exit_2(tmp_path: Path, section: str,
                                                                    expected: list[str]) -> None:
    assert_refused(tmp_path / "bad.yaml", spec_with(section), expected)


def test_a_good_section_is_read_with_its_grid_values() -> None:
    spec = parse_spec(spec_with("""\
family:
  vary: [r=0.9:1.1:3, mu=0.5:1.5:2]
  solve: [k]
  periods: 2
  tolerance: 1e-5
  expect:
    members:
      - {at: {r: 1.0, mu: 1.5}, verdict: unstable, period: {value: 3, rtol: 1e-3}, solved: {k: 4}}
    boundaries:
      - {axis: mu, kind: complex-pair, within: [0.6, 1.4]}
    stable: 2
    boundary_count: 1
"""))
    fam = spec.family
    assert fam is not None
    assert fam.vary == (Axis("r", 0.9, 1.1, 3), Axis("mu", 0.5, 1.5, 2))
    assert fam.solve == ("k",) and fam.periods == 2 and fam.tolerance == 1e-5
    assert fam.expect is not None
    (m,) = fam.expect.members
    # 1.0 names the middle grid value of r, which linspace(0.9, 1.1, 3) computes as 1.0000000000000002:
    # the member is stored at the grid's own value, so that it matches the family's member exactly
    assert m.at == {"r": Axis("r", 0.9, 1.1, 3).values[1], "mu": 1.5}
    assert m.verdict == "unstable" and m.period is not None and m.period.rtol == 1e-3
    assert m.solved["k"].value == 4
    (b,) = fam.expect.boundaries
    assert (b.axis, b.kind, b.within) == ("mu", "complex-pair", (0.6, 1.4))
    assert fam.expect.stable == 2 and fam.expect.boundary_count == 1
    assert parse_spec(BASE).family is None


def test_the_schema_accepts_a_good_section_and_refuses_a_bad_shape() -> None:
    good = yaml.safe_load(spec_with("family:\n  vary: [r=0.9:1.1:3]\n  expect: {boundaries: "
                                    "[{axis: r, kind: fold, within: [0.9, 1]}]}\n"))
    VALIDATOR.validate(good)
    for bad in ("family:\n  vary: []\n", "family:\n  vary: [r=0.9:1.1:3]\n  expect: {boundaries: "
                "[{axis: r, kind: fold, within: [1]}]}\n", "family:\n  vary: [r=0.9:1.1]\n"):
        assert list(VALIDATOR.iter_errors(yaml.safe_load(spec_with(bad)))), bad


def test_the_command_line_and_the_spec_share_the_validator() -> None:
    # the projector (I + DPhi)/2 of Phi(r, r_dot) = (r, -r_dot), written by hand: diag(1, 0)
    P = projector([[1.0, 0.0], [0.0, -1.0]])
    problems = name_problems(["r_dot", "zz", "r", "r"], ["r", "r_dot"], ["m", "k", "r_w"], P, "base")
    assert [(p.index, p.message.split(":")[0]) for p in problems] == [
        (0, "'r_dot' is not free in Fix(Phi)"), (1, "'zz' is not a name of base"), (3, "'r' is named twice")]
    assert axis_problem("r=1:2") == (None, "2 field(s) after '=', not 3")
    from hybridroute.cache import load_model

    model = load_model(Path(__file__).resolve().parent.parent / "specs" / "spring_pendulum.yaml")
    free = [n for n in model.state_names if n.endswith("_dot")]
    with pytest.raises(FamilyInputError, match=r"^--vary: '.*' is not free in Fix\(Phi\)"):
        check_names(model, free[:1], "--vary")
