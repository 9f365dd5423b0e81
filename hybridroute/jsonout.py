"""Strict JSON for every ``--json`` output and report file.

Python's ``json.dumps`` writes ``Infinity`` and ``NaN`` by default, which no strict JSON parser
(jq, JavaScript's ``JSON.parse``, Go, Rust) accepts. Here a non-finite number becomes ``null``
(in every output alike: "no finite value"), and ``allow_nan=False`` guarantees that nothing else
slips through.
"""

from __future__ import annotations

import json
import math
from typing import Any


def finite(value: Any) -> Any:
    """``value`` with every non-finite float (also inside dicts, lists and tuples) replaced by None."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    return value


def dumps(value: Any, indent: int | None = 2, ensure_ascii: bool = True) -> str:
    """Strict JSON text of ``value`` (see :func:`finite`).

    Raises:
        ValueError: never for floats; ``TypeError`` for objects JSON has no form for.
    """
    return json.dumps(finite(value), indent=indent, allow_nan=False, ensure_ascii=ensure_ascii)
