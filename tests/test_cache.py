"""The symbolic-stage cache: hits give the same system, corrupt entries are ignored, it can be disabled."""

from __future__ import annotations

import shutil

import pytest
from conftest import ROOT

from hybridroute import cache
from hybridroute.errors import SpecError
from hybridroute.reduction import reduce_spec
from hybridroute.spec import load_spec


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
        return {k: _without_timings(v) for k, v in obj.items() if k != "seconds"}
    if isinstance(obj, list):
        return [_without_timings(v) for v in obj]
    return obj


def test_check_reduces_through_the_cache_and_certifies_as_without_it(cache_home):
    import json

    from typer.testing import CliRunner

    from hybridroute.checks import certify_spec
    from hybridroute.cli.main import app

    where, spec = cache_home
    runs = [CliRunner().invoke(app, ["check", "--json", str(spec)]) for _ in range(2)]  # a miss, then a hit
    assert [r.exit_code for r in runs] == [0, 0]
    assert len(list(where.glob("*.pickle"))) == 1  # check stored the reduction that simulate reads
    # the reference: the certification of a fresh reduction, no cache involved
    fresh = _without_timings(certify_spec(load_spec(spec)).to_dict())
    for r in runs:
        assert _without_timings(json.loads(r.stdout)) == fresh
