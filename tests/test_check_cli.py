"""``hybridroute check`` on the command line: what it hands the library, its JSON and exit codes."""

from __future__ import annotations

import json
from pathlib import Path

from conftest import SPECS
from typer.testing import CliRunner

from hybridroute.checks.registry import UNCONTROLLED_CHECK_IDS
from hybridroute.cli.main import app
from hybridroute.errors import EXIT_FAILED, EXIT_INPUT, EXIT_OK

NOWHERE = (SPECS / "slip.yaml").read_text().replace("  phi_dot: phi_dot\n", "  phi_dot: phi_dot + 1\n")
NOT_CYCLIC = (SPECS / "spring_pendulum.yaml").read_text().replace("- k/2*r**2", "- k/2*r**2 + cos(theta)")


def invoke(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(app, ["check", *args])
    return result.exit_code, result.stdout, result.stderr


def test_shipped_specs_are_certified() -> None:
    code, out, err = invoke(str(SPECS / "slip.yaml"), str(SPECS / "spring_pendulum.yaml"))
    assert code == EXIT_OK, err
    assert out.count("certified") == 2 and "NOT certified" not in out
    for cid in UNCONTROLLED_CHECK_IDS:
        assert cid in out


def test_json_of_one_spec_is_an_object_and_of_several_a_list() -> None:
    code, out, _ = invoke("--json", str(SPECS / "slip.yaml"))
    assert code == EXIT_OK
    one = json.loads(out)
    assert one["spec"] == "slip" and one["ok"] is True
    assert [c["id"] for c in one["checks"]] == list(UNCONTROLLED_CHECK_IDS)
    assert (one["fix_dim"], one["reset_rank"]) == (2, 3)
    assert one["bounds"]["Lambda1_min"] == 2
    code, out, _ = invoke("--json", str(SPECS / "slip.yaml"), str(SPECS / "spring_pendulum.yaml"))
    assert [d["spec"] for d in json.loads(out)] == ["slip", "spring_pendulum"]


def test_failing_check_exits_1_with_a_counterexample(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.yaml"
    path.write_text(NOWHERE)
    code, out, _ = invoke("--json", str(path))
    assert code == EXIT_FAILED
    check = next(c for c in json.loads(out)["checks"] if c["id"] == "reset_matches_Phi")
    assert check["status"] == "fail"
    assert check["counterexample"]["residual"] == 1.0  # Δ − Φ = (0, 0, 0, 1) exactly


def test_refused_reduction_still_gives_a_table_and_exit_1(tmp_path: Path) -> None:
    path = tmp_path / "not_cyclic.yaml"
    path.write_text(NOT_CYCLIC)
    code, out, err = invoke(str(path))
    assert code == EXIT_FAILED
    assert "cyclic_coordinate" in out and "NOT certified" in out
    assert "Traceback" not in out + err


def test_unreadable_spec_exits_2_and_the_others_are_still_checked(tmp_path: Path) -> None:
    missing = tmp_path / "missing.yaml"
    code, out, err = invoke("--json", str(missing), str(SPECS / "slip.yaml"))
    assert code == EXIT_INPUT
    assert err.strip() == f"{missing}:0:0: <document>: no such file (a readable spec file)"
    first, second = json.loads(out)
    assert first["ok"] is False and first["errors"]
    assert second["spec"] == "slip" and second["ok"] is True


def test_timeout_option_reaches_the_library() -> None:
    code, out, _ = invoke("--json", "--timeout", "0", "--samples", "8", str(SPECS / "slip.yaml"))
    assert code == EXIT_OK
    checks = {c["id"]: c for c in json.loads(out)["checks"]}
    # no time for any symbolic proof: identities are decided on 8 sampled points
    assert checks["vector_field_reversible"]["method"] == "numeric"
    assert checks["vector_field_reversible"]["evidence"]["points"] == 8
    assert checks["vector_field_reversible"]["evidence"]["timed_out"] is True


def test_help_teaches() -> None:
    result = CliRunner().invoke(app, ["check", "--help"])
    assert result.exit_code == 0
    text = " ".join(result.stdout.split())
    assert "Exit codes: 0" in text and "hybridroute check specs/slip.yaml" in text


def test_table_shows_the_counterexample(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.yaml"
    path.write_text(NOWHERE)
    code, out, _ = invoke(str(path))
    assert code == EXIT_FAILED
    assert "counterexample [phi_dot]" in out and "residual 1" in out
    assert "NOT certified: reset_matches_Phi" in out
