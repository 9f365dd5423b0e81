"""The spec's declared family in a report: run it as ``hybridroute family SPEC`` runs it, and keep
what the report shows and judges (docs/ci.md, docs/family.md).

:func:`run_declared` is the family stage of :func:`hybridroute.report.worker.evaluate_spec`: the
same :func:`hybridroute.family.run.run_family` on the same compiled model, axes, solved names,
periods and τ as ``hybridroute family SPEC`` without ``--vary``, so both give the same members.
Its engine is a local pool of the worker's share of ``report --jobs`` (in-process for a share
of 1); it runs inside the spec's ``--timeout``, like every other stage.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

from hybridroute.errors import HybridRouteError

if TYPE_CHECKING:
    from hybridroute.family.run import FamilyResult
    from hybridroute.numeric.model import NumericModel
    from hybridroute.spec import FamilyDeclaration, Spec

#: keys of the family summary that depend on the machine or the run (wall time, engine, resumption):
#: the report's files must not
_RUN_KEYS = ("elapsed", "engine", "resumed")
#: the option a message of run_family names → the field of the family: section it came from
_FIELDS = {"--vary": "family.vary", "--solve": "family.solve"}


def family_object(result: FamilyResult) -> dict[str, Any]:
    """The family as the report keeps it: ``summary.json`` of ``family --out`` without the keys of
    :data:`_RUN_KEYS` (JSON types only)."""
    return {k: v for k, v in result.summary().items() if k not in _RUN_KEYS}


def located(spec: Spec, exc: HybridRouteError) -> str:
    """A run-time refusal of the declared family (e.g. a solve whose count is not the locus's
    codimension) as a located line ``FILE:LINE:COL: family.solve: what is wrong``."""
    text = str(exc)
    option, sep, rest = text.partition(": ")
    field = _FIELDS.get(option) if sep else None
    where = spec.where(field or "family")
    return f"{spec.file}:{where.line}:{where.col}: {field or 'family'}: {rest if field else text}"


def run_declared(model: NumericModel, declared: FamilyDeclaration, jobs: int = 1) -> FamilyResult:
    """Sweep the declared family of ``model`` (what ``hybridroute family SPEC`` does without ``--vary``).

    Args:
        model: the spec's compiled model.
        declared: its ``family:`` section.
        jobs: worker processes for the members (1: in this process).

    Raises:
        FamilyInputError: what the spec reader could not check (the locus's codimension at the
            first member's impact, a name that is not free at the compiled γ*).
    """
    from hybridroute.family.engines import make_engine
    from hybridroute.family.run import run_family

    engine = make_engine(jobs)
    try:
        return run_family(model, declared.vary, declared.solve, engine=engine,
                          options=replace(model.options, periods=declared.periods), tolerance=declared.tolerance)
    finally:
        engine.close()


__all__ = ["family_object", "located", "run_declared"]
