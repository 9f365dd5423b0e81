"""docs/spec-format.md documents every field of hybridroute/specformat.py, and its limits are the code's."""

from __future__ import annotations

import re
from pathlib import Path

from hybridroute import errors
from hybridroute.spec import expr, yamlio
from hybridroute.spec.format import field_paths, fields_markdown

DOC = (Path(__file__).resolve().parent.parent / "docs" / "spec-format.md").read_text()


def test_generated_field_table_is_current() -> None:
    block = re.search(r"<!-- fields:start -->\n(.*?)\n<!-- fields:end -->", DOC, re.S)
    assert block is not None
    assert block.group(1) == fields_markdown(), (
        "docs/spec-format.md is out of date: paste the output of "
        "python -c \"from hybridroute.spec.format import fields_markdown; print(fields_markdown())\"")


def test_every_field_is_mentioned() -> None:
    missing = [path for path, _ in field_paths() if f"`{path}`" not in DOC]
    assert not missing


def test_limits_and_exit_codes_match_the_code() -> None:
    for number, what in [
        (expr.MAX_LENGTH, "characters"), (expr.MAX_NODES, "nodes"), (expr.MAX_DEPTH, "levels of nesting"),
        (expr.MAX_LITERAL_DIGITS, "significant digits"), (expr.MAX_EXPONENT, "|n| ≤"),
        (expr.MAX_POWER_DIGITS, "digits"), (expr.MAX_EXP_ARGUMENT, "in size"),
        (yamlio.MAX_DEPTH, "levels"), (yamlio.MAX_BYTES, "bytes"),
    ]:
        assert re.search(rf"{number}\D", DOC), (number, what)
    for code in (errors.EXIT_OK, errors.EXIT_FAILED, errors.EXIT_INPUT, errors.EXIT_INTERNAL):
        assert f"\n| {code} |" in DOC
    for name in expr.FUNCTIONS:
        assert f"{name}" in DOC


def test_reduce_doc_lists_every_json_key() -> None:
    import json

    from typer.testing import CliRunner

    from hybridroute.cli.main import app

    doc = (Path(__file__).resolve().parent.parent / "docs" / "reduce.md").read_text()
    result = CliRunner().invoke(app, ["reduce", "--json", str(Path(__file__).resolve().parent.parent / "specs" / "slip.yaml")])
    assert result.exit_code == 0
    missing = [key for key in json.loads(result.stdout) if f"`{key}`" not in doc]
    assert not missing
