"""What ``hybridroute check`` does once its arguments are parsed, without Typer: the Typer command
(:mod:`.cmd_check`) and the fast entry point (:mod:`.entry`) both call :func:`run`."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hybridroute import jsonout
from hybridroute.errors import EXIT_FAILED, EXIT_INPUT, EXIT_OK, SpecError

from .failures import print_errors

if TYPE_CHECKING:
    from hybridroute.checks.result import Certification
    from hybridroute.spec import Spec
    from hybridroute.symbolic.routh import ReducedSystem


def run(specs: list[Path], as_json: bool = False, timeout: float | None = None, samples: int | None = None) -> int:
    """Certify each spec (a stored certification when there is one), print the tables or the JSON,
    and return the exit code.

    Raises:
        HybridRouteError: an option cannot be used; the caller maps it to its exit code.
    """
    from hybridroute import cache
    from hybridroute.timebox import cpu_seconds

    code = EXIT_OK
    objects: list[dict[str, Any]] = []
    overrides = (timeout, samples)
    for path in specs:
        raw = cache.read_spec_bytes(path)
        cert = cache.cached_certification(path, raw, overrides)
        from_cache = cert is not None
        if cert is None:
            try:
                spec, system = cache.load_reduced(path, raw)
            except SpecError as exc:
                print_errors(exc)
                code = EXIT_INPUT
                objects.append({"spec": None, "file": str(path), "ok": False,
                                "errors": exc.lines()})
                continue
            started = cpu_seconds()
            cert = _certify(spec, system, timeout, samples)
            cache.store_certification(path, raw, overrides, cert, system,
                                      timeout if timeout is not None else spec.check.timeout, cpu_seconds() - started)
        if not cert.ok and code == EXIT_OK:
            code = EXIT_FAILED
        if as_json:
            objects.append({**cert.to_dict(), "from_cache": from_cache})
        else:
            from .console import console
            from .render_check import print_certification

            print_certification(cert)
            if from_cache:
                console().print(f"(stored result: these checks already ran on this spec with this code and "
                                f"these options, in {cert.seconds:.2f} s; HYBRIDROUTE_NO_CACHE=1 runs them again)\n")
    if as_json:
        print(jsonout.dumps(objects[0] if len(objects) == 1 else objects))
    return code


def _certify(spec: Spec, system: ReducedSystem | SpecError, timeout: float | None,
             samples: int | None) -> Certification:
    """``certify_spec(spec, options)`` with the reduction already done (``system``, or the error
    the reduction refused the spec with)."""
    from hybridroute.checks.budget import certify_within_budget

    options = spec.check
    if timeout is not None:
        options = dataclasses.replace(options, timeout=timeout)
    if samples is not None:
        options = dataclasses.replace(options, samples=samples)
    return certify_within_budget(spec, system, options)
