"""Render the report as JSON (``results.json``), one object per spec.

Each object carries the ``check --json`` and ``simulate --json`` objects unchanged (``check``,
``simulation``; null when that stage did not finish), the declared family (``family``: the
``summary.json`` of ``family --out`` without its wall time and engine; null when the spec declares
none or it did not finish), the expectations with expected and got, and
every judged case. Non-finite numbers become null, so that any JSON parser reads the file.
"""

from __future__ import annotations

from typing import Any

from hybridroute import __version__, jsonout

from .outcome import Report, SpecResult


def spec_object(result: SpecResult) -> dict[str, Any]:
    """The JSON object of one spec."""
    return {
        "spec": result.name,
        "file": result.path,
        "ok": result.ok,
        "error": result.error,
        "stage": result.stage,
        "description": result.description,
        "routhian": result.routhian,
        "routhian_latex": result.routhian_latex,
        "check": result.check,
        "simulation": result.simulation,
        "family": result.family,
        "expectations": [dict(c.to_dict(), met=not c.bad) for c in result.cases_of("expect")],
        "cases": [c.to_dict() for c in result.cases],
    }


def render_results(report: Report) -> str:
    """The whole ``results.json``: a summary and the list ``specs``, sorted by file."""
    doc = {
        "hybridroute": __version__,
        "ok": report.ok,
        "total": len(report.results),
        "failed": len(report.failed),
        "specs": [spec_object(r) for r in report.results],
    }
    return jsonout.dumps(doc, ensure_ascii=False) + "\n"
