"""``hybridroute report`` end to end, on a small folder: good specs, a spec with a failing check, a spec
with a missed expectation, and an unreadable spec. The CLI runs in a subprocess (real exit codes,
real worker processes); the outputs are parsed (xml.etree, json), not compared with snapshots.

What makes each spec good or bad is established here, independently of the tool:
- spring_pendulum.yaml is the shipped spec, whose expectations come from a closed form
  (see its comments and test_report_references.py);
- tilted.yaml is the SLIP with gravity tilted by 0.1 rad, -m g xi cos(phi - 1/10): then
  R(Phi(s)) - R(s) = m g xi (cos(phi - 1/10) - cos(phi + 1/10)) = 2 m g xi sin(phi) sin(1/10) != 0,
  so Phi is not a reversing symmetry (by hand), and the checks routhian_invariant and
  vector_field_reversible must fail;
- missed.yaml is the spring pendulum expecting a period of 0.7, where the closed form gives 0.63515;
- broken.yaml lacks required fields.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import xml.etree.ElementTree as ET
from importlib.metadata import version
from pathlib import Path

import pytest
from typer.testing import CliRunner

import hybridroute
from hybridroute.checks.registry import UNCONTROLLED_CHECK_IDS
from hybridroute.cli.main import app
from hybridroute.report import run_report

ROOT = Path(__file__).resolve().parent.parent
SPECS = ROOT / "specs"
#: the console script's entry point (``python -m hybridroute.cli.main`` would register the commands on a
#: second copy of the module)
HYBRIDROUTE = [sys.executable, "-c", "from hybridroute.cli.main import main; main()"]


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, CI="1", COLUMNS="200")
    return subprocess.run([*HYBRIDROUTE, *args], capture_output=True, text=True,
                          env=env, timeout=300)


def _spring(expect_period: float | None = None) -> str:
    text = (SPECS / "spring_pendulum.yaml").read_text()
    if expect_period is not None:
        text = text[: text.index("expect:")] + f"expect:\n  period: {{value: {expect_period}, rtol: 1.0e-6}}\n"
    return text


def make_folder(root: Path) -> Path:
    folder = root / "specs"
    (folder / "sub").mkdir(parents=True)
    (folder / "spring_pendulum.yaml").write_text(_spring())
    slip = (SPECS / "slip.yaml").read_text()
    slip = slip[: slip.index("# Expected results")]
    tilted = slip.replace("name: slip\n", "name: tilted\n").replace("m*g*xi*cos(phi)", "m*g*xi*cos(phi - 1/10)")
    assert tilted != slip
    (folder / "sub" / "tilted.yml").write_text(tilted)
    (folder / "missed.yaml").write_text(_spring(0.7).replace("name: spring_pendulum", "name: missed"))
    (folder / "broken.yaml").write_text("hybridroute: 1\nname: broken\ncoordinates: [x, theta]\n")
    (folder / "notes.txt").write_text("not a spec\n")
    return folder


@pytest.fixture(scope="module")
def batch(tmp_path_factory: pytest.TempPathFactory) -> dict:
    root = tmp_path_factory.mktemp("report")
    folder = make_folder(root)
    out = root / "out"
    proc = _cli("report", str(folder), "--out", str(out), "--jobs", "2")
    return {"proc": proc, "out": out, "folder": folder}


def test_exit_code_and_summary(batch):
    proc = batch["proc"]
    assert proc.returncode == 1, proc.stderr
    assert "1 of 4 specs ok" in proc.stdout
    assert proc.stdout.count("FAILED ") == 3
    # plain progress lines in CI, one per spec
    assert sum(line.startswith("[") for line in proc.stderr.splitlines()) == 4
    assert sorted(p.name for p in batch["out"].iterdir()) == ["index.html", "junit.xml", "report.md", "results.json"]


def test_results_json_rows(batch):
    doc = json.loads((batch["out"] / "results.json").read_text())
    folder = batch["folder"]
    rows = {Path(r["file"]).relative_to(folder).as_posix(): r for r in doc["specs"]}
    assert list(rows) == ["broken.yaml", "missed.yaml", "spring_pendulum.yaml", "sub/tilted.yml"]  # sorted by path
    assert {k: r["ok"] for k, r in rows.items()} == {"broken.yaml": False, "missed.yaml": False,
                                                     "spring_pendulum.yaml": True, "sub/tilted.yml": False}
    assert doc["ok"] is False and doc["total"] == 4 and doc["failed"] == 3
    broken = rows["broken.yaml"]
    assert broken["stage"] == "load" and "missing required field" in broken["error"]
    assert broken["check"] is None and broken["simulation"] is None
    good = rows["spring_pendulum.yaml"]
    assert good["error"] is None and good["check"]["ok"] is True and good["simulation"]["ok"] is True
    assert all(e["met"] for e in good["expectations"]) and len(good["expectations"]) == 11  # 9 results, 2 checks
    missed = rows["missed.yaml"]
    (period,) = missed["expectations"]
    assert period["name"] == "period" and period["met"] is False and period["expected"] == "0.7 (rtol 1e-06)"
    assert abs(float(period["got"]) - 0.6351470316551086) < 1e-8  # the closed form (spring_pendulum.yaml)
    tilted = rows["sub/tilted.yml"]
    statuses = {c["id"]: c["status"] for c in tilted["check"]["checks"]}
    assert tilted["check"]["ok"] is False
    assert statuses["routhian_invariant"] == "fail" and statuses["vector_field_reversible"] == "fail"


def test_results_json_names_the_version_that_wrote_it(batch):
    doc = json.loads((batch["out"] / "results.json").read_text())
    assert doc["hybridroute"] == hybridroute.__version__ == version("hybridroute")


def test_junit_testcases_and_failures(batch):
    root = ET.parse(batch["out"] / "junit.xml").getroot()
    suites = {Path(s.get("name")).name: s for s in root.iter("testsuite")}
    assert sorted(suites) == ["broken.yaml", "missed.yaml", "spring_pendulum.yaml", "tilted.yml"]

    def failures(suite: ET.Element) -> dict[str, str]:
        return {t.get("name"): (t.find("failure") if t.find("failure") is not None else t.find("error")).get("message")
                for t in suite.iter("testcase") if t.find("failure") is not None or t.find("error") is not None}

    good = suites["spring_pendulum.yaml"]
    names = [t.get("name") for t in good.iter("testcase")]
    assert names[:2] == ["spec", "certified"] and "simulation" in names and "expect: period" in names
    assert sum(n.startswith("check: ") for n in names) == len(UNCONTROLLED_CHECK_IDS)  # one testcase per check of `check`
    assert failures(good) == {}
    tilted = failures(suites["tilted.yml"])
    # tilted.yml has no expect: section: both fail on the defaults, which quote no expectation
    assert {"check: vector_field_reversible", "certified"} <= set(tilted)
    assert not any(tilted[k].startswith("expected") for k in ("check: vector_field_reversible", "certified"))
    assert failures(suites["missed.yaml"]) == {
        "expect: period": failures(suites["missed.yaml"])["expect: period"]}
    assert failures(suites["missed.yaml"])["expect: period"].startswith("expected 0.7 (rtol 1e-06), got 0.63514703")
    broken = suites["broken.yaml"]
    assert [t.get("name") for t in broken.iter("testcase")] == ["spec"]
    assert broken.find("testcase/error") is not None and "missing required field" in broken.find("testcase/error").get("message")
    assert int(root.get("failures")) >= 4 and int(root.get("errors")) == 1


def test_html_and_markdown_contain_every_spec(batch):
    page = (batch["out"] / "index.html").read_text()
    md = (batch["out"] / "report.md").read_text()
    for name in ("spring_pendulum", "tilted", "missed", "broken"):
        assert f">{name}<" in page
        assert f"[{name.replace('_', chr(92) + '_')}](#spec-" in md
    assert page.count('src="data:image/png;base64,') >= 3  # the plots of the good spec are embedded
    assert "expected 0.7 (rtol 1e-06), got 0.63514703" in page and "expected 0.7 (rtol 1e-06), got 0.63514703" in md


def test_usage_errors_exit_2(tmp_path):
    runner = CliRunner()
    missing = runner.invoke(app, ["report", str(tmp_path / "nope"), "--out", str(tmp_path / "o")])
    assert missing.exit_code == 2 and "no such file or directory" in missing.output
    (tmp_path / "empty").mkdir()
    empty = runner.invoke(app, ["report", str(tmp_path / "empty"), "--out", str(tmp_path / "o")])
    assert empty.exit_code == 2 and "no spec" in empty.output
    no_out = runner.invoke(app, ["report", str(SPECS / "spring_pendulum.yaml")])
    assert no_out.exit_code == 2
    assert not (tmp_path / "o").exists()  # nothing written for a command line that cannot be used


def test_all_good_exits_0_in_process(tmp_path):
    # --jobs 1 runs in this process (its main thread bounds the symbolic work)
    result = CliRunner().invoke(app, ["report", str(SPECS / "spring_pendulum.yaml"), "--out", str(tmp_path),
                                      "--jobs", "1", "--no-plots"], env={"CI": "1"})
    assert result.exit_code == 0, result.output
    doc = json.loads((tmp_path / "results.json").read_text())
    assert [r["ok"] for r in doc["specs"]] == [True]
    assert "Plots" in (tmp_path / "report.md").read_text()


def test_a_spec_out_of_time_is_a_failed_row_and_the_batch_goes_on(tmp_path):
    folder = tmp_path / "specs"
    folder.mkdir()
    (folder / "a.yaml").write_text(_spring())
    (folder / "b.yaml").write_text((SPECS / "slip.yaml").read_text())
    report = run_report([folder / "a.yaml", folder / "b.yaml"], tmp_path / "out", jobs=1, timeout=0.05, plots=False)
    assert not report.ok
    for row in report.results:  # 0.05 s is far less than the reduction alone takes
        assert row.error is not None and "did not finish within 0.05 s" in row.error
    assert json.loads((tmp_path / "out" / "results.json").read_text())["total"] == 2


@pytest.mark.slow
def test_killed_run_leaves_no_partial_results_json(tmp_path):
    folder = make_folder(tmp_path)
    for k in range(3):  # more work, so that the kill lands mid-run
        (folder / f"extra{k}.yaml").write_text(_spring())
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.json").write_text('{"stale": "from an earlier run"}')
    env = dict(os.environ, CI="1")
    proc = subprocess.Popen([*HYBRIDROUTE, "report", str(folder), "--out", str(out),
                             "--jobs", "2"], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=env,
                            start_new_session=True)
    first = threading.Event()

    def watch() -> None:
        assert proc.stderr is not None
        for line in proc.stderr:
            if line.startswith("[1/"):
                first.set()

    reader = threading.Thread(target=watch, daemon=True)
    reader.start()
    try:
        assert first.wait(120), "no spec finished"
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its workers, mid-run
    finally:
        proc.wait(30)
        reader.join(30)
        assert proc.stderr is not None
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    results = out / "results.json"
    if results.exists():  # only a complete report may be there
        doc = json.loads(results.read_text())
        assert doc["total"] == 7 and len(doc["specs"]) == 7
    assert not results.exists() or "stale" not in results.read_text()


def _descendants(pid: int) -> set[int]:
    out: set[int] = set()
    todo = [pid]
    while todo:
        p = todo.pop()
        try:
            tasks = list(Path(f"/proc/{p}/task").iterdir())
        except FileNotFoundError:
            continue
        for task in tasks:
            try:
                kids = {int(c) for c in (task / "children").read_text().split()}
            except FileNotFoundError:
                continue
            todo += sorted(kids - out)
            out |= kids
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"  # a zombie has exited; only its parent (init, here) has not reaped it yet


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux /proc to find the workers")
def test_no_process_survives_a_killed_cli(tmp_path):
    # A CI runner that cancels a job may kill only the main process: its workers (and the forkserver
    # they come from) must not live on.
    import time

    folder = tmp_path / "specs"
    folder.mkdir()
    for k in range(6):
        (folder / f"s{k}.yaml").write_text(_spring())
    proc = subprocess.Popen([*HYBRIDROUTE, "report", str(folder), "--out", str(tmp_path / "out"), "--jobs", "2"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=dict(os.environ, CI="1"),
                            start_new_session=True)
    family: set[int] = set()
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()  # the first spec is done: the pool is running
        assert line.startswith("[1/"), line
        family = _descendants(proc.pid)
        assert len(family) >= 2, "no worker processes"
        proc.kill()  # the main process only
        proc.wait(30)
        deadline = time.monotonic() + 10  # the workers look for their parent every 0.5 s
        while time.monotonic() < deadline and any(_alive(p) for p in family):
            time.sleep(0.1)
        assert not [p for p in family if _alive(p)]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(30)
        if proc.stderr is not None:
            proc.stderr.close()
        for p in family:
            if _alive(p):
                os.kill(p, signal.SIGKILL)
