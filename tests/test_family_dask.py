"""The Dask engine against the local one: a real ``distributed.LocalCluster`` with two worker
processes, started here; the members must be identical (the same code on the same inputs, the
model sent as plain data)."""

from __future__ import annotations

import dataclasses

import pytest

from hybridroute.cache import load_model
from hybridroute.family.engines import DaskEngine, ScipyEngine
from hybridroute.family.grid import FamilyInputError, parse_vary
from hybridroute.family.run import run_family

distributed = pytest.importorskip("distributed", reason="the distributed extra is not installed")


@pytest.mark.slow
def test_dask_cluster_gives_the_local_members() -> None:
    model = load_model("specs/slip_touchdown.yaml")
    options = dataclasses.replace(model.options, periods=1)
    axes = [parse_vary("xi=0.86:0.9:3"), parse_vary("kappa=190:210:2")]
    local = run_family(model, axes, ["phi_dot"], engine=ScipyEngine(), options=options)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        engine = DaskEngine(cluster.scheduler_address)
        try:
            remote = run_family(model, axes, ["phi_dot"], engine=engine, options=options)
            workers = len(engine.client.scheduler_info()["workers"])
        finally:
            engine.close()
    assert workers == 2
    assert remote.engine == "dask"
    assert [m.to_dict() for m in remote.members] == [m.to_dict() for m in local.members]
    assert [m.outcome for m in remote.members] == ["periodic"] * 6


def test_an_unreachable_scheduler_is_an_input_error() -> None:
    with pytest.raises(FamilyInputError, match="cannot reach a Dask scheduler"):
        DaskEngine("tcp://127.0.0.1:1", timeout=0.5)


def test_without_distributed_the_scheduler_option_says_what_to_install(monkeypatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(FamilyInputError, match=r"pip install 'hybridroute\[distributed\]'"):
        DaskEngine("tcp://127.0.0.1:8786")
