"""The figures of ``simulate --plot``: LaTeX names in the axis labels, legends that cover no data,
titles inside the figure, the ±τ band visible at τ = 1e-6, and for two shape coordinates a
configuration plot with the guard curve h = 0 (a circular wall x1² + x2² = R², R = 1, drawn where
|x| = R by construction of the spec)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SPECS

pytest.importorskip("matplotlib")

from hybridroute.analysis.simulate import simulate  # noqa: E402
from hybridroute.plots import cyclic_label, figures, guard_slice, tex_label  # noqa: E402
from hybridroute.spec import load_spec, parse_spec  # noqa: E402
from hybridroute.symbolic.routh import reduce_spec  # noqa: E402

DISK = """\
hybridroute: 1
name: particle_in_a_circular_wall_with_a_long_name_for_its_title
coordinates: [x1, x2, psi]
cyclic: psi
parameters: {k: 1.0, R: 1.0, J: 0.5}
lagrangian: (x1_dot**2 + x2_dot**2)/2 + J/2*psi_dot**2 - k/2*(x1**2 + x2**2)
momentum: 0.3
guard: {h: x1**2 + x2**2 - R**2, direction: rising}
reset:
  x1_dot: x1_dot - 2*(x1*x1_dot + x2*x2_dot)*x1/(x1**2 + x2**2)
  x2_dot: x2_dot - 2*(x1*x1_dot + x2*x2_dot)*x2/(x1**2 + x2**2)
involution: {x1: x1, x2: -x2}
fixed_point: {x1: 0.5, x2_dot: 1.2}
"""


@pytest.fixture(scope="module")
def disk():
    system = reduce_spec(parse_spec(DISK, "disk.yaml"))
    result = simulate(system, tolerance=1e-6)  # the band of the spectrum plot at tau = 1e-6
    figs = figures(result, guard_slice(system, result))
    yield result, figs
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(scope="module")
def ball():
    result = simulate(reduce_spec(load_spec(SPECS / "bouncing_ball.yaml")))
    figs = figures(result)
    yield result, figs
    import matplotlib.pyplot as plt

    plt.close("all")


def test_labels_are_latex_names():
    assert tex_label("xi_dot") == r"$\dot{\xi}$"
    assert tex_label("phi") == r"$\phi$"
    assert tex_label("x1_ddot") == r"$\ddot{x_{1}}$"
    assert cyclic_label("psi").endswith(r"$\psi$") and "theta" not in cyclic_label("psi")


def test_axis_labels_of_the_figures(disk):
    result, figs = disk
    labels = [ax.get_ylabel() for ax in figs["timeseries"].axes]
    assert labels == [tex_label(n) for n in result.state_names] + [cyclic_label("psi")]
    phase = figs["phase"].axes
    assert [(ax.get_xlabel(), ax.get_ylabel()) for ax in phase] == [(r"$x_{1}$", r"$\dot{x_{1}}$"),
                                                                    (r"$x_{2}$", r"$\dot{x_{2}}$")]


def _boxes(fig):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    return renderer, fig.bbox


@pytest.mark.parametrize("which", ["disk", "ball"])
def test_legends_cover_no_axes_and_titles_fit(which, request):
    _, figs = request.getfixturevalue(which)
    for kind, fig in figs.items():
        renderer, page = _boxes(fig)
        axes = [ax.get_window_extent(renderer) for ax in fig.axes]
        for ax in fig.axes:
            legend = ax.get_legend()
            if legend is not None:
                box = legend.get_window_extent(renderer)
                assert not any(box.overlaps(a) for a in axes), kind  # beside the axes, not on the data
        title = fig._suptitle
        assert title is not None
        box = title.get_window_extent(renderer)
        assert box.x0 >= page.x0 and box.x1 <= page.x1, kind  # not clipped on either side


def test_tau_band_is_visible(disk):
    result, figs = disk
    assert result.spectrum is not None and result.spectrum.tolerance == 1e-6
    fig = figs["eigenvalues"]
    renderer, _ = _boxes(fig)
    dist = fig.axes[1]
    band = [p for p in dist.patches if p.get_label().startswith("$||")]
    assert len(band) == 1
    assert band[0].get_window_extent(renderer).height >= 20  # pixels, however small tau is


def test_configuration_plot_draws_the_wall(disk, ball):
    _, figs = disk
    assert "configuration" not in ball[1]  # one shape coordinate: no configuration plot
    ax = figs["configuration"].axes[0]
    paths = [p for c in ax.collections for p in c.get_paths()]
    vertices = np.concatenate([p.vertices for p in paths])
    assert len(vertices) > 50
    # the grid has 301 points over twice the orbit's span (< 2 · 2): contour points, interpolated
    # linearly between grid points, lie on the circle to within a grid step
    np.testing.assert_allclose(np.hypot(vertices[:, 0], vertices[:, 1]), 1.0, atol=4.0 / 300)
    # and the whole circle is drawn: its points go all the way round
    angles = np.arctan2(vertices[:, 1], vertices[:, 0])
    assert np.ptp(angles) > 1.9 * np.pi
