"""A disk cache of the symbolic stage (spec file → :class:`~hybridroute.symbolic.routh.ReducedSystem`)
and of ``hybridroute check``'s certifications.

The Routh reduction (time-bounded ``simplify`` calls) dominates a cold ``hybridroute simulate``;
its result depends only on the spec's bytes, on hybridroute's code and on the versions of sympy
and Python, so it is pickled under ``$XDG_CACHE_HOME/hybridroute`` (default
``~/.cache/hybridroute``) keyed by the sha256 of those and of the spec's path (which appears in
messages). The code enters as a digest of every module of the package, so an edit of the code
(an editable install keeps its version number) is a miss.

A certification is stored under the same key plus the versions of mpmath, numpy, scipy and the
``--timeout``/``--samples`` overrides, and only when it cannot depend on the machine's speed: it
certifies the spec, no proof ran out of time, the reduction finished its simplifications, and the
whole certification took under half of ``check.timeout`` of CPU time, the smallest time bound of any
of its steps (which count CPU time too, so the rule does not depend on the machine's load). Its sampled points are seeded (``check.seed``), so the same inputs give the same evidence.
``hybridroute check`` says when it shows a stored certification; ``hybridroute report`` never
uses the cache.

* A corrupt, truncated or incompatible entry is ignored and rewritten; writes are atomic.
* Only successful reductions are stored: a spec with errors is read and refused every time.
* ``HYBRIDROUTE_NO_CACHE=1`` disables the cache. Reductions are pickles: like any cache of
  your own tools, keep the directory private (it is created 0700). Certifications are JSON (the
  ``check --json`` object), so that showing a stored one needs no sympy.
"""

from __future__ import annotations

import copyreg
import functools
import hashlib
import os
import pickle
import sys
import tempfile
import types
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import __version__
from .errors import SpecError

