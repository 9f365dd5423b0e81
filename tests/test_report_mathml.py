"""The HTML report shows the Routhian as MathML (rendered natively by browsers), checked
structurally here; bench/html_math_chromium.py screenshots it in a real browser.

Reference by hand for specs/flywheel_cart.yaml: R = m ẋ²/2 − μ²/(2J) + μ ẋ/ρ − k (x − x0)²/2
(its header comment): two fractions at least, ẋ drawn as x with a dot accent, μ as a Greek letter.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

from conftest import SPECS

from hybridroute.report.html import render_html
from hybridroute.report.judge import judge
from hybridroute.report.markdown import render_markdown
from hybridroute.report.outcome import Report, SpecResult
from hybridroute.report.worker import routhian_latex
from hybridroute.spec import load_spec
from hybridroute.symbolic.mathml import MATHML_NS, routhian_mathml
from hybridroute.symbolic.routh import reduce_spec

M = "{" + MATHML_NS + "}"


def _page() -> tuple[str, str]:
    system = reduce_spec(load_spec(SPECS / "flywheel_cart.yaml"))
    result = SpecResult("specs/flywheel_cart.yaml", "flywheel_cart", routhian=str(system.routhian),
                        routhian_latex=routhian_latex(system), routhian_mathml=routhian_mathml(system),
                        cases=judge(expect=None, spec_error=None))
    report = Report((result,))
    return render_html(report), render_markdown(report)


def test_the_routhian_is_a_math_element_that_parses_as_xml():
    page, markdown = _page()
    found = re.findall(r"<math\b.*?</math>", page, flags=re.S)
    assert len(found) == 1
    math = ET.fromstring(found[0])  # well-formed XML (no HTML-only named entities)
    assert math.tag == M + "math" and math.get("display") == "block"
    tags = [e.tag for e in math.iter()]
    assert tags.count(M + "mfrac") >= 2  # μ²/(2J) and μẋ/ρ at least
    overs = [e for e in math.iter(M + "mover")]
    assert overs and all(o[0].text == "x" and o[1].text == "\u02d9" for o in overs)  # ẋ, and only ẋ
    assert "\u03bc" in "".join(math.itertext())  # μ
    # the LaTeX stays available: in the page under the formula, and as the Markdown's math block
    assert "\\mu" in page and "```math" in markdown
    # still self-contained: no script and no external resource
    assert "<script" not in page and not re.search(r"""(src|href)=["']https?:""", page)
