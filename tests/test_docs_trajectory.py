"""docs/simulate.md documents ``SimulationResult.trajectory``: the table lists exactly the fields
of :class:`hybridroute.simulate.Trajectory`, and the example runs."""

from __future__ import annotations

import dataclasses
import re

from conftest import ROOT

from hybridroute.flow.hybrid import Trajectory

DOC = (ROOT / "docs" / "simulate.md").read_text(encoding="utf-8")
SECTION = DOC[DOC.index("## In Python: the result and its `trajectory`"):DOC.index("## Cache")]


def test_the_table_lists_every_field():
    listed = re.findall(r"^\| `(\w+)` \|", SECTION, flags=re.M)
    assert sorted(listed) == sorted(f.name for f in dataclasses.fields(Trajectory))


def test_the_example_runs(monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    code = re.search(r"```python\n(.*?)```", SECTION, flags=re.S).group(1)
    exec(compile(code, "docs/simulate.md", "exec"), {})  # our own documentation's example
    lines = capsys.readouterr().out.splitlines()
    # specs/slip.yaml runs 3 periods, to 6 t_i: impacts at t_i, 3 t_i and 5 t_i, so 4 flow segments
    assert len(lines) == 4