if TYPE_CHECKING:
    from .checks.result import Certification
    from .family.heyoka_engine import Blueprint
    from .numeric.model import NumericModel
    from .spec import Spec
    from .symbolic.routh import ReducedSystem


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


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """sha256 of every module of the hybridroute package (their paths and contents)."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for module in sorted(root.rglob("*.py")):
        h.update(str(module.relative_to(root)).encode() + b"\0" + module.read_bytes() + b"\0")
    return h.hexdigest()


@functools.cache
def library_version(name: str) -> str:
    """The installed version of a library, read from its metadata (without importing it)."""
    from importlib.metadata import version

    return version(name)


def _key(path: Path, raw: bytes, *extra: str) -> str:
    h = hashlib.sha256()
    for part in (__version__, code_digest(), library_version("sympy"), sys.version, str(path), *extra):
        h.update(part.encode() + b"\0")
    h.update(raw)
    return h.hexdigest()


def read_spec_bytes(path: str | os.PathLike[str]) -> bytes | None:
    """The bytes of the spec at ``path`` as the cache keys them; None when the cache is disabled
    or the file cannot be read (the loader then says what is wrong)."""
    p = Path(path)
    if not enabled():
        return None
    try:
        if p.is_dir():
            return None
        return p.read_bytes()[: MAX_SPEC_BYTES + 1]
    except OSError:
        return None


def reduce_file(path: str | os.PathLike[str]) -> ReducedSystem:
    """``reduce_spec(load_spec(path))``, from the cache when the spec has not changed.

    Raises:
        SpecError: as :func:`~hybridroute.spec.load_spec` and :func:`~hybridroute.symbolic.routh.reduce_spec`.
    """
    _, system = load_reduced(path)
    if isinstance(system, SpecError):
        raise system
    return system


def load_reduced(path: str | os.PathLike[str],
                 raw: bytes | None = None) -> tuple[Spec, ReducedSystem | SpecError]:
    """The spec at ``path`` and its reduction (from the cache when the spec has not changed), or
    the :class:`SpecError` with which the reduction refused the spec (θ not cyclic, L singular, ...):
    ``hybridroute check`` still certifies what it can of such a spec. Refusals are not cached.
    ``raw``: the spec's bytes when the caller has read them (:func:`read_spec_bytes`), so that
    what is reduced is what the caller keys its own entries by.

    Raises:
        SpecError: the spec cannot be read, as :func:`~hybridroute.spec.load_spec`.
    """
    from .spec import load_spec, parse_spec
    from .symbolic.routh import ReducedSystem, reduce_spec

    p = Path(path)
    raw = read_spec_bytes(p) if raw is None else raw
    entry = None if raw is None or not enabled() else cache_dir() / f"{_key(p, raw)}.pickle"
    if entry is None or raw is None:
        spec = load_spec(p)
    else:
        cached = _load(entry, ReducedSystem)
        if cached is not None:
            return cached.spec, cached
        spec = parse_spec(raw, str(p), default_name=p.stem)
    try:
        system = reduce_spec(spec)
    except SpecError as exc:
        return spec, exc
    if entry is not None:
        _store(entry, system)
    return spec, system


def load_model(path: str | os.PathLike[str]) -> NumericModel:
    """The compiled :class:`~hybridroute.numeric.model.NumericModel` of the spec at ``path``.

    From the cache when the spec has not changed: the entry is plain JSON (the generated source
    and the spec's defaults), so a warm ``hybridroute simulate`` imports neither sympy nor the
    spec reader; its source is checked against the generator's allow-list before it is compiled
    (:func:`hybridroute.numeric.model.load_source`), and an entry that fails the check, or any
    corrupt entry, is a miss. On a miss: read, reduce (through :func:`load_reduced`, so the
    reduction is cached too), compile, and store.

    Raises:
        SpecError: the spec cannot be read, reduced or compiled.
    """
    import json

    from .numeric.model import FORMAT, GeneratedCodeError, NumericModel

    p = Path(path)
    raw = read_spec_bytes(p)
    entry = None if raw is None else cache_dir() / f"{_key(p, raw, 'numeric-model', str(FORMAT))}.model.json"
    if entry is not None:
        try:
            with open(entry, encoding="utf-8") as fh:
                model = NumericModel.from_data(json.load(fh))
            model.functions  # noqa: B018 - compile (and check) now, so a bad entry is a miss here
            return model
        except (OSError, ValueError, GeneratedCodeError):
            pass  # missing, corrupt or stale: recompute
    from .numeric.compile import compile_model

    _, system = load_reduced(p, raw)
    if isinstance(system, SpecError):
        raise system
    model = compile_model(system)
    if entry is not None:
        _write(entry, json.dumps(model.to_data(), allow_nan=False).encode())
    return model


def load_blueprint(path: str | os.PathLike[str]) -> Blueprint:
    """The heyoka engine's :class:`~hybridroute.family.heyoka_engine.Blueprint` of the spec at
    ``path`` (its expressions as heyoka's, which its processes JIT-compile), from the cache when
    the spec has not changed: a warm ``family --engine heyoka`` then neither reads nor reduces the
    spec (0.5–0.6 s of CPU on the SLIP). Keyed by heyoka's version too.

    Raises:
        SpecError: the spec cannot be read or reduced, as :func:`reduce_file`.
        UsageError: heyoka is not installed (exit 2).
    """
    from .family.heyoka_engine import Blueprint, blueprint, require_heyoka

    version = str(getattr(require_heyoka(), "__version__", "?"))
    p = Path(path)
    raw = read_spec_bytes(p)
    entry = None if raw is None else cache_dir() / f"{_key(p, raw, 'heyoka-blueprint', version)}.pickle"
    if entry is not None:
        cached = _load(entry, Blueprint)
        if cached is not None:
            return cached
    bp = blueprint(reduce_file(p))
    if entry is not None:
        _store(entry, bp)
    return bp


def _load(entry: Path, kind: type) -> Any:
    try:
        with open(entry, "rb") as fh:
            obj = pickle.load(fh)
    except Exception:  # noqa: BLE001 - a missing, corrupt or stale entry: recompute
        return None
    return obj if isinstance(obj, kind) else None


def _certification_entry(path: Path, raw: bytes, overrides: tuple[object, ...]) -> Path | None:
    """Its file, or None when a library's version cannot be read (nothing is then stored)."""
    from importlib.metadata import PackageNotFoundError

    try:
        libraries = [f"{name} {library_version(name)}" for name in ("mpmath", "numpy", "scipy")]
    except PackageNotFoundError:
        return None
    return cache_dir() / f"{_key(path, raw, 'certification', *libraries, repr(overrides))}.check.json"


def cached_certification(path: str | os.PathLike[str], raw: bytes | None,
                         overrides: tuple[object, ...]) -> Certification | None:
    """The stored certification of the spec whose bytes are ``raw``, checked with the option
    ``overrides`` (the command line's), or None (nothing stored, the cache disabled, ``raw`` None,
    or an entry that is not a certification). The entry is JSON: reading it imports no sympy."""
    import json

    from .checks.result import Certification

    if raw is None or not enabled():
        return None
    entry = _certification_entry(Path(path), raw, overrides)
    if entry is None:
        return None
    try:
        return Certification.from_dict(json.loads(entry.read_text(encoding="utf-8")))
    except Exception:  # noqa: BLE001 - a missing, corrupt or stale entry: recompute
        return None


def store_certification(path: str | os.PathLike[str], raw: bytes | None, overrides: tuple[object, ...],
                        cert: Certification, system: ReducedSystem | SpecError, timeout: float,
                        cpu_seconds: float) -> bool:
    """Store ``cert`` (as the JSON of :meth:`~hybridroute.checks.result.Certification.to_dict`) when
    it cannot depend on the machine's speed (see the module docstring); ``timeout`` is the
    ``check.timeout`` it ran with, ``cpu_seconds`` the CPU time it took (the clock of every time
    bound, :func:`hybridroute.timebox.cpu_seconds`; its wall time, ``cert.seconds``, grows with the
    machine's load and would make the same certification stored on a quiet machine only). Returns
    whether it was stored."""
    import json

    if raw is None or not enabled() or isinstance(system, SpecError):
        return False
    if not (cert.ok and system.complete and not any(c.timed_out for c in cert.checks)
            and cpu_seconds < timeout / 2):
        return False
    entry = _certification_entry(Path(path), raw, overrides)
    if entry is None:
        return False
    try:
        data = json.dumps(cert.to_dict(), allow_nan=False)
    except ValueError:  # a non-finite residual has no strict JSON form: not stored, only slower
        return False
    _write(entry, data.encode("utf-8"))
    return True


def _store(entry: Path, obj: object) -> None:
    try:
        data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError, RecursionError):
        return  # an object that cannot be pickled is not cached: only slower
    _write(entry, data)


def _write(entry: Path, data: bytes) -> None:
    """Write ``data`` to ``entry`` atomically (a cache that cannot be written is only slower)."""
    try:
        entry.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=entry.parent, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
            os.replace(tmp, entry)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    except OSError:
        pass
