"""The exhaustive planner's compiled stop choice against its Python search, plan for plan.

The compiled kernel chooses, over all of Yen's paths at once, the path and stops the Python
search (best stops on every path, every path evaluated) would keep. Here both run on the same
requests, on the real network at scales where stops are needed, under busy pads, and the
plans must be equal in every field but the compute time.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from skyroute.model.evaluate import Context
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind
from skyroute.planners import exhaustive
from skyroute.planners.exhaustive import ExhaustivePlanner


def _requests(net, drone, n, seed):
    rng = np.random.default_rng(seed)
    ok = np.flatnonzero(net.pads > 0)
    out = []
    for i in range(n):
        a, b = (int(v) for v in rng.choice(ok, 2, replace=False))
        payload = float(rng.choice(drone.payload_levels_kg))
        out.append(Request(f"r{i}", net.ids[a], net.ids[b], float(rng.uniform(0, 3e4)), payload))
    return out


def _without_time(plan):
    return dataclasses.replace(plan, compute_ms=0.0)


@pytest.mark.parametrize(("scale", "utilisation", "seed"),
                         [(10.0, 0.2, 0), (30.0, 0.5, 1), (50.0, 0.8, 2), (30.0, 0.0, 3)])
def test_compiled_choice_equals_python_search(sydney, m200, monkeypatch, scale, utilisation,
                                              seed) -> None:
    net = sydney.scaled(scale)
    cal = MemoryPadCalendar.for_network(net.pads)
    if utilisation:
        add_background_traffic(cal, seed=seed, utilisation=utilisation, horizon_s=(0.0, 4e4))
    ctx = Context(net, m200, ConstantWind(6.0, 45.0 + 40 * seed), cal)
    reqs = _requests(net, m200, 24, seed)
    planner = ExhaustivePlanner(k=30)
    compiled = [planner.plan(ctx, r) for r in reqs]
    calls = []
    monkeypatch.setattr(exhaustive, "_compiled_choice",
                        lambda *a: calls.append(1))  # returns None: the Python search runs
    python = [planner.plan(Context(net, m200, ctx.wind, cal), r) for r in reqs]
    no_path = sum("no path of flyable segments" in p.reason for p in python)
    assert len(calls) == len(reqs) - no_path
    assert [_without_time(p) for p in compiled] == [_without_time(p) for p in python]
    stops = sum(p.n_stops for p in compiled if p.delivered)
    delivered = sum(p.delivered for p in compiled)
    assert delivered >= len(reqs) // 2
    if scale >= 30:
        assert stops > 0  # the case exercises the stop choice, not only fly-through plans


def test_compiled_choice_keeps_the_earlier_path_on_equal_times(sydney, m200) -> None:
    """Two paths with the same delivery time: the first in Yen's order is kept, as in the
    Python loop (a strict improvement is needed to switch)."""
    from skyroute.planners import _exhaustive_numba as kernels

    nodes = np.array([0, 1, 0, 1], dtype=np.int64)
    ptr = np.array([0, 2, 4], dtype=np.int64)
    indptr = np.array([0, 1, 1], dtype=np.int64)
    seg_dst = np.array([1], dtype=np.int64)
    consts = np.array([0.0, 1.0, 1.0, 100.0, 0.0, 1.0, 60.0, 1e-9])
    pad_base = np.array([0, 1, 2], dtype=np.int64)
    index, taken = kernels.best_path(
        nodes, ptr, indptr, seg_dst, np.ones(1), np.ones(1), np.ones(1, dtype=np.bool_),
        consts, pad_base, np.zeros(3, dtype=np.int64), np.empty(0), np.empty(0), 4,
    )
    assert index == 0
    assert list(taken) == []
