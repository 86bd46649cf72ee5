"""Caches keyed by everything they depend on: prices, memo values, Floyd-Warshall tables.

Each test compares a context (or planner) that has already answered one question with a fresh
one asked only the second question: a cache that ignores one of its inputs (payload, wind,
drone, network, weights) returns the first answer and the two disagree.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import line_network

from skyroute.model.drones import get_drone
from skyroute.model.evaluate import Context, evaluate
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, WindSeries
from skyroute.planners import get_planner, planner_names
from skyroute.planners.flagships import StaticWeightPlanner

CALM = ConstantWind(0.0, 0.0)
GALE = ConstantWind(18.0, 0.0)  # from the north: a headwind on the line's northbound legs


def _same_prices(a, b) -> None:
    np.testing.assert_array_equal(a.time_s, b.time_s)
    np.testing.assert_array_equal(a.energy_j, b.energy_j)
    np.testing.assert_array_equal(a.feasible, b.feasible)


def _same_plan(a, b) -> None:
    assert (a.status, a.reason, a.route, a.legs) == (b.status, b.reason, b.route, b.legs)


def _line():
    return line_network(3000.0, n=4)


def test_price_cache_is_keyed_by_payload(m100) -> None:
    net = _line()
    ctx = Context(net, m100)
    ctx.prices(0.0, 0.0)
    ctx.segment(0.0, 0.0, 0)
    _same_prices(ctx.prices(0.5, 0.0), Context(net, m100).prices(0.5, 0.0))
    assert ctx.segment(0.5, 0.0, 1) == Context(net, m100).segment(0.5, 0.0, 1)
    # and the two payloads really are priced differently
    assert ctx.prices(0.0, 0.0).energy_j[0] < ctx.prices(0.5, 0.0).energy_j[0]


def test_single_segment_cache_is_keyed_by_payload(sydney, m200) -> None:
    # On a large network a few segments are priced one by one before the whole network is.
    net = sydney.scaled(50)
    ctx = Context(net, m200)
    first = ctx.segment(0.0, 0.0, 3)
    second = ctx.segment(2.0, 0.0, 3)
    assert second == Context(net, m200).segment(2.0, 0.0, 3)
    assert second[1] > first[1]


def test_price_cache_is_keyed_by_wind_state(m100) -> None:
    net = _line()
    series = WindSeries((0.0, 1000.0), (0.0, 12.0), (0.0, 180.0))
    ctx = Context(net, m100, series)
    early = ctx.prices(0.2, 10.0)
    late = ctx.prices(0.2, 1500.0)
    _same_prices(late, Context(net, m100, series).prices(0.2, 1500.0))
    _same_prices(late, Context(net, m100, ConstantWind(12.0, 180.0)).prices(0.2, 0.0))
    assert not np.array_equal(early.energy_j, late.energy_j)


@pytest.mark.parametrize("name", planner_names())
def test_replacing_the_wind_of_a_context_drops_its_prices(name, m100) -> None:
    """``dataclasses.replace(ctx, wind=...)`` must plan like a context built in that wind."""
    net = line_network(6000.0, n=4)
    req = Request("r", "L0", "L3", 0.0, 0.3)
    calm = Context(net, m100, CALM)
    assert get_planner(name).plan(calm, req).delivered
    gale = dataclasses.replace(calm, wind=GALE)
    fresh = get_planner(name).plan(Context(net, m100, GALE), req)
    assert not fresh.delivered  # the gale makes the trip impossible
    _same_plan(get_planner(name).plan(gale, req), fresh)


def test_assigning_the_wind_drops_the_prices(m100) -> None:
    net = line_network(6000.0, n=2)
    ctx = Context(net, m100, CALM)
    req = Request("r", "L0", "L1", 0.0, 0.3)
    assert evaluate(ctx, req, [0, 1]).delivered
    ctx.wind = GALE
    _same_plan(evaluate(ctx, req, [0, 1]), evaluate(Context(net, m100, GALE), req, [0, 1]))


@pytest.mark.parametrize("field", ["drone", "network"])
def test_replacing_the_drone_or_network_drops_the_prices(field, m100) -> None:
    net = _line()
    other = {"drone": get_drone("m200v2"), "network": net.scaled(1.7)}[field]
    ctx = Context(net, m100)
    req = Request("r", "L0", "L3", 0.0, 0.5)
    full = {1: 1.0, 2: 1.0}
    evaluate(ctx, req, [0, 1, 2, 3], full)
    swapped = dataclasses.replace(ctx, **{field: other})
    args = {"network": net, "drone": m100, field: other}
    fresh = evaluate(Context(args["network"], args["drone"]), req, [0, 1, 2, 3], full)
    mine = evaluate(swapped, req, [0, 1, 2, 3], full)
    _same_plan(mine, fresh)
    assert mine.energy_j == fresh.energy_j
    assert mine.energy_j != evaluate(ctx, req, [0, 1, 2, 3], full).energy_j


def test_with_calendar_shares_prices_but_not_pads(m100) -> None:
    net = _line()
    ctx = Context(net, m100)
    req = Request("r", "L0", "L2", 0.0, 0.5)
    free = evaluate(ctx, req, [0, 1, 2], {1: 1.0})
    busy = MemoryPadCalendar.for_network(net.pads)
    busy.reserve(1, 0, 0.0, 9000.0)
    other = ctx.with_calendar(busy)
    assert other.cached_prices(0.5, 0.0) is ctx.cached_prices(0.5, 0.0)
    waited = evaluate(other, req, [0, 1, 2], {1: 1.0})
    assert free.stops[0].wait_s == 0.0
    assert waited.stops[0].charge_start_s == 9000.0


def test_with_calendar_shares_the_memo_and_a_changed_wind_does_not_reach_it(m100) -> None:
    net = _line()
    ctx = Context(net, m100)
    assert ctx.memo("k", lambda: 1) == 1
    other = ctx.with_calendar(MemoryPadCalendar.for_network(net.pads))
    assert other.memo("k", lambda: 2) == 1  # computed once, for every booking's context
    other.wind = ConstantWind(5.0, 90.0)  # a context of another wind starts afresh ...
    assert other.memo("k", lambda: 3) == 3
    assert ctx.memo("k", lambda: 4) == 1  # ... and leaves the shared memo as it was


def test_the_memo_keeps_its_newest_entries_only(m100, monkeypatch) -> None:
    from skyroute.model import evaluate as ev

    monkeypatch.setattr(ev, "MEMO_ENTRIES", 3)
    ctx = Context(_line(), m100)
    for k in range(5):
        ctx.memo(k, lambda k=k: k * 10)
    assert sorted(ctx._memo) == [2, 3, 4]  # the two oldest went
    assert ctx.memo(4, lambda: -1) == 40
    assert ctx.memo(0, lambda: -1) == -1


def test_memoised_lower_bound_is_keyed_by_payload_and_wind(m100) -> None:
    from skyroute.planners._bounds import least_energy_per_metre

    net = _line()
    series = WindSeries((0.0, 1000.0), (0.0, 12.0), (0.0, 180.0))
    ctx = Context(net, m100, series)
    light = Request("a", "L0", "L3", 0.0, 0.0)
    heavy = Request("b", "L0", "L3", 0.0, 0.5)
    windy = Request("c", "L0", "L3", 2000.0, 0.0)
    a = least_energy_per_metre(ctx, light)
    b = least_energy_per_metre(ctx, heavy)
    c = least_energy_per_metre(ctx, windy)
    assert b == least_energy_per_metre(Context(net, m100, series), heavy)
    assert c == least_energy_per_metre(Context(net, m100, series), windy)
    assert a < b
    assert a != c


def test_floyd_warshall_cache_is_keyed_by_the_weights(sydney, m200) -> None:
    """One Floyd-Warshall planner agrees with Dijkstra on the same trip under many winds,
    payloads and pad states (same graph, other weights)."""
    net = sydney.scaled(50)
    rng = np.random.default_rng(5)
    fw = StaticWeightPlanner("floyd_warshall")
    dij = StaticWeightPlanner("dijkstra")
    changed = 0
    for trip in range(3):
        a, b = (int(s) for s in rng.choice(net.n_stations, 2, replace=False))
        routes = set()
        for i in range(5):
            cal = MemoryPadCalendar.for_network(net.pads)
            add_background_traffic(cal, seed=10 * trip + i, utilisation=0.5,
                                   horizon_s=(0.0, 12 * 3600.0))
            wind = ConstantWind(float(rng.uniform(0, 9)), float(rng.uniform(0, 360)))
            ctx = Context(net, m200, wind, cal)
            req = Request(f"r{trip}.{i}", net.ids[a], net.ids[b], float(rng.uniform(0, 3600)),
                          float(rng.choice(m200.payload_levels_kg)))
            mine, ref = fw.plan(ctx, req), dij.plan(ctx, req)
            assert mine.route == ref.route, (trip, i)
            routes.add(ref.route)
        changed += len(routes) - 1
    assert changed >= 2  # the weights really change the shortest path


def test_floyd_warshall_labels_follow_the_weights(sydney, m200) -> None:
    """The cached all-pairs table is never reused for other weights on the same graph."""
    from scipy.sparse.csgraph import dijkstra

    net = sydney.scaled(50)
    ctx = Context(net, m200)
    fw = StaticWeightPlanner("floyd_warshall")
    rng = np.random.default_rng(8)
    base = np.asarray(net.length_m, dtype=np.float64)
    for _ in range(4):
        w = base * rng.uniform(0.5, 2.0, base.shape)
        for src in (0, 7):
            ref = dijkstra(net.matrix(w), directed=True, indices=src)
            np.testing.assert_allclose(fw._labels(ctx, w, src), ref)


def test_floyd_warshall_cache_is_keyed_by_the_network(m100) -> None:
    # Same weights, another topology: a table cached for the first must not be reused.
    fw = StaticWeightPlanner("floyd_warshall")
    short = line_network(3000.0, n=4, range_factor=1.5)
    long = line_network(3000.0, n=4, range_factor=2.5)  # also L0->L2, L1->L3
    req = Request("r", "L0", "L3", 0.0, 0.0)
    for net in (short, long, short):
        ctx = Context(net, m100)
        assert fw.plan(ctx, req).route == StaticWeightPlanner("dijkstra").plan(ctx, req).route


def _contexts(sydney, m200):
    net = sydney.scaled(50)
    rng = np.random.default_rng(21)
    out = []
    for s in range(5):
        cal = MemoryPadCalendar.for_network(net.pads)
        add_background_traffic(cal, seed=s, utilisation=0.4, horizon_s=(0.0, 12 * 3600.0))
        wind = ConstantWind(float(rng.uniform(0, 9)), float(rng.uniform(0, 360)))
        a, b = (int(v) for v in rng.choice(net.n_stations, 2, replace=False))
        req = Request(f"r{s}", net.ids[a], net.ids[b], float(rng.uniform(0, 3600)),
                      float(rng.choice(m200.payload_levels_kg)))
        out.append((Context(net, m200, wind, cal), req))
    return out


@pytest.mark.parametrize("name", planner_names())
def test_planners_carry_no_state_between_requests(name, sydney, m200) -> None:
    """One planner used on many (context, request) pairs plans each like a new planner."""
    cases = _contexts(sydney, m200)
    used = get_planner(name)
    for ctx, req in cases:
        used.plan(ctx, req)
    for ctx, req in reversed(cases):
        _same_plan(used.plan(ctx, req), get_planner(name).plan(ctx, req))
