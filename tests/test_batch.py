"""Batch planning: parallel workers give exactly the plans of planning one request at a time."""

from __future__ import annotations

import os

import numpy as np
import pytest

from skyroute.errors import ValidationError
from skyroute.model.evaluate import Context
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind
from skyroute.planners import get_planner
from skyroute.planners.batch import plan_batch


def _requests(net, n: int, seed: int) -> list[Request]:
    rng = np.random.default_rng(seed)
    ok = np.flatnonzero(net.pads > 0)
    out = []
    for i in range(n):
        a, b = (int(v) for v in rng.choice(ok, 2, replace=False))
        out.append(Request(f"q{i}", net.ids[a], net.ids[b], float(rng.uniform(0, 3600)), 0.5))
    return out


@pytest.mark.parametrize("name", ["optimal", "dijkstra"])
def test_parallel_plans_equal_sequential_plans(name, sydney, m200) -> None:
    net = sydney.scaled(50)
    cal = MemoryPadCalendar.for_network(net.pads)
    add_background_traffic(cal, seed=3, utilisation=0.4, horizon_s=(0.0, 24 * 3600.0))
    ctx = Context(net, m200, ConstantWind(8.0, 200.0), cal)
    reqs = _requests(net, 13, seed=5)
    planner = get_planner(name)
    before = list(cal.reservations())
    seq = [planner.plan(ctx, r) for r in reqs]
    par = plan_batch(planner, ctx, reqs, workers=2, chunk=3)
    assert [p.request.id for p in par] == [r.id for r in reqs]
    for a, b in zip(seq, par, strict=True):
        assert a.status == b.status
        assert a.route == b.route
        assert a.delivery_time_s == pytest.approx(b.delivery_time_s, abs=1e-9)
    # nothing was reserved: the calendar is the one we started with
    assert list(cal.reservations()) == before


def test_one_worker_and_empty_batch(sydney, m200) -> None:
    ctx = Context(sydney, m200)
    reqs = _requests(sydney, 3, seed=1)
    planner = get_planner("optimal")
    assert plan_batch(planner, ctx, [], workers=2) == []
    one = plan_batch(planner, ctx, reqs, workers=1)
    assert [p.route for p in one] == [planner.plan(ctx, r).route for r in reqs]


def test_bad_arguments(sydney, m200) -> None:
    ctx = Context(sydney, m200)
    with pytest.raises(ValidationError, match="workers: got 0"):
        plan_batch(get_planner("optimal"), ctx, [], workers=0)
    with pytest.raises(ValidationError, match="chunk: got 0"):
        plan_batch(get_planner("optimal"), ctx, [], chunk=0)


def test_a_failing_worker_is_reported(sydney, m200) -> None:
    class Broken:
        name = "broken"

        def plan(self, ctx, request):
            raise ArithmeticError("boom in the worker")

    ctx = Context(sydney, m200)
    with pytest.raises(RuntimeError, match="boom in the worker"):
        plan_batch(Broken(), ctx, _requests(sydney, 4, seed=2), workers=2)


class _CoreProbe:
    """A planner that answers with the cores its process may run on (in ``extra``)."""

    name = "core-probe"

    def plan(self, ctx: Context, request: Request):
        from skyroute.model.evaluate import unsuccessful
        from skyroute.planners.batch import available_workers

        plan = unsuccessful(request, self.name, "probe")
        plan.extra["cores"] = available_workers()
        return plan


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="needs two cores to pin workers")
def test_each_worker_runs_on_one_core(sydney, m200) -> None:
    """Workers are pinned to one core each, so a planner that threads by the cores it may use
    (``optimal``'s potentials) starts one thread per worker."""
    ctx = Context(sydney, m200)
    plans = plan_batch(_CoreProbe(), ctx, _requests(sydney, 6, seed=2), workers=2, chunk=1)
    assert [p.extra["cores"] for p in plans] == [1] * 6


@pytest.mark.parametrize("workers", [1, 2])
def test_progress_counts_every_plan(sydney, m200, workers) -> None:
    ctx = Context(sydney, m200)
    reqs = _requests(sydney, 9, seed=3)
    seen: list[tuple[int, int]] = []
    plan_batch(get_planner("dijkstra"), ctx, reqs, workers=workers, chunk=2,
               progress=lambda done, total: seen.append((done, total)))
    assert seen[-1] == (9, 9)
    assert all(total == 9 for _, total in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    assert len(seen) == (9 if workers == 1 else 5)
