"""Release metadata: one version everywhere (``--version``, ``__version__``, the installed metadata,
CITATION.cff, CHANGELOG.md), and the license declared where packaging tools read it.

The built wheel itself is checked by ``.ci/package-check`` (installed outside the source tree)."""

from __future__ import annotations

import importlib.metadata
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import hybridroute

ROOT = Path(__file__).resolve().parent.parent
HEAVY = {"sympy", "scipy", "numpy", "mpmath", "matplotlib"}


def test_version_option_prints_the_one_version() -> None:
    script = Path(sys.executable).with_name("hybridroute")  # the console script pip installed
    assert script.exists(), script
    for argv in ([str(script), "--version"], [sys.executable, "-m", "hybridroute", "--version"]):
        out = subprocess.run(argv, capture_output=True, text=True, timeout=60)
        assert out.returncode == 0, out.stderr
        assert out.stdout == f"hybridroute {hybridroute.__version__}\n"
        assert out.stdout.split()[1] == importlib.metadata.version("hybridroute")


def test_version_option_imports_neither_sympy_nor_scipy() -> None:
    code = (
        "import sys\n"
        "from hybridroute.cli.main import app\n"
        "try:\n    app(['--version'])\nexcept SystemExit as exc:\n    assert exc.code in (0, None), exc.code\n"
        f"print('HEAVY', sorted({{m.split('.')[0] for m in sys.modules}} & set({sorted(HEAVY)!r})))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                          env={**os.environ, "COLUMNS": "120"})
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines == [f"hybridroute {hybridroute.__version__}", "HEAVY []"]


def test_version_is_written_once() -> None:
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "version" not in pyproject["project"] and "version" in pyproject["project"]["dynamic"]
    assert pyproject["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "hybridroute.__version__"}
    # the only literal assignment of the version in the package
    assigned = [p for p in (ROOT / "hybridroute").rglob("*.py")
                if re.search(r"^__version__\s*=", p.read_text(encoding="utf-8"), re.M)]
    assert assigned == [ROOT / "hybridroute" / "__init__.py"]
    assert importlib.metadata.version("hybridroute") == hybridroute.__version__


def test_citation_names_the_software_its_version_and_the_paper() -> None:
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software" and cff["title"] == "hybridroute"
    assert cff["version"] == hybridroute.__version__
    assert cff["license"] == "BSD-3-Clause"
    (paper,) = [r for r in cff["references"] if r["type"] == "article"]
    assert paper["title"] == "Symmetries and periodic orbits in simple hybrid Routhian systems"
    assert [a["family-names"] for a in paper["authors"]] == ["Colombo", "Eyrea Irazú"]


def test_changelog_has_a_section_for_this_version() -> None:
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    versions = re.findall(r"^## \[([^\]]+)\]", text, re.M)
    assert versions[0] == "Unreleased"
    assert versions[1] == hybridroute.__version__  # the newest release is the one being built
    assert re.search(rf"^## \[{re.escape(hybridroute.__version__)}\] - \d{{4}}-\d{{2}}-\d{{2}}$", text, re.M)


def test_license_is_declared_in_the_installed_metadata() -> None:
    meta = importlib.metadata.metadata("hybridroute")
    assert meta["License-Expression"] == "BSD-3-Clause"
    assert "LICENSE" in (meta.get_all("License-File") or [])
    assert (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("BSD 3-Clause License\n")
