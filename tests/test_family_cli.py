"""``hybridroute family``: the command line's errors, the JSON shape, the files, resumption after a
kill, and a member that fails mid-grid while the sweep goes on."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT
from typer.testing import CliRunner

from hybridroute.cli.main import app

SPECS = ROOT / "specs"
GAIN = ROOT / "tests" / "specs" / "gain_oscillators.yaml"


def invoke(*args: object):
    return CliRunner().invoke(app, ["family", *map(str, args)])


@pytest.mark.parametrize(("vary", "message"), [
    ("xi", "--vary 'xi': 'xi': no NAME="),
    ("xi=0.8:0.9", "2 field(s) after '=', not 3"),
    ("xi=a:0.9:3", "START and STOP must be numbers"),
    ("xi=0.8:0.9:2.5", "COUNT '2.5' is not a whole number"),
    ("xi=0.8:0.9:0", "COUNT must be at least 1"),
    ("xi=0.8:0.8:3", "START equals STOP"),
    ("phi=0:0.1:3", "'phi' is not free in Fix(Phi)"),
    ("xi_dot=0:0.1:3", "'xi_dot' is not free in Fix(Phi)"),
    ("zeta=0:1:3", "'zeta' is not a name of slip (expected free components of gamma* (xi, phi_dot), 'mu', "
                   "or parameters (m, g, kappa, l0, I))"),
])
def test_a_bad_vary_is_a_located_error(vary: str, message: str) -> None:
    r = invoke(SPECS / "slip.yaml", "--vary", vary, "--jobs", "1")
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], lines
    assert "Traceback" not in r.output


def test_the_second_of_several_vary_is_named() -> None:
    r = invoke(SPECS / "slip.yaml", "--vary", "xi=0.8:0.9:2", "--vary", "kappa=1:2", "--jobs", "1")
    assert r.exit_code == 2 and "--vary #2: 'kappa=1:2'" in r.stderr


def test_json_has_the_documented_shape() -> None:
    r = invoke(GAIN, "--vary", "q=-0.6:0.6:4", "--jobs", "1", "--json")
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert set(data) == {"spec", "axes", "members", "boundaries"}
    assert [a["name"] for a in data["axes"]] == ["q"]
    assert data["axes"][0]["values"] == pytest.approx([-0.6, -0.2, 0.2, 0.6], abs=1e-15)
    assert len(data["members"]) == 4
    for m in data["members"]:
        assert set(m) == {"point", "solved", "outcome", "t_impact", "period", "closure_error", "eigenvalues",
                          "Lambda0", "Lambda1", "verdict", "residual"}
        assert len(m["eigenvalues"]) == 3 and all(len(e) == 2 for e in m["eigenvalues"])
    # q +- sqrt(q^2 + 0.3) leaves the circle through -1 between -0.6 and -0.2 and through +1 between
    # 0.2 and 0.6 (tests/test_family_boundaries.py has the closed form)
    assert sorted(b["kind"] for b in data["boundaries"]) == ["flip", "fold"]
    for b in data["boundaries"]:
        assert set(b) == {"axis", "at", "kind", "between", "where"} and b["axis"] == "q"


def test_a_member_failing_mid_grid_is_recorded_and_the_sweep_goes_on(tmp_path: Path) -> None:
    # x1* = -1: the theorem's orbit; x1* = 0: gamma* on the guard at rest in x1, which never crosses
    # it (guard not reached by t_max); x1* = +1: the first rising crossing is at 3 pi/2, where
    # x2 = -c0 is off the locus: the orbit does not close
    r = invoke(GAIN, "--vary", "x1=-1:1:3", "--jobs", "1", "--out", tmp_path, "--json")
    assert r.exit_code == 0, r.output
    outcomes = [m["outcome"] for m in json.loads(r.stdout)["members"]]
    assert outcomes == ["periodic", "guard_not_reached", "not-periodic"]
    rows = (tmp_path / "members.csv").read_text().splitlines()
    assert len(rows) == 4 and "guard_not_reached" in rows[2] and "The guard was not reached" in rows[2]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["outcomes"] == {"periodic": 1, "guard_not_reached": 1, "not-periodic": 1}


@pytest.mark.slow
def test_zeno_member_is_an_outcome() -> None:
    # the bouncing ball: e = 1 bounces forever (periodic, period 2 sqrt(2 y0/g)); e = 0.5 accumulates
    # impacts at t1 (1 + e)/(1 - e) = 3 t1, inside the 3 periods (6 t1) simulated
    r = invoke(SPECS / "bouncing_ball.yaml", "--vary", "e=0.5:1:2", "--periods", "3", "--jobs", "1", "--json")
    members = json.loads(r.stdout)["members"]
    assert [m["outcome"] for m in members] == ["zeno", "periodic"]
    assert abs(members[1]["period"] - 2 * (2 / 9.81) ** 0.5) <= 1e-8


@pytest.mark.slow
def test_a_killed_sweep_resumes_from_its_records(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    args = ["family", str(SPECS / "slip.yaml"), "--vary", "xi=0.85:0.95:12", "--jobs", "1", "--out", str(out)]
    proc = subprocess.Popen([sys.executable, "-m", "hybridroute.cli.main", *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env=os.environ.copy())
    records = out / "members.jsonl"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            if records.exists() and len(records.read_text().splitlines()) >= 1 + 4:
                break
            if proc.poll() is not None:
                pytest.fail("the sweep ended before it could be killed")
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    killed_at = len([ln for ln in records.read_text().splitlines()[1:] if ln.strip()])
    assert 4 <= killed_at < 12
    r = CliRunner().invoke(app, args[:1] + args[1:] + ["--json"])
    assert r.exit_code == 0, r.output
    resumed = json.loads((out / "summary.json").read_text())
    assert 4 <= resumed["resumed"] < 12
    fresh = CliRunner().invoke(app, [*args[:-1], str(tmp_path / "fresh"), "--json"])
    # the union of the killed run's records and the rerun's is the fresh sweep, member for member
    assert json.loads(r.stdout)["members"] == json.loads(fresh.stdout)["members"]
    lines = records.read_text().splitlines()
    assert len({json.dumps(json.loads(ln)["index"]) for ln in lines[1:] if ln.strip()}) == 12
    # other arguments with the same --out: refused, the records are another sweep's
    other = CliRunner().invoke(app, [*args[:3], "xi=0.85:0.95:11", *args[4:]])
    assert other.exit_code == 2 and "another sweep" in other.stderr and "axes" in other.stderr


def test_the_heyoka_engine_from_the_command_line_gives_the_scipy_members(tmp_path):
    """--engine heyoka is the fast extra's engine; its members equal the reference's (the member-by-member
    tests of tests/test_heyoka_engine.py hold the tolerances: t_i to 1e-9 relative, eigenvalues to 1e-5)."""
    pytest.importorskip("heyoka", reason="the fast extra (heyoka) is not installed")
    import json as _json

    from typer.testing import CliRunner

    from hybridroute.cli.main import app

    args = ["family", str(ROOT / "specs" / "slip.yaml"), "--vary", "xi=0.88:0.92:2", "--jobs", "1", "--json"]
    ref = _json.loads(CliRunner().invoke(app, args).output)
    fast = _json.loads(CliRunner().invoke(app, [*args, "--engine", "heyoka"]).output)
    for a, b in zip(ref["members"], fast["members"], strict=True):
        assert a["outcome"] == b["outcome"] == "periodic" and a["verdict"] == b["verdict"]
        assert b["period"] == pytest.approx(a["period"], rel=1e-9)
    bad = CliRunner().invoke(app, [*args, "--engine", "heyoka", "--scheduler", "tcp://127.0.0.1:1"])
    assert bad.exit_code == 2
    # a controlled spec: its members are hybrid zero dynamics, which the heyoka engine does not
    # integrate (it would integrate the uncontrolled field): refused before anything runs
    hzd = CliRunner().invoke(app, ["family", str(ROOT / "specs" / "slip_hzd.yaml"), "--vary", "phi_dot=0.9:1.1:2",
                                   "--engine", "heyoka", "--jobs", "1"])
    assert hzd.exit_code == 2 and "hybrid zero dynamics" in hzd.stderr and "Traceback" not in hzd.output


def test_json_output_reads_back_exactly_with_a_member_per_line() -> None:
    from hybridroute.cli.cmd_family import dumps_members

    tricky = {"spec": 'a "members": [] name', "axes": [{"name": "xi", "values": [0.85, 0.9]}],
              "members": [{"point": {"xi": 0.85}, "eigenvalues": [[1.0, 0.0], [-1.0, 0.0]], "error": "x\n\"y\""},
                          {"point": {"xi": 0.9}, "eigenvalues": [], "error": ""}],
              "boundaries": [{"axis": "xi", "at": 0.87, "kind": "fold", "between": [0.85, 0.9]}]}
    text = dumps_members(tricky)
    assert json.loads(text) == tricky
    lines = text.splitlines()
    assert sum(line.startswith('    {"point"') for line in lines) == 2  # one line per member
    for empty in ({**tricky, "members": []}, {"spec": "s"}):
        assert json.loads(dumps_members(empty)) == empty
