"""Shared fixtures. Terminal width is fixed so rendered output is deterministic."""

from __future__ import annotations

import atexit
import functools
import os
import shutil
import tempfile
from pathlib import Path

import pytest

os.environ["COLUMNS"] = "120"

# The symbolic-stage cache of `hybridroute simulate` lives under $XDG_CACHE_HOME: point it at a
# private folder for the test session (and the CLI subprocesses it starts, which inherit it), so
# tests neither read a user's cache nor leave entries in it.
_CACHE_HOME = tempfile.mkdtemp(prefix="hybridroute-test-cache-")
os.environ["XDG_CACHE_HOME"] = _CACHE_HOME
atexit.register(shutil.rmtree, _CACHE_HOME, True)

ROOT = Path(__file__).resolve().parent.parent
SPECS = ROOT / "specs"


@pytest.fixture
def specs_dir() -> Path:
    return SPECS


def shipped_specs() -> list[Path]:
    """Every spec shipped in specs/ (tests parametrize over these)."""
    return sorted(SPECS.glob("*.yaml"))


@functools.cache
def reduced(path: str | Path):  # type: ignore[no-untyped-def]
    """``reduce_spec(load_spec(path))``, once per test process: a controlled spec's reduction takes
    seconds, and the tests that parametrize over the shipped specs only read it (a ReducedSystem is
    frozen). Tests of the reduction itself call reduce_spec directly."""
    from hybridroute.spec import load_spec
    from hybridroute.symbolic.routh import reduce_spec

    return reduce_spec(load_spec(Path(path).resolve()))

# Fuzzing profiles (tests/test_fuzz.py): "ci" (the default) runs about 2 400 examples in tens of
# seconds; "manual" runs 50 000 per test. Select with HYBRIDROUTE_FUZZ_PROFILE=manual. No deadline:
# a loaded machine must not turn a slow example into a failure; the budgets are checked in CPU time.
from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile("ci", max_examples=800, deadline=None, database=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.register_profile("manual", max_examples=50_000, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.load_profile(os.environ.get("HYBRIDROUTE_FUZZ_PROFILE", "ci"))
