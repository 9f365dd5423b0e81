"""The command's entry points: the console script's module run directly, and ``python -m hybridroute``."""

from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import SPECS


@pytest.mark.parametrize("module", ["hybridroute", "hybridroute.cli.main"])
def test_module_entry_points_know_every_command(module: str) -> None:
    # Commands register on the imported hybridroute.cli.main; running that file as __main__ once
    # produced an app with no commands ("Could not get a command").
    out = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    for command in ("reduce", "check", "simulate", "report", "schema"):
        assert command in out.stdout


def test_module_entry_point_runs_a_command() -> None:
    out = subprocess.run([sys.executable, "-m", "hybridroute", "reduce", str(SPECS / "slip.yaml"), "--json"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert '"routhian"' in out.stdout
