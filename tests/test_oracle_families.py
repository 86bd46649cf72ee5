"""Brute-force cross-checks on instance families the first oracle suite does not draw.

``test_oracle_crosscheck.py`` always flies the M100 with linear charging and a constant wind,
and few of its requests need two stops. These families add:

* ``m200v2``: the heavier drone, its payload range and 15 m/s ground speed;
* ``exponential``: an exponential charging curve (``tau``, ``full_soc`` < 1);
* ``airspeed``: a commanded airspeed (the wind makes some legs impossible);
* ``busy``: most pads reserved most of the time (waits decide the plan).

In every family every other instance is *long*: each segment's cruise energy exceeds half the
usable battery and the request's ends are at least three legs apart, so no two legs fly
without a stop between them and every delivered plan makes two or more stops (checked
structurally below). The oracle's pricing is itself checked against equations written out
independently (``tests/test_oracle_physics.py``).
"""

from __future__ import annotations

import functools
from collections import deque
from typing import Any

import numpy as np
import pytest
from oracle.bruteforce import (
    Model,
    brute_force_exhaustive,
    brute_force_optimal,
    flyable_segments,
    simple_paths,
    simulate,
)
from oracle.network import Network as OracleNetwork
from oracle.physics import GRAVITY, price_leg
from test_oracle_crosscheck import (
    LAT0,
    LON0,
    M_PER_DEG_LAT,
    M_PER_DEG_LON,
    Instance,
    _random_network,
    assert_plan_resimulates,
    both_drones,
    both_networks,
    both_winds,
    make_world,
    network_file,
    plan_route_stops,
    random_walk_and_stops,
)

from skyroute.errors import ValidationError
from skyroute.model.evaluate import evaluate
from skyroute.model.request import Request
from skyroute.planners import get_planner

FAMILIES = ("m200v2", "exponential", "airspeed", "busy")
PER_FAMILY = 4
MAX_LEGS = 7


def _hops(net: OracleNetwork, src: int) -> list[int]:
    out: list[list[int]] = [[] for _ in range(net.n)]
    for lk in net.links():
        out[lk.u].append(lk.v)
    hops = [10**9] * net.n
    hops[src] = 0
    queue = deque([src])
    while queue:
        u = queue.popleft()
        for v in out[u]:
            if hops[v] > hops[u] + 1:
                hops[v] = hops[u] + 1
                queue.append(v)
    return hops


def _grid_network(rng: np.random.Generator) -> tuple[Any, OracleNetwork]:
    """Eight stations on a jittered 4 x 2 grid: segments to the neighbours and the diagonals
    only (0.9-1.6 grid steps long); the two ends are three legs apart."""
    step = 1000.0
    cells = [(i, j) for i in range(4) for j in range(2)]
    n = len(cells)
    x = np.array([i * step for i, _ in cells]) + rng.uniform(-50.0, 50.0, n)
    y = np.array([j * step for _, j in cells]) + rng.uniform(-50.0, 50.0, n)
    return both_networks(network_file(
        [f"S{i}" for i in range(n)], LON0 + x / M_PER_DEG_LON, LAT0 + y / M_PER_DEG_LAT,
        rng.uniform(15.0, 40.0, n).round(1), rng.integers(1, 3, n), 1.6 * step))


