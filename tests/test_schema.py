"""The JSON Schema of the format: shipped specs validate, and the schema agrees with the loader.

The schema knows the shape of a spec (types, required and unknown fields, enumerations, bounds);
the loader knows that and the meaning (declared names, Fix(Φ), safe expressions). So on a spec that
is wrong in shape both must reject it; on one that is wrong only in meaning the schema accepts it
and the loader rejects it. The table says which is which.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import yaml
from test_spec_errors import BASE, variant
from typer.testing import CliRunner

from hybridroute.cli.main import app
from hybridroute.errors import SpecError
from hybridroute.spec import parse_spec
from hybridroute.spec.format import json_schema

SPECS = Path(__file__).resolve().parent.parent / "specs"
SHAPE, MEANING = "shape", "meaning"

VALIDATOR = jsonschema.Draft202012Validator(json_schema())


def test_schema_is_a_valid_draft_2020_12_schema() -> None:
    jsonschema.Draft202012Validator.check_schema(json_schema())


@pytest.mark.parametrize("path", sorted(SPECS.glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_spec_validates(path: Path) -> None:
    VALIDATOR.validate(yaml.safe_load(path.read_text()))
    parse_spec(path.read_text(), str(path))  # and the loader reads it


def test_base_spec_validates() -> None:
    VALIDATOR.validate(yaml.safe_load(BASE))


# (id, changes to BASE, what is wrong)
TABLE: list[tuple[str, dict[int, str], str]] = [
    ("wrong-type-list", {10: "momentum: [1]"}, SHAPE),
    ("wrong-type-bool", {17: "  r: yes"}, SHAPE),
    ("wrong-type-coordinates", {3: "coordinates: r"}, SHAPE),
    ("empty-coordinates", {3: "coordinates: []"}, SHAPE),
    ("coordinate-twice", {3: "coordinates: [r, r, theta]"}, SHAPE),
    ("bad-name-pattern", {3: "coordinates: [1r, theta]"}, SHAPE),
    ("wrong-enum", {13: "  direction: rizing"}, SHAPE),
    ("wrong-version", {1: "hybridroute: 2"}, SHAPE),
    ("version-as-wrong-expression", {1: 'hybridroute: "1 + 1"'}, MEANING),  # '1' is read as the expression 1
    ("missing-field", {10: ""}, SHAPE),
    ("missing-guard-h", {12: ""}, SHAPE),
    ("unknown-field", {2: "nmae: base"}, SHAPE),
    ("unknown-nested-field", {13: "  direction: rising\n  side: left"}, SHAPE),
    ("name-not-a-string", {2: "name: 5"}, SHAPE),
    ("empty-expression", {10: 'momentum: ""'}, SHAPE),
    ("periods-zero", {19: "  r: 1.0\nsimulation: {periods: 0}"}, SHAPE),
    ("rtol-zero", {19: "  r: 1.0\nsimulation: {rtol: 0}"}, SHAPE),
    ("unknown-method", {19: "  r: 1.0\nsimulation: {method: RK23}"}, SHAPE),
    ("negative-seed", {19: "  r: 1.0\ncheck: {seed: -1}"}, SHAPE),
    ("tolerance-without-value", {19: "  r: 1.0\nexpect: {period: {rtol: 0.001}}"}, SHAPE),
    ("unknown-check-status", {19: "  r: 1.0\nexpect: {checks: {reversible: maybe}}"}, SHAPE),
    ("not-a-mapping", {n: "" for n in range(2, 20)} | {1: "- 1"}, SHAPE),
    # meaning only: the schema cannot know these
    ("undeclared-name", {12: "  h: r - r_ww"}, MEANING),
    ("import-os-system", {9: "lagrangian: __import__('os').system('touch MARKER')"}, MEANING),
    ("power-tower", {9: "lagrangian: r_dot**2 + 9**9**9"}, MEANING),
    ("keyword-coordinate", {3: "coordinates: [lambda, theta]"}, MEANING),
    ("cyclic-not-a-coordinate", {4: "cyclic: phi"}, MEANING),
    ("reset-unknown-coordinate", {15: "  q_dot: -r_dot"}, MEANING),
    ("reserved-parameter", {8: "  r_w: 1.2\n  pi: 3"}, MEANING),
    ("not-in-fix", {19: "  r: 1.0\n  r_dot: 0.5"}, MEANING),
    ("fix-undetermined", {19: "  r_dot: 0"}, MEANING),
    ("periods-expression-zero", {19: "  r: 1.0\nsimulation: {periods: '1 - 1'}"}, MEANING),
]


@pytest.mark.parametrize(("changes", "kind"), [c[1:] for c in TABLE], ids=[c[0] for c in TABLE])
def test_loader_and_schema_agree(changes: dict[int, str], kind: str) -> None:
    text = variant(changes)
    with pytest.raises(SpecError):
        parse_spec(text, "bad.yaml")
    schema_errors = list(VALIDATOR.iter_errors(yaml.safe_load(text)))
    if kind == SHAPE:
        assert schema_errors, "the schema should reject a spec of the wrong shape"
    else:
        assert not schema_errors, f"the schema cannot know this, yet it said {schema_errors[0].message}"


def test_integral_floats_agree() -> None:
    """JSON Schema's "integer" accepts 3.0, so the loader does too (and reads it as 3)."""
    text = variant({19: "  r: 1.0\nsimulation: {periods: 3.0}"})
    assert not list(VALIDATOR.iter_errors(yaml.safe_load(text)))
    assert parse_spec(text, "ok.yaml").simulation.periods == 3


def test_schema_command_prints_the_schema() -> None:
    result = CliRunner().invoke(app, ["schema"])
    assert result.exit_code == 0
    assert json.loads(result.stdout) == json_schema()
