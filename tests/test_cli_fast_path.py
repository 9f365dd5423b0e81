"""The fast entry point (hybridroute.cli.entry): which command lines it takes, and that a command
prints, exits and fails exactly as through Typer whichever way it ran (the reference is the Typer
application drawing with rich, what ``hybridroute simulate`` and ``check`` were before the fast
path)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT, SPECS, shipped_specs

from hybridroute.cli import entry, render_plain
from hybridroute.cli import main as typer_main
from hybridroute.cli.entry import Plain, plain_command

SLIP = str(SPECS / "slip.yaml")


@pytest.fixture(autouse=True)
def private_cache(tmp_path_factory, monkeypatch):
    # one cache for the module's tests (the reductions are computed once), none of the user's
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "fast-path-cache"))
    monkeypatch.setattr("gc.freeze", lambda: None)  # main() freezes the heap of a process that ends


@pytest.mark.parametrize(("argv", "parsed"), [
    (["simulate", SLIP], Plain("simulate", (Path(SLIP),), {})),
    (["simulate", "--json", SLIP, "-k", "2"], Plain("simulate", (Path(SLIP),), {"as_json": True, "periods": 2})),
    (["simulate", SLIP, "--periods=3", "--tolerance", "1e-3"],
     Plain("simulate", (Path(SLIP),), {"periods": 3, "tolerance": 1e-3})),
    (["simulate", SLIP, "--tolerance=.5"], Plain("simulate", (Path(SLIP),), {"tolerance": 0.5})),
    (["check", SLIP, SLIP, "--json", "--timeout", "600", "--samples=2000"],
     Plain("check", (Path(SLIP), Path(SLIP)), {"as_json": True, "timeout": 600.0, "samples": 2000})),
    (["check", "--timeout", "0", SLIP], Plain("check", (Path(SLIP),), {"timeout": 0.0})),
    # everything else is Typer's: help, other options, repeats, values Typer must judge, a missing
    # or unreadable spec, no spec, two specs, another command, the end of options
    (["simulate", SLIP, "--help"], None), (["simulate", "-h"], None), (["simulate"], None), ([], None),
    (["simulate", SLIP, "--out", "x"], None), (["simulate", SLIP, "--plot"], None),
    (["simulate", SLIP, "--json", "--json"], None), (["simulate", SLIP, "-k", "2", "--periods", "2"], None),
    (["simulate", SLIP, "--periods", "0"], None), (["simulate", SLIP, "--periods", "2.0"], None),
    (["simulate", SLIP, "--periods", " 2"], None), (["simulate", SLIP, "--periods"], None),
    (["simulate", SLIP, "-k2"], None), (["simulate", SLIP, "--tolerance", "-1"], None),
    (["simulate", SLIP, "--tolerance", "nan"], None), (["simulate", SLIP, "--tolerance", "1e-9999"], None),
    (["simulate", str(SPECS / "missing.yaml")], None), (["simulate", str(SPECS)], None),
    (["simulate", SLIP, SLIP], None), (["simulate", "--", SLIP], None), (["simulate", ""], None),
    (["--version"], None), (["simulate", SLIP, "--debug"], None), (["simulate", SLIP, "--json=1"], None),
    (["simulate", SLIP, "--tolerance", "1e999"], None), (["reduce", SLIP], None),
    (["check"], None), (["check", SLIP, "--timeout", "601"], None), (["check", SLIP, "--samples", "2001"], None),
    (["check", SLIP, "--samples", "0"], None), (["check", SLIP, "--periods", "2"], None),
    (["check", SLIP, str(SPECS / "missing.yaml")], None), (["check", SLIP, "--help"], None),
])
def test_which_command_lines_take_the_fast_path(argv, parsed):
    assert plain_command(argv) == parsed


def test_shell_completion_goes_to_typer(monkeypatch):
    monkeypatch.setenv("_HYBRIDROUTE_COMPLETE", "bash_source")
    assert plain_command(["simulate", SLIP]) is None


def _run(main, argv: list[str], capsys) -> tuple[int, str, str]:
    capsys.readouterr()
    old = sys.argv
    sys.argv = ["hybridroute", *argv]
    try:
        with pytest.raises(SystemExit) as stop:
            main()
    finally:
        sys.argv = old
    out, err = capsys.readouterr()
    code = stop.value.code
    return (code if isinstance(code, int) else 0 if code is None else 1), out, err


def _through_typer_and_rich(argv: list[str], capsys, monkeypatch) -> tuple[int, str, str]:
    """The reference: the Typer application, and rich drawing every block."""
    with monkeypatch.context() as m:
        m.setattr(render_plain, "plain_width", lambda stream=None, columns=None: None)
        return _run(typer_main.main, argv, capsys)


OPTIONS = [[], ["--json"], ["--periods", "1", "--tolerance", "1e-3"], ["-k", "2", "--json"]]


@pytest.mark.parametrize("spec", shipped_specs(), ids=lambda p: p.stem)
def test_fast_path_prints_and_exits_as_typer_and_rich(spec: Path, capsys, monkeypatch):
    for options in OPTIONS:
        argv = ["simulate", str(spec), *options]
        assert plain_command(argv) is not None  # this is the fast path
        fast = _run(entry.main, argv, capsys)
        assert fast == _through_typer_and_rich(argv, capsys, monkeypatch), options
        assert fast[1], options  # it printed something to compare


@pytest.mark.parametrize("argv", [
    ["check", SLIP, "--json"], ["check", SLIP], ["check", str(SPECS / "spring_pendulum.yaml"), SLIP, "--json"],
    ["check", str(SPECS / "spring_pendulum.yaml"), "--samples", "24"],
], ids=["json", "text", "two-specs", "samples"])
def test_fast_check_prints_and_exits_as_typer_and_rich(argv, capsys, monkeypatch):
    assert plain_command(argv) is not None
    _run(entry.main, argv, capsys)  # certifies and stores (a warm cache is what the fast path is for)
    reference = _through_typer_and_rich(argv, capsys, monkeypatch)
    fast = _run(entry.main, argv, capsys)
    # both show the stored certification (so even its timing is the same), and say so
    assert "stored result" in fast[1] or '"from_cache": true' in fast[1]
    assert fast == reference and fast[0] == 0


def _broken_spec(tmp_path: Path) -> Path:
    path = tmp_path / "broken.yaml"
    path.write_text((SPECS / "slip.yaml").read_text().replace("direction: rising", "direction: upward"))
    return path


@pytest.mark.parametrize("argv", [
    ["simulate", "{missing}"], ["simulate", "{dir}"], ["simulate", SLIP, "--periods", "0"],
    ["simulate", SLIP, "--periods", "two"], ["simulate", SLIP, "--tolerance", "-1"], ["simulate", SLIP, "--foo"],
    ["simulate", SLIP, "--help"], ["simulate"], ["simulate", "{broken}"], ["simulate", "{broken}", "--json"],
    ["check", "{missing}"], ["check", SLIP, "--timeout", "601"], ["check", "{broken}"], ["check", "{broken}", "--json"],
], ids=["missing", "directory", "periods-0", "periods-word", "negative-tolerance", "unknown-option", "help",
        "no-spec", "spec-error", "spec-error-json", "check-missing", "check-timeout-range", "check-spec-error",
        "check-spec-error-json"])
def test_bad_input_reads_and_exits_the_same_both_ways(argv, tmp_path, capsys, monkeypatch):
    values = {"missing": str(tmp_path / "missing.yaml"), "dir": str(tmp_path), "broken": str(_broken_spec(tmp_path))}
    spec_error = "{broken}" in argv
    argv = [a.format(**values) for a in argv]
    fast = _run(entry.main, argv, capsys)
    assert fast == _through_typer_and_rich(argv, capsys, monkeypatch)
    assert fast[0] == (0 if "--help" in argv else 2)  # the documented exit codes: help, bad input
    # a readable spec with an error: the fast path ran and reported it itself, one located line
    assert (plain_command(argv) is not None) == spec_error
    if spec_error:
        assert fast[2].startswith(f"{values['broken']}:") and "direction" in fast[2]
        # nothing on stdout, but check --json's object for an unreadable spec
        assert ('"spec": null' in fast[1]) if argv[0] == "check" and "--json" in argv else not fast[1]


@pytest.mark.slow
def test_a_warm_simulate_process_imports_neither_typer_nor_rich(tmp_path):
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path))
    env.pop("HYBRIDROUTE_NO_CACHE", None)
    env.pop("COLUMNS", None)  # the command's own choice of width for a pipe
    typer_run = subprocess.run([sys.executable, "-m", "hybridroute.cli.main", "simulate", SLIP], env=env, cwd=ROOT,
                               capture_output=True, text=True, timeout=120)  # also warms the cache
    fast = subprocess.run([sys.executable, "-X", "importtime", "-m", "hybridroute", "simulate", SLIP], env=env,
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert (fast.returncode, fast.stdout) == (typer_run.returncode, typer_run.stdout) == (0, typer_run.stdout)
    imported = {line.rsplit("|", 1)[-1].strip() for line in fast.stderr.splitlines() if line.startswith("import time")}
    assert "hybridroute.analysis.simulate" in imported  # the list is the process's imports
    assert not {m for m in imported if m.split(".")[0] in ("typer", "click", "pydantic", "rich", "sympy", "yaml")}
