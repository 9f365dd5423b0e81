"""A disk cache of the symbolic stage: spec file → :class:`~hybridroute.reduction.ReducedSystem`.

The Routh reduction (time-bounded ``simplify`` calls) dominates a cold ``hybridroute simulate``;
its result depends only on the spec's bytes and on the versions of hybridroute, sympy and
Python, so it is pickled under ``$XDG_CACHE_HOME/hybridroute`` (default ``~/.cache/hybridroute``)
keyed by the sha256 of those and of the spec's path (which appears in messages).

* A corrupt, truncated or incompatible entry is ignored and rewritten; writes are atomic.
* Only successful reductions are stored: a spec with errors is read and refused every time.
* ``HYBRIDROUTE_NO_CACHE=1`` disables the cache. The entries are pickles: like any cache of
  your own tools, keep the directory private (it is created 0700).
"""

from __future__ import annotations

import copyreg
import hashlib
import os
import pickle
import sys
import tempfile
import types
from pathlib import Path

from . import __version__
from .errors import SpecError
from .reduction import ReducedSystem, reduce_spec
from .spec import Spec, parse_spec


def _mappingproxy(d: dict[object, object]) -> types.MappingProxyType[object, object]:
    return types.MappingProxyType(d)


# Spec keeps read-only views (MappingProxyType), which pickle cannot store by default.
copyreg.pickle(types.MappingProxyType, lambda m: (_mappingproxy, (dict(m),)))

MAX_SPEC_BYTES = 1 << 20


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "hybridroute"


def enabled() -> bool:
    return os.environ.get("HYBRIDROUTE_NO_CACHE", "") in ("", "0")


def _key(path: Path, raw: bytes) -> str:
    import sympy

    h = hashlib.sha256()
    for part in (__version__, sympy.__version__, sys.version, str(path)):
        h.update(part.encode() + b"\0")
    h.update(raw)
    return h.hexdigest()


def reduce_file(path: str | os.PathLike[str]) -> ReducedSystem:
    """``reduce_spec(load_spec(path))``, from the cache when the spec has not changed.

    Raises:
        SpecError: as :func:`~hybridroute.spec.load_spec` and :func:`~hybridroute.reduction.reduce_spec`.
    """
    _, system = load_reduced(path)
    if isinstance(system, SpecError):
        raise system
    return system


def load_reduced(path: str | os.PathLike[str]) -> tuple[Spec, ReducedSystem | SpecError]:
    """The spec at ``path`` and its reduction (from the cache when the spec has not changed), or
    the :class:`SpecError` with which the reduction refused the spec (θ not cyclic, L singular, ...):
    ``hybridroute check`` still certifies what it can of such a spec. Refusals are not cached.

    Raises:
        SpecError: the spec cannot be read, as :func:`~hybridroute.spec.load_spec`.
    """
    from .spec import load_spec

    p = Path(path)
    entry = _entry(p) if enabled() else None
    if entry is None:
        spec = load_spec(p)
    else:
        where, raw = entry
        cached = _load(where)
        if cached is not None:
            return cached.spec, cached
        spec = parse_spec(raw, str(p), default_name=p.stem)
    try:
        system = reduce_spec(spec)
    except SpecError as exc:
        return spec, exc
    if entry is not None:
        _store(entry[0], system)
    return spec, system


def _entry(p: Path) -> tuple[Path, bytes] | None:
    """The cache file of the spec at ``p`` and the spec's bytes; None when it cannot be read
    (the loader then says what is wrong)."""
    try:
        if p.is_dir():
            return None
        raw = p.read_bytes()[: MAX_SPEC_BYTES + 1]
    except OSError:
        return None
    return cache_dir() / f"{_key(p, raw)}.pickle", raw


def _load(entry: Path) -> ReducedSystem | None:
    try:
        with open(entry, "rb") as fh:
            system = pickle.load(fh)
    except Exception:  # noqa: BLE001 - a missing, corrupt or stale entry: recompute
        return None
    return system if isinstance(system, ReducedSystem) else None


def _store(entry: Path, system: ReducedSystem) -> None:
    try:
        entry.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=entry.parent, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                pickle.dump(system, fh, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, entry)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    except (OSError, pickle.PicklingError, TypeError, AttributeError, RecursionError):
        pass  # a cache that cannot be written is only slower