@functools.cache
def family_instance(family: str, seed: int) -> Instance:
    """A seeded instance of one family; odd seeds are *long* (two or more stops)."""
    rng = np.random.default_rng([FAMILIES.index(family), seed])
    long = seed % 2 == 1
    name = "m200v2" if family in ("m200v2", "busy") else "m100"
    expo = air = None
    if family == "exponential":
        expo = (float(rng.uniform(600.0, 1500.0)), float(rng.uniform(0.9, 0.99)))
    if family == "airspeed":
        air = float(rng.uniform(7.0, 12.0))
    drone, oracle_drone = both_drones(name, air_speed=air, exponential=expo)
    payload = float(rng.choice([0.0, drone.max_payload_kg / 2, drone.max_payload_kg]))
    top = 6.0 if family == "airspeed" else 8.0
    # long instances need every segment to cost about the same: gentler winds
    for attempt in range(400):  # pragma: no branch
        # calmer after failed attempts: a long instance needs segments of similar cost
        speed = float(rng.uniform(0.0, (top / 3 if long else top) / (1 + attempt // 20)))
        from_deg = float(rng.uniform(0.0, 360.0))
        try:
            net, mine = _grid_network(rng) if long else _random_network(rng, 6, 9)
        except ValidationError:  # two random stations closer than the minimum spacing
            continue
        links = mine.links()
        cruise = [price_leg(oracle_drone, lk.length_m, lk.heading_rad, 0.0, payload, speed,
                            from_deg) for lk in links]
        finite = [c[1] for c in cruise if c is not None]
        if not finite:
            continue
        if long:
            # every segment's cruise above half the usable battery; the longest still
            # flyable from full with its climb, take-off and landing
            climb_j = (oracle_drone.empty_mass_kg + payload) * GRAVITY * max(
                lk.climb_m for lk in links) / oracle_drone.climb_efficiency
            usable = oracle_drone.usable_j
            lo = 0.5 * usable / min(finite) * 1.02
            hi = (usable - oracle_drone.takeoff_j - oracle_drone.landing_j - climb_j) / max(
                finite)
            if lo >= hi * 0.98:
                continue
            scale = float(rng.uniform(lo, hi * 0.98))
        else:
            target = float(rng.uniform(0.3, 0.7)) * oracle_drone.usable_j
            scale = max(target / float(np.median(finite)), 0.05)
        mine = mine.scaled(scale)
        candidates = []
        for src in range(mine.n):
            hops = _hops(mine, src)
            for dst in range(mine.n):
                far = hops[dst] >= 3 if long else hops[dst] >= 2
                if dst != src and mine.pads[dst] >= 1 and far and hops[dst] < 10**9:
                    candidates.append((src, dst))
        if candidates:
            break
    else:  # pragma: no cover
        raise AssertionError(f"no {family} instance for seed {seed}")
    src, dst = candidates[int(rng.integers(len(candidates)))]
    release = float(rng.uniform(0.0, 3600.0))
    wind, oracle_wind = both_winds(None, [speed], [from_deg])
    request = Request(f"{family}{seed}", mine.ids[src], mine.ids[dst], release, payload)
    inst = make_world(net.scaled(scale), mine, drone, oracle_drone, wind, oracle_wind,
                      request, seed)
    busy = 0.95 if family == "busy" else 0.5
    for station in range(mine.n):
        for pad in range(mine.pads[station]):
            if rng.random() > busy:
                continue
            t = release + float(rng.uniform(-1500.0, 1500.0))
            while t < release + 20_000.0:
                length = float(rng.uniform(300.0, 4000.0 if family == "busy" else 2500.0))
                inst.reserve(station, pad, t, t + length)
                gap = 60.0 if family == "busy" else float(rng.exponential(600.0))
                t += length + float(rng.choice([0.0, gap]))
    return inst


CASES = [(f, s) for f in FAMILIES for s in range(PER_FAMILY)]


def _needs_two_stops(inst: Instance) -> bool:
    """Structural proof that every delivered plan stops at least twice."""
    m = Model(inst.world, inst.request)
    (state,) = inst.world.wind.states()
    _, energy = m.prices(*state)
    two_legs = 2 * min(energy)
    far = _hops(inst.world.network, m.src)[m.dst] >= 3
    return far and two_legs > inst.world.drone.usable_j


def test_at_least_half_of_each_family_needs_two_stops() -> None:
    for family in FAMILIES:
        proven = sum(_needs_two_stops(family_instance(family, s)) for s in range(PER_FAMILY))
        assert proven >= PER_FAMILY // 2, family


@pytest.mark.parametrize(("family", "seed"), CASES)
def test_evaluator_matches_oracle_on_families(family: str, seed: int) -> None:
    inst = family_instance(family, seed)
    rng = np.random.default_rng(seed)
    ctx = inst.ctx()
    for _ in range(3):
        walk, stops = random_walk_and_stops(inst, rng)
        mine = simulate(inst.world, inst.request, walk, stops)
        plan = evaluate(ctx, inst.request, walk, stops, planner="x")
        where = (inst.describe(), walk, stops, mine, plan.reason)
        assert plan.delivered == mine.delivered, where
        if mine.delivered:
            assert plan.arrival_s == pytest.approx(mine.arrival_s, rel=1e-9, abs=1e-6), where
            assert plan.energy_j == pytest.approx(mine.energy_j, rel=1e-9), where


@pytest.mark.parametrize(("family", "seed"), CASES)
def test_optimal_matches_bruteforce_on_families(family: str, seed: int) -> None:
    inst = family_instance(family, seed)
    args = (inst.world, inst.request)
    plan = get_planner("optimal").plan(inst.ctx(), inst.request)
    assert_plan_resimulates(inst, plan)
    legs = max(MAX_LEGS, len(plan.flights) if plan.delivered else 0)
    brute = brute_force_optimal(*args, legs)
    where = (inst.describe(), brute, plan.route, plan.reason)
    assert plan.delivered == (brute is not None), where
    if brute is not None:
        assert plan.delivery_time_s == pytest.approx(brute.delivery_time_s, abs=1e-6), where
        if _needs_two_stops(inst):
            assert plan.n_stops >= 2, where
    assert plan.proven_optimal is True


@pytest.mark.parametrize(("family", "seed"), CASES)
def test_exhaustive_matches_bruteforce_on_families(family: str, seed: int) -> None:
    inst = family_instance(family, seed)
    net = inst.world.network
    src, dst = net.index(inst.request.source), net.index(inst.request.destination)
    n_paths = len(simple_paths(net, src, dst, flyable_segments(inst.world, inst.request)))
    if n_paths > 300:
        pytest.skip(f"{n_paths} simple paths: too many to enumerate")
    args = (inst.world, inst.request)
    brute = brute_force_exhaustive(*args, n_paths + 5)
    plan = get_planner("exhaustive", k=n_paths + 5).plan(inst.ctx(), inst.request)
    where = (inst.describe(), n_paths, brute, plan.route, plan.reason)
    assert plan.delivered == (brute is not None), where
    if brute is not None:
        assert plan.delivery_time_s == pytest.approx(brute.delivery_time_s, abs=1e-6), where
        route, _ = plan_route_stops(inst, plan)
        assert len(set(route)) == len(route), where
    assert_plan_resimulates(inst, plan)
