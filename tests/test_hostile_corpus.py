"""Every hostile spec in tests/hostile/ ends, through the command line, in bounded time with a
documented exit code: 0, 1 or 2 (never 3, the code of a bug), each exit-2 line located as
``FILE:LINE:COL: field: message``, no traceback and nothing else on stderr (no Python or scipy
warning), and strict JSON on stdout.

Each file says in its header what it attacks (``# hostile:``), the exit codes it may end with
(``# exit:``, from the issue's reproducers and the documented behaviour, not from a run of the
tool), which commands run it (``# run:``), and whether it is heavy (``# slow``: it exhausts a
budget on purpose). The bound is 30 s of CPU time of the command, the clock the budgets count,
so that the test means the same on a loaded 2-core machine as on a quiet one; the wall-clock
bound only catches a hang (a process that does not use CPU and does not end).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import pytest

HOSTILE = Path(__file__).resolve().parent / "hostile"
CPU_SECONDS = 30.0  #: the issue's bound for every spec
WALL_SECONDS = 180.0  #: a hang guard only: a loaded machine stretches wall time, not CPU time
DOCUMENTED_CODES = {0, 1, 2}


def _header(path: Path) -> dict[str, str]:
    out: dict[str, str] = {}
    with open(path, "rb") as fh:
        for raw in fh:
            line = raw.decode("utf-8", "replace").rstrip("\n")
            if not line.startswith("# "):
                break
            key, _, value = line[2:].partition(":")
            out[key.strip()] = value.strip()
    return out


def _cases() -> list[object]:
    cases = []
    for path in sorted(HOSTILE.glob("*.yaml")):
        head = _header(path)
        codes = {int(c) for c in head["exit"].split()}
        marks = [pytest.mark.slow] if "slow" in head else []
        for command in head["run"].split():
            # "# xfail: COMMAND...: why": a known gap in a stage this corpus does not own; not run (it would
            # only use up its wall-clock guard), listed by pytest -ra so that it is not forgotten
            xfail = head.get("xfail", "")
            extra = ([pytest.mark.xfail(reason=xfail, run=False, strict=True)]
                     if command in xfail.split(":")[0].split() else [])
            cases.append(pytest.param(path, command, codes, id=f"{path.stem}-{command}", marks=marks + extra))
    return cases


def test_the_corpus_is_large_and_every_file_declares_its_outcome() -> None:
    files = sorted(HOSTILE.glob("*.yaml"))
    assert len(files) >= 60
    for path in files:
        head = _header(path)
        assert head.get("hostile") and head.get("run"), path.name
        assert {int(c) for c in head["exit"].split()} <= DOCUMENTED_CODES, path.name


def _strict_json(text: str) -> object:
    def refuse(constant: str) -> object:
        raise ValueError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


LOCATED = re.compile(r"(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): (?P<field>[^ ]+): (?P<message>.+)\Z")


def _run_measured(cmd: list[str], env: dict[str, str]) -> tuple[subprocess.CompletedProcess[str], float]:
    """Run ``cmd`` and return it with its own CPU time (user + system, its waited children
    included), from ``os.wait4`` on its pid: not a difference of this process's RUSAGE_CHILDREN,
    which also counts any earlier test's process that subprocess happens to reap meanwhile (it
    reaps finished Popen objects left behind whenever it starts a new one). Killed after
    WALL_SECONDS of wall time (a hang)."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        child = subprocess.Popen(cmd, stdout=out, stderr=err, env=env)
        guard = threading.Timer(WALL_SECONDS, child.kill)
        guard.start()
        try:
            _, status, usage = os.wait4(child.pid, 0)
        finally:
            guard.cancel()
        child.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        proc = subprocess.CompletedProcess(cmd, child.returncode, out.read().decode(), err.read().decode())
    assert child.returncode != -9, f"killed after {WALL_SECONDS} s of wall time (a hang)"
    return proc, usage.ru_utime + usage.ru_stime


@pytest.mark.parametrize(("path", "command", "codes"), _cases())
def test_hostile_spec_ends_with_a_documented_exit_code(path: Path, command: str, codes: set[int]) -> None:
    env = dict(os.environ, HYBRIDROUTE_NO_CACHE="1", COLUMNS="120")
    env.pop("HYBRIDROUTE_DEBUG", None)
    proc, cpu = _run_measured([sys.executable, "-m", "hybridroute", command, "--json", str(path)], env)
    assert cpu <= CPU_SECONDS, f"{cpu:.1f} s of CPU time"
    assert proc.returncode in DOCUMENTED_CODES, proc.stderr[-2000:]
    assert proc.returncode in codes, (proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    assert "Warning" not in proc.stderr, proc.stderr[-2000:]  # SyntaxWarning, scipy's warnings
    if proc.returncode == 2:
        lines = proc.stderr.splitlines()
        assert 1 <= len(lines) <= 51  # at most 50 problems, then how many more
        for line in lines:
            m = LOCATED.match(line)
            assert m is not None, line
            assert m.group("file") == str(path) and int(m.group("line")) >= 1 and int(m.group("col")) >= 1, line
            assert len(line) < 1000, line[:200]  # a 3 000-digit integer is never printed
    if proc.stdout.strip():
        _strict_json(proc.stdout)
