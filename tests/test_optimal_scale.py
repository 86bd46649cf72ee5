"""The exact planner's search for trips that need stops, against the previous engine.

``tests/baseline/optimal_v1.py`` is the compiled engine as it was before the search
specialised to charging to full (same labels, straight-line or battery-blind potentials,
linked-list dominance). On seeded trips across synthetic networks of 1,000 to 10,000 stations
that need one or more stops, both must give the same delivery time (to 1e-6 s) wherever the
previous engine finishes within its budget (every 1,000-station instance); where it does not,
no heuristic planner may deliver earlier.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest
from baseline import optimal_v1
from plan_check import check_plan

from skyroute.model.charging import ExponentialCharging
from skyroute.model.drones import get_drone
from skyroute.model.evaluate import Context, evaluate
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
from skyroute.model.request import Request
from skyroute.model.synthetic import synthetic_network
from skyroute.model.wind import ConstantWind
from skyroute.planners import get_planner
from skyroute.planners._bounds import SearchBudgetExceeded, least_energy_per_metre

OLD_BUDGET = {1000: 40_000, 10_000: 8_000}
"""Label expansions the previous engine may spend on one request, by network size: every
1,000-station instance finishes within its budget; on 10,000 stations most do not even with
200,000 (minutes each), and the plan is then held to the heuristic planners instead."""

BOUNDING_PLANNERS = ("dijkstra", "los", "los_recharge_aware")
"""Planners that share none of the exact search and are fast on 10,000 stations."""

NETWORKS = [(1000, 0, 2.5), (1000, 1, 3.0), (1000, 2, 3.5), (1000, 3, 4.0), (10_000, 4, 1.0)]
"""(stations, seed, distance scale) of the networks the instances are drawn on."""


@functools.cache
def _network(n: int, seed: int, scale: float) -> Network:
    return synthetic_network(n, seed).scaled(scale)


@functools.cache
def _calendar(n: int, seed: int, scale: float, utilisation: float) -> MemoryPadCalendar:
    cal = MemoryPadCalendar.for_network(_network(n, seed, scale).pads)
    add_background_traffic(cal, seed=seed, utilisation=utilisation, horizon_s=(0.0, 14 * 3600.0))
    return cal


def _instance(seed: int) -> tuple[Context, Request]:
    rng = np.random.default_rng(1000 + seed)
    n, net_seed, scale = NETWORKS[seed % len(NETWORKS)]
    net = _network(n, net_seed, scale)
    drone = get_drone("m200v2" if rng.random() < 0.6 else "m100")
    if rng.random() < 0.2:
        drone = dataclasses.replace(
            drone, charging=ExponentialCharging(float(rng.uniform(1500.0, 3000.0)), 0.97)
        )
    utilisation = float(rng.choice([0.3, 0.5]))
    cal = _calendar(n, net_seed, scale, utilisation)
    wind = ConstantWind(float(rng.uniform(0.0, 9.0)), float(rng.uniform(0.0, 360.0)))
    payload = float(rng.choice(drone.payload_levels_kg))
    ctx = Context(net, drone, wind, cal)
    # a trip the battery cannot fly in one go: the farthest of a few random pairs
    with_pads = np.flatnonzero(net.pads > 0)
    pairs = [tuple(int(v) for v in rng.choice(with_pads, 2, replace=False)) for _ in range(12)]
    a, b = max(pairs, key=lambda p: net.straight_line_m(*p))
    req = Request(f"s{seed}", net.ids[a], net.ids[b], float(rng.uniform(0.0, 7200.0)), payload)
    return ctx, req


def _needs_a_stop(ctx: Context, req: Request) -> bool:
    net, drone = ctx.network, ctx.drone
    per_m = least_energy_per_metre(ctx, req)
    straight = net.straight_line_m(net.index(req.source), net.index(req.destination))
    need = (straight * per_m + drone.takeoff_j + drone.landing_j) / drone.capacity_j
    return need > 1.0 - drone.reserve_fraction


@pytest.mark.parametrize("seed", range(110))
def test_same_delivery_time_as_the_previous_engine(seed: int) -> None:
    ctx, req = _instance(seed)
    new = get_planner("optimal").plan(ctx, req)
    check_plan(ctx, new)
    src, dst = ctx.network.index(req.source), ctx.network.index(req.destination)
    try:
        found = optimal_v1.search(
            Context(ctx.network, ctx.drone, ctx.wind, ctx.calendar),
            req,
            src,
            dst,
            "full",
            OLD_BUDGET[ctx.network.n_stations],
        )
    except SearchBudgetExceeded:
        # only on 10,000 stations: no heuristic planner may deliver earlier, or at all where
        # the exact planner does not
        assert ctx.network.n_stations == 10_000
        for name in BOUNDING_PLANNERS:
            other = get_planner(name).plan(ctx, req)
            if other.delivered:
                assert new.delivered, (name, new.reason)
                assert new.delivery_time_s <= other.delivery_time_s + 1e-6, name
        assert new.delivered or new.reason.startswith("no route"), new.reason
        return
    if found is None:
        assert not new.delivered
        assert new.reason.startswith("no route")
        return
    route, stops, _ = found
    old = evaluate(ctx, req, route, stops)
    assert old.delivered
    assert new.delivered, new.reason
    assert new.delivery_time_s == pytest.approx(old.delivery_time_s, abs=1e-6)


def test_instances_need_stops_and_the_previous_engine_finishes_some() -> None:
    """The comparison above is not vacuous: most trips need a stop, and the previous engine
    finishes trips that need one within its budget."""
    instances = [_instance(seed) for seed in range(110)]
    assert sum(_needs_a_stop(ctx, req) for ctx, req in instances) >= 80
    finished = 0
    for ctx, req in instances[:40:5]:
        net = ctx.network
        src, dst = net.index(req.source), net.index(req.destination)
        try:
            optimal_v1.search(ctx, req, src, dst, "full", OLD_BUDGET[net.n_stations])
            finished += _needs_a_stop(ctx, req)
        except SearchBudgetExceeded:
            pass
    assert finished >= 4


def test_potentials_on_threads_equal_those_on_one(monkeypatch: pytest.MonkeyPatch) -> None:
    """The potentials' whole-network searches give the same arrays on two threads as on one
    (the threshold is lowered so that a 1,000-station network takes the threaded path)."""
    from skyroute.planners import _potentials

    ctx, req = _instance(0)
    dst = ctx.network.index(req.destination)
    prices = _potentials.reversed_prices(ctx, req)
    one = _potentials.stop_potentials(ctx, req, dst, prices, threads=1)
    monkeypatch.setattr(_potentials, "PARALLEL_MIN_STATIONS", 0)
    calls: list[int] = []
    real_pool = _potentials.ThreadPoolExecutor

    def counting_pool(max_workers: int) -> object:
        calls.append(max_workers)
        return real_pool(max_workers=max_workers)

    monkeypatch.setattr(_potentials, "ThreadPoolExecutor", counting_pool)
    two = _potentials.stop_potentials(ctx, req, dst, prices, threads=2)
    assert calls == [2]
    for field in dataclasses.fields(one):
        np.testing.assert_array_equal(getattr(one, field.name), getattr(two, field.name))
    assert np.isfinite(one.charge_s).sum() > 100
    assert (one.batteries >= 2).sum() > 100


def test_threads_is_checked() -> None:
    with pytest.raises(ValueError, match="threads: got 0, expected None or an integer >= 1"):
        get_planner("optimal", threads=0)


def test_a_trip_the_straight_line_underrates_takes_the_specialised_search(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A trip whose straight line needs less than one battery but which no walk of one battery
    flies (it needs a stop) is sent to the search specialised to charging to full, and gets the
    plan of the reference engine; a trip one battery can fly is not."""
    from skyroute.planners import _full_numba, _optimal_numba

    monkeypatch.setattr(_optimal_numba, "SPECIALISED_MIN_STATIONS", 0)
    net = _network(1000, 1, 3.0)
    cal = MemoryPadCalendar.for_network(net.pads)
    ctx = Context(net, get_drone("m200v2"), ConstantWind(8.0, 30.0), cal)
    drone = ctx.drone
    usable = 1.0 - drone.reserve_fraction
    rng = np.random.default_rng(5)
    with_pads = np.flatnonzero(net.pads > 0)
    found: dict[bool, Request] = {}
    for _ in range(4000):
        a, b = (int(v) for v in rng.choice(with_pads, 2, replace=False))
        req = Request(f"p{a}-{b}", net.ids[a], net.ids[b], 0.0, 0.5)
        need = net.straight_line_m(a, b) * least_energy_per_metre(ctx, req)
        need = (need + drone.takeoff_j + drone.landing_j) / drone.capacity_j
        if _optimal_numba.PROBE_NEED * usable < need <= usable:
            plan = get_planner("optimal").plan(ctx, req)
            if plan.delivered:
                found.setdefault(any(leg.kind == "stop" for leg in plan.legs), req)
        if len(found) == 2:
            break
    assert set(found) == {True, False}
    calls: list[str] = []
    real = _full_numba.search

    def counting(ctx: Context, request: Request, *args: object) -> object:
        calls.append(request.id)
        return real(ctx, request, *args)  # type: ignore[arg-type]

    monkeypatch.setattr(_full_numba, "search", counting)
    for needs_stop, req in found.items():
        calls.clear()
        plan = get_planner("optimal").plan(ctx, req)
        reference = get_planner("optimal", engine="python").plan(ctx, req)
        assert plan.delivery_time_s == pytest.approx(reference.delivery_time_s, abs=1e-6)
        assert calls == ([req.id] if needs_stop else [])
