"""Compare ``hybridroute check`` on every shipped spec against a saved run of another revision.

A refactoring of the checks (the registry, the vocabularies, the stored certification) must not
change what ``check`` says. This script runs ``hybridroute check SPEC --json`` and the terminal
table for each ``specs/*.yaml`` with ``HYBRIDROUTE_NO_CACHE=1``, and either saves the outputs or
compares them with saved ones. Only wall times differ between runs of the same code: the JSON
``"seconds"`` fields are dropped, and in the table the ``(0.12 s)`` figures are blanked.

Run on the old revision (a copy of it: ``git archive REV | tar -x -C DIR``, then copy this script
into DIR/bench), then on the new one:

    python DIR/bench/compare_check_output.py --save /tmp/check-before
    python bench/compare_check_output.py --against /tmp/check-before

Exit code 0 when every output is identical, 1 otherwise (the differences are printed).
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
#: the command of the revision this script is in: ``python -c`` imports hybridroute from the working
#: directory (ROOT) first, so a copy of another revision (``git archive REV | tar -x -C DIR``) runs its own code
HYBRIDROUTE = [sys.executable, "-c", "from hybridroute.cli.main import main; main()"]
SECONDS = re.compile(r"\d+\.\d+ s\b")


def without_seconds(obj: Any) -> Any:
    """``obj`` with every ``"seconds"`` key removed, at any depth."""
    if isinstance(obj, dict):
        return {k: without_seconds(v) for k, v in obj.items() if k != "seconds"}
    if isinstance(obj, list):
        return [without_seconds(v) for v in obj]
    return obj


def run(spec: Path, *flags: str) -> tuple[int, str]:
    env = {**os.environ, "HYBRIDROUTE_NO_CACHE": "1", "COLUMNS": "160", "NO_COLOR": "1", "TERM": "dumb"}
    out = subprocess.run([*HYBRIDROUTE, "check", str(spec.relative_to(ROOT)), *flags], cwd=ROOT, env=env,
                         capture_output=True, text=True, check=False)
    return out.returncode, out.stdout + out.stderr


def outputs() -> dict[str, str]:
    """Every compared output, by a name such as ``slip.json``."""
    found: dict[str, str] = {}
    for spec in sorted((ROOT / "specs").glob("*.yaml")):
        code, text = run(spec, "--json")
        try:
            data: Any = without_seconds(json.loads(text))
        except json.JSONDecodeError:  # not JSON (a crash): compare the text, which then differs
            data = text
        found[f"{spec.stem}.json"] = json.dumps({"exit_code": code, "output": data}, indent=2, sort_keys=True)
        code, text = run(spec)
        found[f"{spec.stem}.txt"] = f"exit code {code}\n" + SECONDS.sub("#.## s", text)
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--save", type=Path, help="folder to write the outputs into")
    group.add_argument("--against", type=Path, help="folder of saved outputs to compare with")
    args = parser.parse_args()
    found = outputs()
    if args.save is not None:
        args.save.mkdir(parents=True, exist_ok=True)
        for name, text in found.items():
            (args.save / name).write_text(text)
        print(f"saved {len(found)} outputs into {args.save}")
        return 0
    saved = {p.name: p.read_text() for p in sorted(args.against.iterdir())}
    differ = 0
    for name in sorted(set(saved) | set(found)):
        old, new = saved.get(name), found.get(name)
        if old == new:
            continue
        differ += 1
        print(f"--- {name}: {'missing now' if new is None else 'new' if old is None else 'differs'}")
        if old is not None and new is not None:
            sys.stdout.writelines(difflib.unified_diff(old.splitlines(True), new.splitlines(True), "before", "after"))
    print(f"{len(found) - differ} of {len(set(saved) | set(found))} outputs identical")
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
