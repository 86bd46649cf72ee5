"""The flagships' static weights, their algorithm dispatch and the Floyd-Warshall cache."""

from __future__ import annotations

import numpy as np
import pytest

import skyroute.planners.flagships as fl
from skyroute.model.evaluate import Context
from skyroute.model.geo import LocalProjection
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar
from skyroute.model.request import Request
from skyroute.model.wind import WindSeries
from skyroute.planners import get_planner
from skyroute.planners.base import recharge_times_s, stop_energy_j
from skyroute.planners.flagships import StaticWeightPlanner, flagship_weights


def _network(xy, pads, range_m):
    proj = LocalProjection(151.2, -33.87)
    lon, lat = proj.inverse(np.array([p[0] for p in xy]), np.array([p[1] for p in xy]))
    n = len(xy)
    return Network.build(
        projection=proj, name="hand", ids=[f"A{i}" for i in range(n)],
        names=[f"A{i}" for i in range(n)], lon=lon, lat=lat, altitude_m=np.zeros(n),
        pads=np.asarray(pads), los_range_m=range_m, clearance_m=5.0,
    )


# A0 -> A3 through A1 (shorter, its pad busy at first) or A2 (longer, free); A4 has no pad;
# A5 is out of everyone's range
_XY = [(0.0, 0.0), (0.0, 3000.0), (1200.0, 3000.0), (0.0, 6000.0), (-1500.0, 3000.0),
       (0.0, 30000.0)]


def _ctx(m100, wind=None):
    net = _network(_XY, [1, 1, 1, 1, 0, 1], 3600.0)
    cal = MemoryPadCalendar.for_network(net.pads)
    cal.reserve(1, 0, 0.0, 4000.0)
    return Context(net, m100, wind or WindSeries((0.0,), (2.0,), (30.0,)), cal)


def test_time_weights_by_hand(m100) -> None:
    ctx = _ctx(m100)
    net = ctx.network
    req = Request("r", "A0", "A3", 100.0, 0.5)
    w = flagship_weights(ctx, req, 3, "time")
    prices = ctx.prices(0.5, 100.0)
    e = stop_energy_j(ctx, 0.5, 100.0)
    rt = recharge_times_s(ctx, e)
    for k in range(net.n_segments):
        u, v = int(net.segments.src[k]), int(net.segments.dst[k])
        if v == 4:
            assert w[k] == np.inf  # no pad at A4: never a stop
        elif v == 3:
            assert w[k] == prices.time_s[k]  # into the destination: travel time only
        else:
            wait = max(0.0, 4000.0 - 100.0) if v == 1 else 0.0
            assert w[k] == pytest.approx(prices.time_s[k] + rt[k] + wait), (u, v)
    assert w.dtype == np.float64


def test_energy_weights_by_hand(m100) -> None:
    ctx = _ctx(m100)
    req = Request("r", "A0", "A3", 100.0, 0.5)
    w = flagship_weights(ctx, req, 3, "energy")
    e = stop_energy_j(ctx, 0.5, 100.0)
    into_a4 = ctx.network.segments.dst == 4
    np.testing.assert_array_equal(w[~into_a4], e[~into_a4])
    assert (w[into_a4] == np.inf).all()


def test_energy_and_time_weights_choose_differently(m100) -> None:
    ctx = _ctx(m100)
    req = Request("r", "A0", "A3", 100.0, 0.5)
    assert get_planner("energy_bellman_ford").plan(ctx, req).route == ("A0", "A1", "A3")
    for name in ("dijkstra", "bellman_ford", "floyd_warshall"):
        assert get_planner(name).plan(ctx, req).route == ("A0", "A2", "A3"), name


@pytest.mark.parametrize("algorithm", ["dijkstra", "bellman_ford", "floyd_warshall"])
def test_each_planner_runs_its_own_algorithm(m100, monkeypatch, algorithm) -> None:
    calls: list[str] = []
    for name in ("dijkstra", "bellman_ford", "floyd_warshall"):
        real = getattr(fl, name)

        def spy(*args, _real=real, _name=name, **kwargs):
            calls.append(_name)
            return _real(*args, **kwargs)

        monkeypatch.setattr(fl, name, spy)
    StaticWeightPlanner(algorithm).plan(_ctx(m100), Request("r", "A0", "A3", 0.0, 0.0))
    assert calls == [algorithm]


def test_floyd_warshall_keeps_the_two_latest_weight_sets(m100, monkeypatch) -> None:
    calls: list[int] = []
    real = fl.floyd_warshall

    def spy(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(fl, "floyd_warshall", spy)
    planner = StaticWeightPlanner("floyd_warshall")
    ctx = _ctx(m100)
    for payload in (0.0, 0.25, 0.5, 0.25):  # three weight sets, then the second again: cached
        planner.plan(ctx, Request("r", "A0", "A3", 5000.0, payload))
    assert len(calls) == 3
    planner.plan(ctx, Request("r", "A0", "A3", 5000.0, 0.0))  # the oldest was dropped
    assert len(calls) == 4
    planner.plan(ctx, Request("r", "A0", "A3", 5000.0, 0.5))  # the newest was kept
    assert len(calls) == 4


def test_no_path_names_the_request_and_planner(m100) -> None:
    ctx = _ctx(m100)
    req = Request("r", "A0", "A5", 0.0, 0.0)
    plan = get_planner("dijkstra").plan(ctx, req)
    assert (plan.request, plan.planner, plan.status) == (req, "dijkstra", "unsuccessful")
    assert plan.reason == "no route: no path of flyable segments reaches the destination"
