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
