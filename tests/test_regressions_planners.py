"""Planner behaviours a broken term or bound would change: LOS's score, exhaustive's k, the
search budget and the reserve while hovering for a pad.

Expected values come from the oracle (``tests/oracle/bruteforce.py``: its own pad rule,
simulator and enumerators) or from hand-written formulas, never from the planner under test.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pytest
from conftest import line_network
from oracle.bruteforce import (
    Model,
    brute_force_exhaustive,
    flyable_segments,
    simple_paths,
    simulate,
)
from oracle.world import world_from_parts
from scipy.sparse.csgraph import dijkstra

from skyroute.model.drones import get_drone
from skyroute.model.evaluate import Context, evaluate
from skyroute.model.geo import LocalProjection
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind
from skyroute.planners import get_planner
from skyroute.planners.exhaustive import k_shortest_paths

LON0, LAT0 = 151.2, -33.87
TERMS = ("tt", "rt", "wt", "ett")


def _instance(seed: int, scale: tuple[float, float] = (1.0, 4.0)) -> tuple[
        Network, Any, ConstantWind, MemoryPadCalendar, Request]:
    """A seeded network of 6-9 stations (each with pads), wind, busy pads and a request."""
    rng = np.random.default_rng(seed)
    proj = LocalProjection(LON0, LAT0)
    n = int(rng.integers(6, 10))
    x = rng.uniform(-3000.0, 3000.0, n)
    y = rng.uniform(-3000.0, 3000.0, n)
    lon, lat = proj.inverse(x, y)
    net = Network.build(
        name="seeded", ids=[f"S{i}" for i in range(n)], names=[f"S{i}" for i in range(n)],
        lon=lon, lat=lat, altitude_m=rng.uniform(10.0, 60.0, n).round(1),
        pads=rng.integers(1, 3, n), los_range_m=float(rng.uniform(2500.0, 4000.0)),
        projection=proj,
    ).scaled(float(rng.uniform(*scale)))
    drone = get_drone("m100")
    wind = ConstantWind(float(rng.uniform(0.0, 8.0)), float(rng.uniform(0.0, 360.0)))
    cal = MemoryPadCalendar.for_network(net.pads)
    for v in range(n):
        for p in range(int(net.pads[v])):
            if rng.random() < 0.7:
                s = float(rng.uniform(0.0, 3000.0))
                cal.reserve(v, p, s, s + float(rng.uniform(300.0, 4000.0)))
    src, dst = (int(i) for i in rng.choice(n, 2, replace=False))
    req = Request(f"r{seed}", net.ids[src], net.ids[dst], 0.0, float(rng.uniform(0.0, 0.5)))
    return net, drone, wind, cal, req


# ------------------------------------------------------------------------ LOS
def _first_hop_scores(net: Network, drone: Any, wind: Any, cal: Any,
                      req: Request) -> dict[int, dict[str, float]] | None:
    """LOS's score terms of every candidate first hop, from the oracle's physics and pad rule.

    None when LOS has no choice to make (the shortest path by length flies without a stop).
    """
    world = world_from_parts(net, drone, wind, cal)
    m = Model(world, req)
    src, dst = m.src, m.dst
    _, pred = dijkstra(net.matrix(net.length_m).T, directed=True, indices=dst,
                       return_predecessors=True)
    if pred[src] >= 0:
        path = [src]
        while path[-1] != dst:
            path.append(int(pred[path[-1]]))
        if simulate(world, req, path, {}).delivered:
            return None
    out: dict[int, dict[str, float]] = {}
    t0 = float(req.release_s)
    for k in m.out[src]:
        v = m.seg_dst[k]
        if m.pads[v] < 1:
            continue
        r = m.leg(k, t0, 1.0, True, True)
        if isinstance(r, str):
            continue
        arrive, soc, _ = r
        tt = arrive - t0
        if v == dst:
            out[v] = {"tt": tt, "rt": 0.0, "wt": 0.0, "ett": 0.0}
            continue
        charge = world.drone.charging.time_s(soc, world.drone.charging.full_soc)
        start, _ = world.pads.earliest_start(v, arrive, charge)
        if not math.isfinite(start):
            continue
        ett = math.hypot(net.x[dst] - net.x[v], net.y[dst] - net.y[v]) * net.distance_scale
        out[v] = {"tt": tt, "rt": charge, "wt": start - arrive,
                  "ett": ett / drone.cruise_speed_mps}
    return out


def _argmin(scores: dict[int, dict[str, float]], drop: str | None) -> int:
    """Lowest total score without term ``drop``; ties to the lowest station index."""
    return min(scores, key=lambda v: (sum(x for t, x in scores[v].items() if t != drop), v))


def test_los_first_hop_minimises_all_four_score_terms() -> None:
    """tt + rt + wt + ett, each term decisive on some seeded instance."""
    decisive = dict.fromkeys(TERMS, 0)
    checked = 0
    for seed in range(400):
        net, drone, wind, cal, req = _instance(seed)
        scores = _first_hop_scores(net, drone, wind, cal, req)
        if not scores:
            continue
        plan = get_planner("los").plan(Context(net, drone, wind, cal), req)
        if not plan.delivered:
            continue
        best = _argmin(scores, None)
        checked += 1
        assert plan.route[1] == net.ids[best], (seed, scores, plan.route)
        for t in TERMS:
            decisive[t] += _argmin(scores, t) != best
    assert checked >= 40
    assert all(c >= 2 for c in decisive.values()), decisive


# ----------------------------------------------------------------- exhaustive
def _path_length(net: Network, path: list[int] | tuple[int, ...]) -> float:
    return sum(float(net.length_m[net.segment_index(a, b)]) for a, b in itertools.pairwise(path))


@pytest.mark.parametrize("seed", range(8))
def test_k_shortest_paths_are_the_first_k_simple_paths(seed: int) -> None:
    net, drone, wind, _, req = _instance(500 + seed)
    src, dst = net.index(req.source), net.index(req.destination)
    world = world_from_parts(net, drone, wind, None)
    ok = flyable_segments(world, req)  # in the oracle's segment order: by origin, then target
    assert [(lk.u, lk.v) for lk in world.network.links()] == list(
        zip(net.segments.src.tolist(), net.segments.dst.tolist(), strict=True))
    ref = simple_paths(world.network, src, dst, ok)
    w = np.where(ok, net.length_m, np.inf)
    ctx = Context(net, drone, wind)
    for k in (1, 2, 3, 7, len(ref) + 3):
        mine = k_shortest_paths(ctx, w, src, dst, k)
        assert len(mine) == min(k, len(ref)), (seed, k)
        assert [_path_length(net, p) for p in mine] == pytest.approx(
            [_path_length(net, p) for p in ref[:k]])


def test_exhaustive_examines_exactly_k_paths() -> None:
    """On instances where more paths would give a faster plan, k paths give the k-path best."""
    decisive = 0
    for seed in range(200):
        net, drone, wind, cal, req = _instance(900 + seed, scale=(1.0, 3.0))
        args = (world_from_parts(net, drone, wind, cal), req)
        for k in (1, 2, 3):
            brute = brute_force_exhaustive(*args, k)
            more = brute_force_exhaustive(*args, k + 1)
            if more is None or (brute is not None and brute.arrival_s <= more.arrival_s + 1e-6):
                continue  # the (k+1)-th path would not help: k cannot matter here
            decisive += 1
            plan = get_planner("exhaustive", k=k).plan(Context(net, drone, wind, cal), req)
            assert plan.delivered == (brute is not None), (seed, k)
            if brute is not None:
                assert plan.delivery_time_s == pytest.approx(brute.delivery_time_s, abs=1e-6)
    assert decisive >= 5


# ------------------------------------------------------------------ the budget
def _needs_stops():
    net = line_network(4500.0, n=5, range_factor=2.2)
    return net, Request("r", "L0", "L4", 0.0, 0.5)


@pytest.mark.parametrize("engine", ["python", "numba"])
def test_search_budget_stops_the_optimal_search(engine: str, m100) -> None:
    net, req = _needs_stops()
    ctx = Context(net, m100)
    unlimited = get_planner("optimal", engine=engine).plan(ctx, req)
    assert unlimited.delivered
    assert unlimited.n_stops >= 1
    small = get_planner("optimal", engine=engine, max_expansions=1).plan(ctx, req)
    assert not small.delivered
    assert small.reason.startswith("search budget")
    ample = get_planner("optimal", engine=engine, max_expansions=100_000).plan(ctx, req)
    assert (ample.status, ample.legs) == (unlimited.status, unlimited.legs)
    outcomes = [get_planner("optimal", engine=engine, max_expansions=b).plan(ctx, req).delivered
                for b in range(1, 60)]
    first = outcomes.index(True)  # a threshold: fails below it, succeeds from it on
    assert first > 1
    assert all(outcomes[first:])


# ------------------------------------------------------------- hovering waits
def _hover_case(m100, wait_fraction: float):
    """L0 -> L1 (stop) -> L2, the pad at L1 busy until a wait of ``wait_fraction`` of the
    hover time that drains the battery from its arrival SoC to the reserve."""
    net = line_network(3000.0, n=3)
    req = Request("r", "L0", "L2", 0.0, 0.5)
    probe = evaluate(Context(net, m100), req, [0, 1, 2], {1: 1.0})
    arrive = probe.stops[0].arrive_s
    soc = probe.stops[0].soc_before
    mass = m100.empty_mass_kg + 0.5
    hover_w = float(m100.energy_model.hover_power_w(mass))
    to_reserve_s = (soc - m100.reserve_fraction) * m100.capacity_j / hover_w
    cal = MemoryPadCalendar.for_network(net.pads)
    cal.reserve(1, 0, 0.0, arrive + wait_fraction * to_reserve_s)
    ctx = Context(net, m100, calendar=cal, hover_while_waiting=True)
    return ctx, req, soc, hover_w, arrive


@pytest.mark.parametrize("fraction", [0.5, 0.95])
def test_a_hovering_wait_above_the_reserve_is_flown(m100, fraction: float) -> None:
    ctx, req, soc, hover_w, _ = _hover_case(m100, fraction)
    plan = evaluate(ctx, req, [0, 1, 2], {1: 1.0})
    assert plan.delivered
    stop = plan.stops[0]
    assert stop.wait_energy_j == pytest.approx(hover_w * stop.wait_s)
    assert soc - stop.wait_energy_j / m100.capacity_j >= m100.reserve_fraction


@pytest.mark.parametrize("fraction", [1.05, 1.3])
def test_a_hovering_wait_below_the_reserve_is_refused(m100, fraction: float) -> None:
    ctx, req, soc, _, _ = _hover_case(m100, fraction)
    # still above empty: only the reserve forbids it
    assert soc - fraction * (soc - m100.reserve_fraction) > 0.0
    plan = evaluate(ctx, req, [0, 1, 2], {1: 1.0})
    assert not plan.delivered
    assert plan.reason.startswith("battery depletion: hovering")
    for name in ("los", "dijkstra", "exhaustive", "optimal"):
        p = get_planner(name).plan(ctx, req)
        assert not p.delivered or p.wait_s == 0.0, name
