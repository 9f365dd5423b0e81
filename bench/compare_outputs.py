"""Compare the ``--json`` outputs of two versions of hybridroute on every shipped spec.

Run:  python bench/compare_outputs.py BASE_REV   (e.g. the last commit before a refactor)

BASE_REV is checked out into a temporary git worktree, the working tree's specs/ copied over
its own (so both versions read the same bytes), and each version runs from its own tree. For each spec in specs/ both versions run ``reduce
--json``, ``check --json`` and ``simulate --json`` (HYBRIDROUTE_NO_CACHE=1), and the outputs are
compared key by key:

* strings, booleans, nulls and integers must be equal;
* floats must agree to |a − b| <= ATOL + RTOL·|b|. Refactors that evaluate the same formulas in
  another order (parameters as run-time arguments instead of folded constants, say) change
  results by rounding, which a flow amplifies to ~1e-12 on quantities of order one; quantities that
  measure integration error themselves (closure errors, residuals, finite-difference
  disagreements, ~1e-10..1e-7) change by their own size, which stays below ATOL;
* numbers quoted inside strings likewise (the words must be equal);
* keys present in only one version are listed (a deliberate addition or removal shows here);
* a spec the base version refuses (one that uses a section this version adds) is listed, not compared;
* timing keys ("seconds") are ignored.

Prints every difference and a summary line; exits 1 when a value differs beyond the tolerance.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
RTOL, ATOL = 1e-7, 1e-8
IGNORED = {"seconds"}
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
COMMANDS = ("reduce", "check", "simulate")


def run(command: str, spec: Path, tree: Path) -> Any:
    """``hybridroute COMMAND specs/NAME.yaml --json`` run from ``tree`` (``python -m`` puts the
    working directory first on sys.path, so the package of that tree is the one imported)."""
    env = dict(os.environ, HYBRIDROUTE_NO_CACHE="1", COLUMNS="120", PYTHONPATH=str(tree))
    proc = subprocess.run([sys.executable, "-m", "hybridroute", command, f"specs/{spec.name}", "--json"],
                          cwd=tree, env=env, capture_output=True, text=True, check=False)
    if not proc.stdout.strip():  # the spec was refused (exit 2): e.g. a section the base does not know
        return None
    return json.loads(proc.stdout)


def compare(a: Any, b: Any, path: str, out: list[str], extra: list[str]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if key in IGNORED:
                continue
            if key not in a or key not in b:
                extra.append(f"{path}.{key}: only in the {'new' if key in a else 'base'} version")
                continue
            compare(a[key], b[key], f"{path}.{key}", out, extra)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} items, base {len(b)}")
            return
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            compare(x, y, f"{path}[{k}]", out, extra)
    elif isinstance(a, float) and isinstance(b, float | int) and not isinstance(b, bool):
        if abs(a - b) > ATOL + RTOL * abs(b):
            out.append(f"{path}: {a!r}, base {b!r}")
    elif isinstance(a, str) and isinstance(b, str):
        # prose quotes measured numbers: the words must be equal, the numbers within tolerance
        na, nb = NUMBER.findall(a), NUMBER.findall(b)
        if NUMBER.sub("#", a) != NUMBER.sub("#", b) or len(na) != len(nb) or any(
                abs(float(x) - float(y)) > ATOL + RTOL * abs(float(y)) for x, y in zip(na, nb, strict=True)):
            out.append(f"{path}: {a!r}, base {b!r}")
    elif a != b:
        out.append(f"{path}: {a!r}, base {b!r}")


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    base = sys.argv[1]
    specs = sorted((ROOT / "specs").glob("*.yaml"))
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "base"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), base], check=True,
                       capture_output=True)
        try:
            for spec in specs:
                shutil.copyfile(spec, tree / "specs" / spec.name)
            diffs = extras = skipped = 0
            for spec in specs:
                for command in COMMANDS:
                    out: list[str] = []
                    extra: list[str] = []
                    new, old = run(command, spec, ROOT), run(command, spec, tree)
                    refused = old is None or isinstance(old, dict) and old.get("spec") is None  # check's error object
                    if refused and new is not None:  # a spec using what this change adds
                        print(f"NEW     {spec.stem} {command}: the base version refuses the spec; not compared")
                        skipped += 1
                        continue
                    compare(new, old, f"{spec.stem} {command}", out, extra)
                    for line in out:
                        print("DIFFERS ", line)
                    for line in extra:
                        print("KEY     ", line)
                    diffs += len(out)
                    extras += len(extra)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False,
                           capture_output=True)
    print(f"{len(specs)} specs x {len(COMMANDS)} commands: {diffs} values differ beyond "
          f"atol {ATOL:g} + rtol {RTOL:g}, {extras} keys in one version only, {skipped} runs only this "
          "version can read")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
