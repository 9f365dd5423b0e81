"""Render the report as JUnit XML (``junit.xml``), so CI servers list failures natively.

One ``<testsuite>`` per spec (named by its path), one ``<testcase>`` per judged case: the spec
itself, its certification, each check, the simulation, the theorem's bounds and each
expectation. A missed result is a ``<failure>`` whose message reads ``expected X, got Y``; a
result that could not be computed (unreadable spec, crashed stage) is an ``<error>``; an
undecided check or a bound that does not apply is ``<skipped>``.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

from .outcome import ERROR, FAILED, SKIPPED, Report, SpecResult

# XML 1.0 cannot hold most control characters, even escaped; an error message might contain them.
_INVALID_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]")


def _text(value: str) -> str:
    return _INVALID_XML.sub("\ufffd", value)


def classname(result: SpecResult) -> str:
    """``specs/slip.yaml`` → ``specs/slip``: dots would read as package separators in CI servers."""
    stem = re.sub(r"\.ya?ml$", "", result.path)
    return re.sub(r"[^A-Za-z0-9_/\-]+", "_", stem)


def _suite(result: SpecResult) -> ET.Element:
    counts = {FAILED: 0, ERROR: 0, SKIPPED: 0}
    for c in result.cases:
        if c.status in counts:
            counts[c.status] += 1
    suite = ET.Element("testsuite", {
        "name": _text(result.path), "tests": str(len(result.cases)), "failures": str(counts[FAILED]),
        "errors": str(counts[ERROR]), "skipped": str(counts[SKIPPED]),
    })
    props = ET.SubElement(suite, "properties")
    ET.SubElement(props, "property", {"name": "spec", "value": _text(result.name)})
    for case in result.cases:
        tc = ET.SubElement(suite, "testcase", {"classname": classname(result), "name": _text(case.title),
                                               "file": _text(result.path)})
        if case.status in (FAILED, ERROR):
            tag = "failure" if case.status == FAILED else "error"
            el = ET.SubElement(tc, tag, {"message": _text(case.message), "type": case.kind})
            el.text = _text(case.detail or case.message)
        elif case.status == SKIPPED:
            ET.SubElement(tc, "skipped", {"message": _text(case.message)})
        elif case.message:  # a passing case with something to say (a check's warning)
            out = ET.SubElement(tc, "system-out")
            out.text = _text(case.message)
    return suite


def render_junit(report: Report) -> str:
    """The whole ``junit.xml``."""
    root = ET.Element("testsuites", {"name": "hybridroute report"})
    totals = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    for result in report.results:
        suite = _suite(result)
        for key in totals:
            totals[key] += int(suite.get(key, "0"))
        root.append(suite)
    for key, value in totals.items():
        root.set(key, str(value))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
