"""The simulate command: what it hands the library, its JSON, its files and its exit codes."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from conftest import ROOT
from numpy.testing import assert_allclose
from typer.testing import CliRunner

from hybridroute.cli.main import app

SPECS = ROOT / "specs"


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    """simulate caches the symbolic stage: keep the tests' entries out of the user's cache."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))


def invoke(*args):
    return CliRunner().invoke(app, ["simulate", *map(str, args)])


def test_json_output_and_options_reach_the_library():
    r = invoke(SPECS / "slip.yaml", "--json", "--periods", "2", "--tolerance", "1e-3")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["ok"] is True and d["outcome"] is None and d["error"] is None
    assert d["periods"] == 2 and len(d["closure_errors"]) == 2
    assert d["poincare"]["tolerance"] == 1e-3 and d["poincare"]["tolerance_source"] == "user"
    assert d["state_names"] == ["xi", "phi", "xi_dot", "phi_dot"]
    assert len(d["poincare"]["eigenvalues"]) == 3 and len(d["poincare"]["monodromy"]) == 4


def test_zeno_exits_1_with_the_message():
    r = invoke(SPECS / "bouncing_ball.yaml", "--json")
    assert r.exit_code == 1
    d = json.loads(r.stdout)
    assert d["outcome"] == "zeno" and "accumulation time" in d["error"]
    r = invoke(SPECS / "bouncing_ball.yaml")
    assert r.exit_code == 1
    assert "FAILED: Zeno" in r.stdout and "Traceback" not in r.output


def test_unreadable_spec_exits_2(tmp_path):
    r = invoke(tmp_path / "missing.yaml")
    assert r.exit_code == 2
    assert "no such file" in r.output
    bad = tmp_path / "bad.yaml"
    bad.write_text((SPECS / "slip.yaml").read_text().replace("h: xi - l0", "h: xi - l0 + theta"))
    r = invoke(bad)
    assert r.exit_code == 2
    assert "guard.h" in r.output and "cyclic coordinate 'theta'" in r.output


def test_out_writes_csv_npz_json_and_plots(tmp_path):
    tmp_path = tmp_path / "out"
    r = invoke(SPECS / "spring_pendulum.yaml", "--out", tmp_path, "--plot", "--periods", "2")
    assert r.exit_code == 0, r.output
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(["spring_pendulum_trajectory.csv", "spring_pendulum_trajectory.npz",
                            "spring_pendulum_simulation.json", "spring_pendulum_timeseries.png",
                            "spring_pendulum_phase.png", "spring_pendulum_eigenvalues.png"])
    with open(tmp_path / "spring_pendulum_trajectory.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "r", "r_dot", "theta", "impact"]
    with np.load(tmp_path / "spring_pendulum_trajectory.npz") as npz:
        data = {k: npz[k] for k in npz.files}
    table = np.array(rows[1:], dtype=float)
    assert_allclose(table[:, 0], data["t"], rtol=1e-15)  # %.17g round-trips doubles exactly
    assert_allclose(table[:, 1:3], data["state"], rtol=1e-15)
    summary = json.loads((tmp_path / "spring_pendulum_simulation.json").read_text())
    # impact markers: 1 at each s-, 2 at each Delta(s-); the impact rows are on the wall r = r_w
    assert np.sum(data["impact"] == 1) == summary["impacts"] == 2
    assert_allclose(data["state"][data["impact"] == 1, 0], 1.2, rtol=1e-12)
    assert_allclose(data["t"][data["impact"] == 1], summary["impact_times"], rtol=1e-15)
    assert_allclose(data["state"][data["impact"] == 2, 1], -data["state"][data["impact"] == 1, 1], rtol=1e-15)
    assert_allclose(data["t"][-1], 2 * summary["period"], rtol=1e-15)  # the run ends after 2 periods
    for png in tmp_path.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_help_teaches():
    r = CliRunner().invoke(app, ["simulate", "--help"])
    assert r.exit_code == 0
    for words in ("Example", "Exit codes", "--periods", "--tolerance", "--out", "--plot", "--json"):
        assert words in r.stdout


def test_a_zeno_run_shows_its_outcome_and_no_period():
    """Bouncing ball from rest at y0 = 1: t_i = sqrt(2 y0/g) by free fall; 2 t_i is not a period (Zeno)."""
    t_i = (2 * 1.0 / 9.81) ** 0.5
    r = invoke(SPECS / "bouncing_ball.yaml")
    assert r.exit_code == 1
    assert f"{t_i:.12g}"[:10] in r.stdout  # t_i is shown ...
    assert f"{2 * t_i:.12g}"[:10] not in r.stdout  # ... and 2 t_i is not presented as a period
    assert "zeno" in r.stdout.lower()


def test_one_eigenvalue_is_singular():
    """flywheel_cart has n = 1 shape coordinate: DP has 2n - 1 = 1 eigenvalue."""
    r = invoke(SPECS / "flywheel_cart.yaml")
    assert r.exit_code == 0, r.output
    assert "1 eigenvalue" in r.stdout and "1 eigenvalues" not in r.stdout


def test_plot_title_of_a_zeno_run_has_no_period():
    from hybridroute.analysis.simulate import simulate
    from hybridroute.plots import _title
    from hybridroute.spec import load_spec
    from hybridroute.symbolic.routh import reduce_spec

    res = simulate(reduce_spec(load_spec(SPECS / "bouncing_ball.yaml")))
    t_i = (2 * 1.0 / 9.81) ** 0.5
    assert res.outcome is not None and f"{2 * t_i:.6g}" not in _title(res) and f"{t_i:.6g}" in _title(res)


def test_the_monodromy_names_a_trivial_multiplier_only_on_a_closed_orbit(tmp_path):
    """M = Y(T) Xi has the trivial multiplier 1 (eigenvector f-) only when s- is a fixed point of P.
    specs/slip.yaml closes (docs/math.md §5); the same SLIP with a falling guard does not (its s- is
    0.48 from P(s-), tests/test_simulate_periodicity.py), so its M has no trivial 1 to name."""
    closed = invoke(ROOT / "specs" / "slip.yaml")
    assert "the trivial multiplier 1" in closed.output
    text = (ROOT / "specs" / "slip.yaml").read_text().replace("direction: rising", "direction: falling")
    falling = tmp_path / "falling.yaml"
    falling.write_text(text.split("\nexpect:")[0] + "\n")
    opened = invoke(falling)
    assert "monodromy at s-" in opened.output and "the trivial multiplier 1" not in opened.output
