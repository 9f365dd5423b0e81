"""Short reprs and notebook HTML for Spec, ReducedSystem and Certification: one line that names the
object, and a well-formed XHTML fragment (escaped text; the Routhian as MathML)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from conftest import SPECS

from hybridroute.checks.result import Certification, CheckResult
from hybridroute.spec import load_spec
from hybridroute.symbolic.mathml import MATHML_NS
from hybridroute.symbolic.routh import reduce_spec

LIMIT = 200  # a repr a notebook or a traceback shows whole, on one line


def _short_repr(obj: object, *facts: str) -> None:
    text = repr(obj)
    assert "\n" not in text and len(text) <= LIMIT, text
    for fact in facts:
        assert fact in text


def test_spec_and_system():
    spec = load_spec(SPECS / "flywheel_cart.yaml")
    system = reduce_spec(spec)
    _short_repr(spec, "flywheel_cart", "theta")
    _short_repr(system, "flywheel_cart", "x_dot")
    table = ET.fromstring(spec._repr_html_())
    assert table.find("table") is not None
    html = ET.fromstring(system._repr_html_())
    maths = list(html.iter("{" + MATHML_NS + "}math"))
    assert len(maths) >= 3  # the Routhian, theta_dot = Theta, the acceleration (and the guard)


def test_certification_counts_and_escapes():
    checks = (CheckResult("lagrangian_regular", "pass", "symbolic", "det = 1 <ok> & more"),
              CheckResult("g_regular", "fail", "numeric", "d2L = 0"))
    cert = Certification("demo", "demo.yaml", False, checks, fix_dim=1, fix_description=None, reset_rank=1, bounds={})
    _short_repr(cert, "demo", "NOT certified", "1 pass", "1 fail")
    html = ET.fromstring(cert._repr_html_())  # the detail's < and & are escaped
    rows = html.findall("table/tbody/tr")
    assert [r[0].text for r in rows] == ["lagrangian_regular", "g_regular"]
    assert rows[0][3].text == "det = 1 <ok> & more"


def test_simulation_results_and_models_have_short_reprs_and_html() -> None:
    """The lead's result types too: one line each, no dump of the trajectory or the generated source, and
    well-formed markup for notebooks (parsed as XML here)."""
    import xml.etree.ElementTree as ET

    import hybridroute as hr

    system = hr.reduce_spec(hr.load_spec("specs/slip.yaml"))
    result = hr.simulate(system, periods=1)
    model = hr.compiled_model(system)
    for text in (repr(result), repr(model)):
        assert "\n" not in text and len(text) < 200
    assert "period=" in repr(result) and "verdict=" in repr(result)
    root = ET.fromstring(result._repr_html_())
    cells = [td.text for td in root.iter("td")]
    assert f"{result.period:.12g}" in cells  # the measured period, as the terminal prints it
