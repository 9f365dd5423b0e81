"""Shared fixtures. Terminal width is fixed so rendered output is deterministic."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ["COLUMNS"] = "120"

ROOT = Path(__file__).resolve().parent.parent
SPECS = ROOT / "specs"


@pytest.fixture
def specs_dir() -> Path:
    return SPECS


def shipped_specs() -> list[Path]:
    """Every spec shipped in specs/ (tests parametrize over these)."""
    return sorted(SPECS.glob("*.yaml"))
