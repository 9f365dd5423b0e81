"""The symbolic-stage cache: hits give the same system, corrupt entries are ignored, it can be disabled."""

from __future__ import annotations

import shutil

import pytest
from conftest import ROOT

from hybridroute import cache
from hybridroute.errors import SpecError
from hybridroute.spec import load_spec
from hybridroute.symbolic.routh import reduce_spec


@pytest.fixture
def cache_home(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.delenv("HYBRIDROUTE_NO_CACHE", raising=False)
    spec = tmp_path / "slip.yaml"
    shutil.copy(ROOT / "specs" / "slip.yaml", spec)
    return tmp_path / "cache" / "hybridroute", spec


def test_hit_returns_the_same_reduction(cache_home):
    where, spec = cache_home
    first = cache.reduce_file(spec)
    entries = list(where.glob("*.pickle"))
    assert len(entries) == 1
    second = cache.reduce_file(spec)
    fresh = reduce_spec(load_spec(spec))
    assert second.vector_field == fresh.vector_field == first.vector_field
    assert second.spec.where("guard.h") == fresh.spec.where("guard.h")
    assert second.spec.file == str(spec)


def test_edit_of_the_spec_is_a_miss(cache_home):
    where, spec = cache_home
    cache.reduce_file(spec)
    spec.write_text(spec.read_text().replace("kappa: 200.0", "kappa: 300.0"))
    system = cache.reduce_file(spec)
    assert dict(system.spec.parameters)["kappa"] == 300
    assert len(list(where.glob("*.pickle"))) == 2


def test_corrupt_entry_is_recomputed(cache_home):
    where, spec = cache_home
    cache.reduce_file(spec)
    (entry,) = where.glob("*.pickle")
    entry.write_bytes(b"not a pickle")
    system = cache.reduce_file(spec)
    assert system.spec.name == "slip"
    assert entry.read_bytes()[:1] == b"\x80"  # rewritten as a pickle


def test_disabled_by_environment(cache_home, monkeypatch):
    where, spec = cache_home
    monkeypatch.setenv("HYBRIDROUTE_NO_CACHE", "1")
    cache.reduce_file(spec)
    assert not where.exists()


def test_errors_are_not_cached(cache_home):
    where, spec = cache_home
    spec.write_text(spec.read_text().replace("cyclic: theta", "cyclic: thetaa"))
    for _ in range(2):
        with pytest.raises(SpecError):
            cache.reduce_file(spec)
    assert not where.exists() or not list(where.glob("*.pickle"))
    with pytest.raises(SpecError):
        cache.reduce_file(spec.parent / "missing.yaml")


def test_refusal_is_data_and_is_not_cached(cache_home):
    where, spec = cache_home
    text = spec.read_text()
    refused = text.replace("kappa/2*(xi - l0)**2", "kappa/2*(xi - l0)**2 + cos(theta)")  # theta not cyclic
    assert refused != text
    spec.write_text(refused)
    loaded, refusal = cache.load_reduced(spec)
    assert isinstance(refusal, SpecError) and loaded.file == str(spec)
    assert not where.exists() or not list(where.glob("*.pickle"))
    with pytest.raises(SpecError):  # what reduce_file says for the same spec
        cache.reduce_file(spec)
    with pytest.raises(SpecError):  # a spec that cannot be read is raised, not returned
        cache.load_reduced(spec.parent / "missing.yaml")


def _without_timings(obj):
    if isinstance(obj, dict):
        return {k: _without_timings(v) for k, v in obj.items() if k not in ("seconds", "from_cache")}
    if isinstance(obj, list):
        return [_without_timings(v) for v in obj]
    return obj


def _check(*args: str):
    import json

    from typer.testing import CliRunner

    from hybridroute.cli.main import app

    result = CliRunner().invoke(app, ["check", *args])
    return result.exit_code, (json.loads(result.stdout) if "--json" in args else result.stdout)


def test_check_reduces_and_certifies_through_the_cache_as_without_it(cache_home):
    from hybridroute.checks import certify_spec

    where, spec = cache_home
    runs = [_check("--json", str(spec)) for _ in range(2)]  # a miss, then a hit
    assert [code for code, _ in runs] == [0, 0]
    assert [out["from_cache"] for _, out in runs] == [False, True]
    # the reduction that simulate reads, and the certification
    assert len(list(where.glob("*.check.json"))) == 1 and len(list(where.glob("*.pickle"))) == 1
    # the reference: the certification of a fresh reduction, no cache involved
    fresh = _without_timings(certify_spec(load_spec(spec)).to_dict())
    for _, out in runs:
        assert _without_timings(out) == fresh
    code, text = _check(str(spec))
    assert code == 0 and "stored result" in text and "HYBRIDROUTE_NO_CACHE=1" in text


def test_whether_a_certification_is_stored_depends_on_its_cpu_time_not_its_wall_time(cache_home):
    import dataclasses

    where, spec = cache_home
    _check("--json", str(spec))
    raw = cache.read_spec_bytes(spec)
    cert = cache.cached_certification(spec, raw, (None, None))
    assert cert is not None
    for entry in where.glob("*.check.json"):
        entry.unlink()
    system, timeout = cache.reduce_file(spec), 10.0
    # a loaded machine: an hour of wall time, but the CPU time of a quiet run -> stored
    slow_wall = dataclasses.replace(cert, seconds=3600.0)
    assert cache.store_certification(spec, raw, (None, None), slow_wall, system, timeout, cpu_seconds=0.5)
    assert cache.cached_certification(spec, raw, (None, None)) == slow_wall
    # half of check.timeout of CPU time: a proof may have been near its bound -> not stored
    for entry in where.glob("*.check.json"):
        entry.unlink()
    assert not cache.store_certification(spec, raw, (None, None), cert, system, timeout, cpu_seconds=timeout / 2)
    assert not list(where.glob("*.check.json"))


def test_stored_certification_is_keyed_by_code_and_options(cache_home, monkeypatch):
    _, spec = cache_home
    _check("--json", str(spec))
    assert _check("--json", "--samples", "8", str(spec))[1]["from_cache"] is False  # other options
    # an edit of hybridroute's code (an editable install keeps its version) is a miss
    monkeypatch.setattr(cache, "code_digest", lambda: "edited")
    code, out = _check("--json", str(spec))
    assert code == 0 and out["from_cache"] is False


def test_other_version_is_a_miss(cache_home, monkeypatch):
    where, spec = cache_home
    cache.reduce_file(spec)
    monkeypatch.setattr(cache, "__version__", cache.__version__ + ".post1")
    cache.reduce_file(spec)
    assert len(list(where.glob("*.pickle"))) == 2


def test_certification_that_can_depend_on_speed_or_fails_is_not_stored(cache_home):
    where, spec = cache_home
    # --timeout 0: the proofs ran out of time and numbers decided, which depends on the machine
    for _ in range(2):
        code, out = _check("--json", "--timeout", "0", "--samples", "8", str(spec))
        assert code == 0 and out["from_cache"] is False
    failing = spec.parent / "nowhere.yaml"
    text = spec.read_text()
    failing.write_text(text.replace("  phi_dot: phi_dot\n", "  phi_dot: phi_dot + 1\n"))
    assert failing.read_text() != text
    for _ in range(2):
        code, out = _check("--json", str(failing))
        assert code == 1 and out["from_cache"] is False
    assert not list(where.glob("*.check.json"))


def test_corrupt_certification_is_recomputed_and_no_cache_disables_it(cache_home, monkeypatch):
    where, spec = cache_home
    _check("--json", str(spec))
    (entry,) = where.glob("*.check.json")
    entry.write_bytes(b"\x80garbage")
    code, out = _check("--json", str(spec))
    assert code == 0 and out["from_cache"] is False and out["ok"] is True
    monkeypatch.setenv("HYBRIDROUTE_NO_CACHE", "1")
    code, out = _check("--json", str(spec))
    assert code == 0 and out["from_cache"] is False
