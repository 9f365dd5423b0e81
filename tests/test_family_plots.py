"""The family's plots draw the members' numbers: the 1-D figure's period line is the members'
periods, the boundaries are vertical lines at their location, stable members are shaded; the 2-D
figure's heat map holds max |lambda| per member."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import ROOT
from numpy.testing import assert_allclose

from hybridroute.cache import load_model
from hybridroute.family.grid import parse_vary
from hybridroute.family.run import run_family

GAIN = ROOT / "tests" / "specs" / "gain_oscillators.yaml"

pytest.importorskip("matplotlib")


def test_one_dimensional_plot(tmp_path) -> None:
    from hybridroute.family.plots import figures, write_plots

    r = run_family(load_model(GAIN), [parse_vary("q=-0.6:0.6:7")], boundary_rtol=1e-3)
    ((name, fig),) = figures(r)
    assert name == "family.png"
    top, bottom = fig.axes[:2]
    x, y = top.lines[0].get_data()
    assert_allclose(x, [m.point["q"] for m in r.members])
    assert_allclose(y, [m.period for m in r.members])
    vlines = sorted(float(line.get_xdata()[0]) for line in bottom.lines if line.get_linestyle() == "--")
    assert_allclose(vlines, sorted(b.at for b in r.boundaries))
    stable = sum(1 for m in r.members if m.verdict in ("asymptotically-stable", "neutrally-stable"))
    assert stable == 3 and len(bottom.patches) == stable  # q = -0.2, 0, 0.2: |q +- sqrt(q^2 + 0.3)| <= 1
    (path,) = write_plots(r, tmp_path)
    assert path.stat().st_size > 0


def test_two_dimensional_map(tmp_path) -> None:
    from hybridroute.family.plots import figures

    r = run_family(load_model(GAIN), [parse_vary("a=0.25:0.45:2"), parse_vary("q=0.1:0.5:3")], boundary_rtol=1e-3)
    ((name, fig),) = figures(r)
    assert name == "stability_map.png"
    mesh = fig.axes[0].collections[0]
    expected = [max(math.hypot(*e) for e in m.eigenvalues) for m in r.members]
    assert_allclose(np.asarray(mesh.get_array()).ravel(), expected)
