"""How chunks of a family are shared between a real process pool and this process
(:func:`hybridroute.family.engines.share`): every member exactly once, in its place, reported
once; a pool that cannot start is an error in the caller, not a hang or a silent gap."""

from __future__ import annotations

import os
from concurrent.futures import Future, ProcessPoolExecutor

import pytest

from hybridroute.family.engines import share
from hybridroute.family.member import MemberResult
from hybridroute.processes import context, prestart

PRELOAD = ("hybridroute.family.engines",)


def _chunk(r: range) -> list[MemberResult]:
    """A stand-in member per index: its index and the process that made it."""
    return [MemberResult(point={"i": float(i), "pid": float(os.getpid())}) for i in r]


def test_every_member_once_in_its_place_and_reported_once() -> None:
    ranges = [range(i, min(100, i + 7)) for i in range(0, 100, 7)]
    out: list[MemberResult | None] = [None] * 100
    reported: list[int] = []
    local_chunks: list[range] = []

    def local(r: range) -> list[MemberResult]:
        local_chunks.append(r)
        return _chunk(r)

    with ProcessPoolExecutor(max_workers=1, mp_context=context(PRELOAD)) as pool:
        share(pool, ranges, lambda r: pool.submit(_chunk, r), out, lambda i, m: reported.append(i), local)
    assert [m.point["i"] if m is not None else None for m in out] == [float(i) for i in range(100)]
    assert sorted(reported) == list(range(100))
    # this process worked while the worker started (a worker needs tens of milliseconds at least), and
    # the chunks it took are exactly the ones whose members carry its pid
    assert local_chunks
    mine = {i for r in local_chunks for i in r}
    assert all((m.point["pid"] == os.getpid()) == (i in mine) for i, m in enumerate(out) if m is not None)


def test_a_pool_that_cannot_take_work_is_an_error_in_the_caller() -> None:
    ranges = [range(0, 3), range(3, 6), range(6, 9)]
    out: list[MemberResult | None] = [None] * 9

    def refuse(r: range) -> Future[list[MemberResult]]:
        raise RuntimeError("the pool is broken")

    with ProcessPoolExecutor(max_workers=1, mp_context=context(PRELOAD)) as pool, \
            pytest.raises(RuntimeError, match="the pool is broken"):
        share(pool, ranges, refuse, out, None, _chunk)


def test_prestart_leaves_a_server_that_serves() -> None:
    prestart(PRELOAD)
    prestart(PRELOAD)  # a second call finds it running
    with ProcessPoolExecutor(max_workers=1, mp_context=context(PRELOAD)) as pool:
        assert pool.submit(os.getpid).result(timeout=60) != os.getpid()
