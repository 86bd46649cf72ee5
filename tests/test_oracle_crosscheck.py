"""Cross-check of the evaluator and the planners against an independent brute-force oracle.

The oracle (``tests/oracle/``) is written from SPEC.md and docs/model.md only and imports
nothing of skyroute (``test_oracle_independence.py``). Each instance is plain data handed to
both sides: a network file (read by the library's GeoJSON loader and by the oracle's), a drone
name with the same settings changed on each (the oracle's parameters are ``drones.toml``), the
same wind rows and each pad reservation committed on both calendars. Every instance is built
from its seed, so a failure names the seed that reproduces it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from oracle.bruteforce import (
    Model,
    SearchBudgetExceeded,
    brute_force_exhaustive,
    brute_force_optimal,
    brute_force_optimal_naive,
    flyable_segments,
    simple_paths,
    simulate,
)
from oracle.charging import Charging
from oracle.drones import load_drone
from oracle.network import Network as OracleNetwork
from oracle.pads import Pads
from oracle.physics import price_leg
from oracle.wind import Wind
from oracle.world import World

from skyroute.io.geojson import network_from_geojson
from skyroute.model.charging import ExponentialCharging
from skyroute.model.drones import get_drone
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
from skyroute.model.plan import Flight, Stop
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, WindSeries

LON0, LAT0 = 151.2, -33.87
M_PER_DEG_LAT = 110_574.0
M_PER_DEG_LON = 111_320.0 * math.cos(math.radians(LAT0))


def network_file(ids: list[str], lon: Any, lat: Any, altitude_m: Any, pads: Any,
                 los_range_m: float, pairs: list[tuple[int, int]] | None = None) -> dict:
    """A network file (parsed GeoJSON) from plain station data; both sides read it."""
    feats = [{"type": "Feature", "geometry": {"type": "Point",
                                              "coordinates": [float(lon[i]), float(lat[i])]},
              "properties": {"kind": "station", "id": sid, "name": sid,
                             "altitude_m": float(altitude_m[i]), "pads": int(pads[i])}}
             for i, sid in enumerate(ids)]
    for u, v in pairs or []:
        feats.append({"type": "Feature", "geometry": {"type": "LineString", "coordinates": [
            [float(lon[u]), float(lat[u])], [float(lon[v]), float(lat[v])]]},
            "properties": {"kind": "segment", "from": ids[u], "to": ids[v]}})
    return {"type": "FeatureCollection", "features": feats,
            "properties": {"name": "oracle", "los_range_m": float(los_range_m)}}


def both_networks(data: dict) -> tuple[Network, OracleNetwork]:
    """The library's network and the oracle's, each read from the same file."""
    return network_from_geojson(data, "oracle"), OracleNetwork.from_geojson(data)


def both_drones(name: str, *, air_speed: float | None = None,
                exponential: tuple[float, float] | None = None,
                max_airspeed: float | None = None) -> tuple[Any, Any]:
    """The library's catalogue drone and the oracle's ``drones.toml`` one, with the same
    settings changed on each."""
    lib, mine = get_drone(name), load_drone(name)
    if air_speed is not None:
        lib = lib.with_speed("air", air_speed)
        mine = mine.but(speed_policy="air", cruise_speed_mps=air_speed)
    if exponential is not None:
        lib = dataclasses.replace(lib, charging=ExponentialCharging(*exponential))
        mine = mine.but(charging=Charging.exponential(*exponential))
    if max_airspeed is not None:
        lib = dataclasses.replace(lib, max_airspeed_mps=max_airspeed)
        mine = mine.but(max_airspeed_mps=max_airspeed)
    return lib, mine


def both_winds(times: list[float] | None, speeds: list[float],
               froms: list[float]) -> tuple[Any, Wind]:
    """A constant wind (``times`` None) or a series, for the library and the oracle."""
    if times is None:
        return ConstantWind(speeds[0], froms[0]), Wind.constant(speeds[0], froms[0])
    return (WindSeries(tuple(times), tuple(speeds), tuple(froms)),
            Wind.series(times, speeds, froms))


@dataclass
class Instance:
    """One random planning problem, as the library sees it and as the oracle does."""

    seed: int
    net: Network
    drone: Any
    wind: Any
    calendar: MemoryPadCalendar
    request: Request
    world: World

    def ctx(self) -> Any:
        from skyroute.model.evaluate import Context

        return Context(self.net, self.drone, self.wind, self.calendar)

    def reserve(self, station: int, pad: int, start_s: float, end_s: float) -> None:
        """Commit one reservation on both calendars."""
        self.calendar.reserve(station, pad, start_s, end_s, owner="test")
        self.world.pads.reserve(station, pad, start_s, end_s)

    def scaled(self, scale: float) -> Instance:
        """The same instance at another distance scale (both sides)."""
        return dataclasses.replace(
            self, net=self.net.scaled(scale),
            world=dataclasses.replace(self.world, network=self.world.network.scaled(scale)))

    def describe(self) -> str:
        return (f"seed={self.seed} n={self.net.n_stations} segs={self.net.n_segments} "
                f"scale={self.net.distance_scale:.3f} pads={list(self.net.pads)} "
                f"wind={self.wind} req={self.request}")


def make_world(net: Network, mine: OracleNetwork, drone: Any, oracle_drone: Any, wind: Any,
               oracle_wind: Wind, request: Request, seed: int = 0) -> Instance:
    """An instance with empty calendars."""
    return Instance(seed, net, drone, wind, MemoryPadCalendar.for_network(net.pads), request,
                    World(mine, oracle_drone, oracle_wind, Pads(mine.pads)))


def _random_network(rng: np.random.Generator, n_lo: int, n_hi: int,
                    pads_hi: int = 3) -> tuple[Network, OracleNetwork]:
    """Random stations near (151.2, -33.87), strongly connected but not complete."""
    while True:
        n = int(rng.integers(n_lo, n_hi + 1))
        half = float(rng.uniform(600.0, 1200.0))
        x = rng.uniform(-half, half, n)
        y = rng.uniform(-half, half, n)
        los = float(rng.uniform(0.55, 0.9)) * half * 1.4
        pads = rng.integers(0, pads_hi + 1, n)
        data = network_file([f"S{i}" for i in range(n)], LON0 + x / M_PER_DEG_LON,
                            LAT0 + y / M_PER_DEG_LAT, rng.uniform(15.0, 80.0, n).round(1),
                            pads, los)
        net = network_from_geojson(data, "oracle")
        if len(net.components()) == 1 and net.n_segments < n * (n - 1) and (pads >= 1).sum() >= 2:
            return net, OracleNetwork.from_geojson(data)


def median_cruise_j(mine: OracleNetwork, drone: Any, payload: float, speed: float,
                    from_deg: float) -> float | None:
    """Median level-flight energy of the segments at scale 1, by the oracle's physics."""
    priced = [price_leg(drone, lk.length_m, lk.heading_rad, 0.0, payload, speed, from_deg)
              for lk in mine.links()]
    finite = [p[1] for p in priced if p is not None]
    return float(np.median(finite)) if finite else None


def make_instance(seed: int, *, n_lo: int = 6, n_hi: int = 9, frac: tuple[float, float] = (
        0.3, 0.7), varied: bool = False, busy: float = 0.6) -> Instance:
    """A seeded instance: network, drone, wind, busy pads and a request.

    ``distance_scale`` is chosen so that the median segment needs ``frac`` of the usable
    battery (take-off and landing included), so deliveries need one to three stops.
    ``varied`` also draws exponential charging, an airspeed policy (wind-infeasible legs)
    and a time-varying wind.
    """
    rng = np.random.default_rng(seed)
    net, mine = _random_network(rng, n_lo, n_hi)
    drone, oracle_drone = both_drones("m100")
    payload = float(rng.uniform(0.0, drone.max_payload_kg))
    air = float(rng.uniform(6.0, 12.0)) if varied and rng.random() < 0.3 else None
    expo = None
    if varied and rng.random() < 0.3:
        expo = (float(rng.uniform(600.0, 1500.0)), float(rng.uniform(0.9, 0.99)))
    drone, oracle_drone = both_drones("m100", air_speed=air, exponential=expo)
    speed, from_deg = float(rng.uniform(0.0, 8.0)), float(rng.uniform(0.0, 360.0))
    # Distance scale from the cruise energy per metre (no climb) under this wind.
    median = median_cruise_j(mine, oracle_drone, payload, speed, from_deg)
    if median is None:
        median = float(np.median(net.segments.geometric_length_m)) * 50.0
    target = float(rng.uniform(*frac)) * drone.usable_j - drone.takeoff_j - drone.landing_j
    scale = max(target / median, 0.05)

    release = float(rng.uniform(0.0, 3600.0))
    if varied and rng.random() < 0.5:
        k = int(rng.integers(2, 5))
        times = np.sort(rng.uniform(release - 100.0, release + 4000.0, k))
        times[0] = min(times[0], release - 1.0)
        wind, oracle_wind = both_winds([float(t) for t in times],
                                       [float(s) for s in rng.uniform(0.0, 8.0, k)],
                                       [float(d) for d in rng.uniform(0.0, 360.0, k)])
    else:
        wind, oracle_wind = both_winds(None, [speed], [from_deg])

    inst = make_world(net, mine, drone, oracle_drone, wind, oracle_wind,
                      Request(f"r{seed}", "S0", "S1", release, payload), seed).scaled(scale)
    for station in range(net.n_stations):
        for pad in range(int(net.pads[station])):
            if rng.random() > busy:
                continue
            t = release + float(rng.uniform(-1500.0, 1500.0))
            while t < release + 12_000.0:
                length = float(rng.uniform(60.0, 2500.0))
                inst.reserve(station, pad, t, t + length)
                t += length + float(rng.choice([0.0, rng.exponential(600.0)]))
    if rng.random() < 0.2:
        # Background traffic replaces them: its reservations are input data of both sides.
        extra = MemoryPadCalendar.for_network(net.pads)
        add_background_traffic(extra, int(rng.integers(1 << 30)), 0.4,
                               (release, release + 12_000.0))
        inst.calendar = extra
        inst.world.pads = Pads.with_reservations(
            mine.pads, [(r.station, r.pad, r.start_s, r.end_s) for r in extra.reservations()])

    # Prefer a source and destination that are not neighbours, so that stops are needed.
    adjacent = {(lk.u, lk.v) for lk in mine.links()}
    pairs = [(u, v) for u in range(mine.n) for v in range(mine.n)
             if u != v and mine.pads[v] >= 1]
    far = [pair for pair in pairs if pair not in adjacent]
    src, dst = (far or pairs)[int(rng.integers(len(far or pairs)))]
    inst.request = Request(f"r{seed}", mine.ids[src], mine.ids[dst], release, payload)
    return inst


# ---------------------------------------------------------------------------- helpers
def _idx(inst: Instance, station_id: str) -> int:
    return inst.world.network.index(station_id)


def plan_route_stops(inst: Instance, plan: Any) -> tuple[list[int], dict[int, float]]:
    """Route (station indices) and stop positions -> SoC after the stop, from a Plan's legs.

    A Stop follows the Flight that arrived at it, so its position is the number of flights
    seen so far.
    """
    route = [_idx(inst, s) for s in plan.route]
    stops: dict[int, float] = {}
    pos = 0
    for leg in plan.legs:
        if isinstance(leg, Flight):
            assert _idx(inst, leg.origin) == route[pos], (inst.describe(), plan)
            pos += 1
            assert _idx(inst, leg.target) == route[pos], (inst.describe(), plan)
        elif isinstance(leg, Stop):
            assert _idx(inst, leg.station) == route[pos], (inst.describe(), plan)
            stops[pos] = leg.soc_after
        else:  # pragma: no cover
            raise AssertionError(f"unknown leg {leg!r}")
    assert pos == len(route) - 1, (inst.describe(), plan)
    return route, stops


def assert_plan_resimulates(inst: Instance, plan: Any) -> None:
    """A delivered plan, re-simulated by the oracle from its route and stops, gives the
    plan's delivery time and energy."""
    if not plan.delivered:
        return
    route, stops = plan_route_stops(inst, plan)
    out = simulate(inst.world, inst.request, route, stops)
    assert out.delivered, (inst.describe(), plan.route, stops, out)
    release = inst.request.release_s
    assert out.arrival_s - release == pytest.approx(plan.delivery_time_s, rel=1e-9, abs=1e-6), (
        inst.describe(), plan.route, stops)
    assert out.energy_j == pytest.approx(plan.energy_j, rel=1e-9), (
        inst.describe(), plan.route, stops)


def _successors(inst: Instance) -> list[list[int]]:
    """Targets of each station's segments, from the oracle's network."""
    out: list[list[int]] = [[] for _ in range(inst.world.network.n)]
    for lk in inst.world.network.links():
        out[lk.u].append(lk.v)
    return out


def _bfs_path(inst: Instance, start: int, goal: int) -> list[int] | None:
    """Fewest-legs path start -> goal (goal only at the end), excluding ``start``."""
    out = _successors(inst)
    prev = {start: -1}
    frontier = [start]
    while frontier:
        nxt = []
        for u in frontier:
            for v in out[u]:
                if v in prev:
                    continue
                prev[v] = u
                if v == goal:
                    path = [v]
                    while prev[path[-1]] != start:
                        path.append(prev[path[-1]])
                    return path[::-1]
                if v != goal:
                    nxt.append(v)
        frontier = nxt
    return None


def random_walk_and_stops(inst: Instance, rng: np.random.Generator) -> tuple[
        list[int], dict[int, float]]:
    """A random walk source -> destination (destination only at its end; sometimes with a
    hop that has no segment) and random stop decisions and targets."""
    net = inst.world.network
    out = _successors(inst)
    src, dst = _idx(inst, inst.request.source), _idx(inst, inst.request.destination)
    walk = [src]
    for _ in range(int(rng.integers(0, 6))):
        u = walk[-1]
        if rng.random() < 0.04:
            choices = [v for v in range(net.n) if v not in (u, dst)]
        else:
            choices = [v for v in out[u] if v != dst]
        if not choices:
            break
        walk.append(int(rng.choice(choices)))
    tail = _bfs_path(inst, walk[-1], dst)
    walk += tail if tail is not None else [dst]
    full = inst.world.drone.charging.full_soc
    stops: dict[int, float] = {}
    for pos in range(1, len(walk) - 1):
        # Mostly stops at stations with pads (a few impossible ones), mostly high targets.
        if rng.random() < (0.75 if net.pads[walk[pos]] >= 1 else 0.05):
            stops[pos] = float(rng.choice([full, full, 1.0, 0.0, rng.uniform(0.2, 1.0),
                                           rng.uniform(0.6, 1.0)]))
    return walk, stops


# ------------------------------------------------------------- a. the evaluator
@pytest.mark.parametrize("seed", range(100))
def test_evaluator_matches_oracle_simulation(seed: int) -> None:
    from skyroute.model.evaluate import evaluate

    inst = make_instance(10_000 + seed, varied=True, frac=(0.15, 0.55))
    rng = np.random.default_rng(seed)
    ctx = inst.ctx()
    release = inst.request.release_s
    for _ in range(4):
        walk, stops = random_walk_and_stops(inst, rng)
        mine = simulate(inst.world, inst.request, walk, stops)
        plan = evaluate(ctx, inst.request, walk, stops, planner="x")
        where = (inst.describe(), walk, stops, mine, plan.reason)
        assert plan.delivered == mine.delivered, where
        if mine.delivered:
            assert plan.delivery_time_s == pytest.approx(mine.arrival_s - release,
                                                          rel=1e-9, abs=1e-6), where
            assert plan.energy_j == pytest.approx(mine.energy_j, rel=1e-9), where
            assert [_idx(inst, s) for s in plan.route] == walk, where
        else:
            assert plan.reason.startswith(mine.reason), where
            assert math.isinf(plan.delivery_time_s), where


# --------------------------------------------------------- the oracle checks itself
@pytest.mark.parametrize("seed", range(12))
def test_oracle_pruning_does_not_change_the_optimum(seed: int) -> None:
    """Branch-and-bound == no bound == every walk and stop subset through simulate()."""
    inst = make_instance(20_000 + seed, n_hi=8, frac=(0.4, 0.8))
    args = (inst.world, inst.request)
    pruned = brute_force_optimal(*args, 5)
    plain = brute_force_optimal(*args, 5, prune=False)
    naive = brute_force_optimal_naive(*args, 5)
    times = [None if r is None else r.arrival_s for r in (pruned, plain, naive)]
    assert times[0] == times[1] == times[2], (inst.describe(), times)
    part = brute_force_optimal(*args, 3, charging="partial")
    part_plain = brute_force_optimal(*args, 3, charging="partial", prune=False)
    times = [None if r is None else r.arrival_s for r in (part, part_plain)]
    assert times[0] == times[1], (inst.describe(), times)
    for r in (pruned, part):
        if r is not None:
            out = simulate(*args, r.route, r.stops)
            assert out.delivered, (inst.describe(), r)
            assert out.arrival_s == r.arrival_s, (inst.describe(), r)


# ------------------------------------------------------------- b. exhaustive (Yen)
@pytest.mark.parametrize("seed", range(120))
def test_exhaustive_matches_bruteforce(seed: int) -> None:
    from skyroute.planners import get_planner

    # The first of this seed's candidate instances with at most 150 flyable simple paths
    # (keeps the run short; the planner's Yen search and the brute force both stay cheap).
    for attempt in range(20):  # pragma: no branch
        inst = make_instance(30_000 + 1000 * attempt + seed, n_lo=5, n_hi=8, frac=(0.4, 0.8))
        src, dst = _idx(inst, inst.request.source), _idx(inst, inst.request.destination)
        n_paths = len(simple_paths(inst.world.network, src, dst, flyable_segments(
            inst.world, inst.request)))
        if n_paths <= 150:
            break
    args = (inst.world, inst.request)
    k = n_paths + 5  # more than every simple path: the planner's tie rule cannot matter
    brute = brute_force_exhaustive(*args, k)
    plan = get_planner("exhaustive", k=k).plan(inst.ctx(), inst.request)
    where = (inst.describe(), n_paths, brute, plan.route, plan.reason)
    assert plan.delivered == (brute is not None), where
    if brute is not None:
        assert plan.delivery_time_s == pytest.approx(brute.delivery_time_s, abs=1e-6), where
        route, _ = plan_route_stops(inst, plan)
        assert len(set(route)) == len(route), where  # a simple path
    assert_plan_resimulates(inst, plan)


# ---------------------------------------------------------------- c. optimal
MAX_LEGS = 7
"""Leg budget of the brute force for the optimal planner.

Why comparing with brute force over at most ``L = max(MAX_LEGS, legs of the planner's
plan)`` legs is sound: the planner's plan is one of the walks enumerated (it re-simulates to
its own time, checked below, and its stops charge to full), so brute force <= planner; and
the planner claims the optimum over ALL walks, so planner <= every enumerated walk, i.e.
planner <= brute force. Hence a correct planner EQUALS this brute force, whatever the length
of the true optimum. What this cannot catch is a planner that misses an optimum needing more
than ``L`` legs; on these 200 instances (6-9 stations) raising the brute force's budget from
7 to 9 legs changed no optimum (checked when this test was written)."""
MAX_LEGS_CAP = 10
PARTIAL_MAX_LEGS = 5
PARTIAL_NODE_BUDGET = 60_000


def _optimal_planner(charging: str) -> Any:
    from skyroute.planners import get_planner, planner_names

    if "optimal" not in planner_names():
        pytest.skip("planner 'optimal' is not registered yet (skyroute.planners.planner_names "
                    f"lists {planner_names()})")
    return get_planner("optimal", charging=charging)


@functools.cache
def _optimal_instance(seed: int) -> Instance:
    # Shared by the full and partial tests (planning and evaluating never change it).
    return make_instance(40_000 + seed, n_lo=6, n_hi=9, frac=(0.4, 0.8))


@pytest.mark.parametrize("seed", range(200))
def test_optimal_full_matches_bruteforce(seed: int) -> None:
    planner = _optimal_planner("full")
    inst = _optimal_instance(seed)
    args = (inst.world, inst.request)
    plan = planner.plan(inst.ctx(), inst.request)
    assert_plan_resimulates(inst, plan)
    plan_legs = len(plan.flights) if plan.delivered else 0
    legs = max(MAX_LEGS, plan_legs)
    if plan.delivered:
        _, stops = plan_route_stops(inst, plan)
        full = inst.world.drone.charging.full_soc
        assert all(s == pytest.approx(full) for s in stops.values()), (inst.describe(), stops)
    if legs > MAX_LEGS_CAP:
        # Too long to enumerate: it must still beat every walk of MAX_LEGS legs.
        brute = brute_force_optimal(*args, MAX_LEGS)
        assert plan.delivered, inst.describe()
        if brute is not None:
            assert plan.delivery_time_s <= brute.delivery_time_s + 1e-6, inst.describe()
        return
    brute = brute_force_optimal(*args, legs)
    where = (inst.describe(), legs, brute, plan.route, plan.reason)
    assert plan.delivered == (brute is not None), where
    if brute is not None:
        assert plan.delivery_time_s == pytest.approx(brute.delivery_time_s, abs=1e-6), where


@pytest.mark.parametrize("seed", range(200))
def test_optimal_partial_never_loses_to_grid_bruteforce(seed: int) -> None:
    planner = _optimal_planner("partial")
    inst = _optimal_instance(seed)
    args = (inst.world, inst.request)
    plan = planner.plan(inst.ctx(), inst.request)
    assert_plan_resimulates(inst, plan)
    plan_legs = len(plan.flights) if plan.delivered else 0
    full = brute_force_optimal(*args, min(max(MAX_LEGS, plan_legs), MAX_LEGS_CAP))
    # With a constant wind a leg's energy does not depend on time, so a walk that is
    # feasible with some charge targets is feasible charging to full: partial and full
    # charging deliver on exactly the same requests.
    assert plan.delivered == (full is not None), (inst.describe(), full, plan.route, plan.reason)
    if full is None:
        return
    # Grid brute force (targets soc + j * 0.01 below full, and full) as a decision search:
    # is there ANY grid plan of at most `legs` legs arriving more than 1e-6 s before the
    # planner? The check is one-sided (planner <= every grid plan), so a shorter leg budget
    # only weakens it, never makes it wrong; when the work budget runs out the search is
    # repeated with one leg fewer (down to the fewest legs of any walk).
    legs = min(max(full.legs, plan_legs) + 1, PARTIAL_MAX_LEGS)
    cutoff = plan.arrival_s - 1e-6
    while True:
        try:
            better = brute_force_optimal(*args, legs, charging="partial", grid=0.01,
                                         better_than_s=cutoff, max_nodes=PARTIAL_NODE_BUDGET)
            break
        except SearchBudgetExceeded:
            legs -= 1
            if legs < 1:  # pragma: no cover - one leg is tiny
                raise
    where = (inst.describe(), legs, full, better, plan.route, plan.reason)
    assert better is None, where  # no grid plan beats the planner
    assert plan.delivery_time_s <= full.delivery_time_s + 1e-6, where


def _detour_instance(seed: int) -> Instance:
    """A star S - A - D with a spoke A - B: A's only pad is busy for hours, B's is free, and
    S -> A -> D cannot be flown without a charge, so the fastest walk is the detour
    S -> A -> B (charge) -> A -> D, which revisits A."""
    rng = np.random.default_rng(seed)
    arm = float(rng.uniform(2500.0, 3500.0))
    spoke = float(rng.uniform(200.0, 500.0))
    x = np.array([-arm, 0.0, 0.0, arm * float(rng.uniform(0.9, 1.1))])
    y = np.array([0.0, 0.0, spoke, 0.0])
    lon, lat = LON0 + x / M_PER_DEG_LON, LAT0 + y / M_PER_DEG_LAT
    net, mine = both_networks(network_file(["S", "A", "B", "D"], lon, lat, np.full(4, 30.0),
                                           [1, 1, 1, 1], 10_000.0, [(0, 1), (1, 2), (1, 3)]))
    drone, oracle_drone = both_drones("m100")
    speed, from_deg = float(rng.uniform(0.0, 3.0)), float(rng.uniform(0.0, 360.0))
    wind, oracle_wind = both_winds(None, [speed], [from_deg])
    link = mine.link(0, 1)
    assert link is not None
    priced = price_leg(oracle_drone, link.length_m, link.heading_rad, link.climb_m, 0.0,
                       speed, from_deg)
    assert priced is not None
    release = float(rng.uniform(0.0, 1000.0))
    inst = make_world(net, mine, drone, oracle_drone, wind, oracle_wind,
                      Request(f"detour{seed}", "S", "D", release, 0.0), seed)
    # S -> A alone needs about 55 % of the usable battery.
    inst = inst.scaled(0.55 * drone.usable_j / priced[1])
    inst.reserve(1, 0, release - 100.0, release + 20_000.0)
    return inst


@pytest.mark.parametrize("seed", range(3))
def test_optimal_takes_a_detour_that_revisits_a_node(seed: int) -> None:
    inst = _detour_instance(seed)
    args = (inst.world, inst.request)
    brute = brute_force_optimal(*args, 6)
    assert brute is not None
    assert brute.route == (0, 1, 2, 1, 3), (inst.describe(), brute)  # the oracle's own answer
    for charging in ("full", "partial"):
        plan = _optimal_planner(charging).plan(inst.ctx(), inst.request)
        assert_plan_resimulates(inst, plan)
        assert plan.delivered, (charging, plan.reason)
        if charging == "full":
            assert plan.delivery_time_s == pytest.approx(brute.delivery_time_s, abs=1e-6)
        else:
            assert plan.delivery_time_s <= brute.delivery_time_s + 1e-6


# ------------------------------------------------- a'. evaluator edge cases, by hand
def _line_instance(leg_fraction: float, pads_a: int = 2) -> Instance:
    """S - A - D on a line (no S - D segment), calm air, flat roofs; each leg needs
    ``leg_fraction`` of the nominal battery including one take-off and one landing."""
    x = np.array([-2000.0, 0.0, 2000.0])
    net, mine = both_networks(network_file(
        ["S", "A", "D"], LON0 + x / M_PER_DEG_LON, np.full(3, LAT0), np.full(3, 30.0),
        [1, pads_a, 1], 10_000.0, [(0, 1), (1, 2)]))
    drone, oracle_drone = both_drones("m100")
    link = mine.link(0, 1)
    assert link is not None
    priced = price_leg(oracle_drone, link.length_m, link.heading_rad, link.climb_m, 0.0, 0.0,
                       0.0)
    assert priced is not None
    cruise = leg_fraction * oracle_drone.capacity_j - oracle_drone.takeoff_j - (
        oracle_drone.landing_j)
    wind, oracle_wind = both_winds(None, [0.0], [0.0])
    inst = make_world(net, mine, drone, oracle_drone, wind, oracle_wind,
                      Request("line", "S", "D", 100.0, 0.0))
    return inst.scaled(cruise / priced[1])


def _evaluate(inst: Instance, route: list[int], stops: dict[int, float]) -> Any:
    from skyroute.model.evaluate import evaluate

    return evaluate(inst.ctx(), inst.request, route, stops, planner="x")


@pytest.mark.parametrize(("below", "delivered"), [(0.0, True), (5e-10, True), (5e-9, False)])
def test_evaluator_reserve_slack(below: float, delivered: bool) -> None:
    """Arriving at reserve - ``below``: within the 1e-9 slack it delivers, beyond it not."""
    # One stop at A, each leg burns exactly (1 - reserve + below) of the battery.
    inst = _line_instance(1.0 - load_drone("m100").reserve_fraction + below)
    route, stops = [0, 1, 2], {1: 1.0}
    mine = simulate(inst.world, inst.request, route, stops)
    plan = _evaluate(inst, route, stops)
    assert mine.delivered == delivered
    assert plan.delivered == delivered, plan.reason
    if not delivered:
        assert plan.reason.startswith("battery depletion")


def test_evaluator_exact_fit_gap_half_open() -> None:
    """A gap exactly as long as the charge is used (half-open reservations); a gap one
    millisecond shorter is not, and the other pad wins if it frees earlier (or ties low)."""
    probe = _line_instance(0.4)
    route, stops = [0, 1, 2], {1: 1.0}
    free = simulate(probe.world, probe.request, route, stops)
    # Arrival at A and the charge it needs, from the oracle's first leg.
    m = Model(probe.world, probe.request)
    arrive, soc, _ = m.leg(m.seg_of[(0, 1)], probe.request.release_s, 1.0, True, True)
    charge = probe.world.drone.charging.time_s(soc, 1.0)
    for shorten, other_free_at in ((0.0, None), (1e-3, None), (1e-3, 50.0), (0.0, 0.0)):
        inst = _line_instance(0.4)
        gap_start = arrive + 100.0
        inst.reserve(1, 0, arrive - 500.0, gap_start)
        inst.reserve(1, 0, gap_start + charge - shorten, gap_start + charge + 3000.0)
        if other_free_at is None:
            inst.reserve(1, 1, arrive - 500.0, arrive + 10_000.0)
        else:
            inst.reserve(1, 1, arrive - 500.0, gap_start + other_free_at)
        mine = simulate(inst.world, inst.request, route, stops)
        plan = _evaluate(inst, route, stops)
        assert plan.delivered, plan.reason
        assert plan.delivery_time_s == pytest.approx(mine.arrival_s - inst.request.release_s,
                                                      rel=1e-12, abs=1e-9), (shorten,
                                                                              other_free_at)
        (stop,) = plan.stops
        start, pad = inst.world.pads.earliest_start(1, arrive, charge)
        assert stop.pad == pad, (shorten, other_free_at, stop)
        assert stop.depart_s - stop.charge_s == pytest.approx(start, abs=1e-9)
        if (shorten, other_free_at) == (0.0, None):
            assert start == gap_start  # the exact fit
        if (shorten, other_free_at) == (0.0, 0.0):
            assert (start, pad) == (gap_start, 0)  # a tie goes to the lowest pad
    assert free.delivered


def test_evaluator_zero_charge_stop_does_not_wait() -> None:
    """A stop whose target is below the arrival SoC charges nothing: it lands and takes off
    (paying both) without waiting for the busy pads."""
    inst = _line_instance(0.3)
    inst.reserve(1, 0, 0.0, 50_000.0)
    inst.reserve(1, 1, 0.0, 50_000.0)
    route = [0, 1, 2]
    through = simulate(inst.world, inst.request, route, {})
    mine = simulate(inst.world, inst.request, route, {1: 0.0})
    plan = _evaluate(inst, route, {1: 0.0})
    assert plan.delivered, plan.reason
    assert mine.arrival_s == pytest.approx(through.arrival_s)
    assert plan.delivery_time_s == pytest.approx(mine.arrival_s - inst.request.release_s)
    assert plan.energy_j == pytest.approx(mine.energy_j, rel=1e-12)
    assert mine.energy_j == pytest.approx(through.energy_j + inst.world.drone.takeoff_j
                                          + inst.world.drone.landing_j, rel=1e-12)


# ---------------------------------------------- every planner's plans re-simulate
@pytest.mark.parametrize("seed", range(60))
def test_every_planner_resimulates_and_optimal_is_never_slower(seed: int) -> None:
    """Every registered planner's plan passes the oracle's simulation; the optimal planner
    (either charging mode) is never slower than any of them (they all charge to full)."""
    from skyroute.planners import get_planner, planner_names

    inst = _optimal_instance(seed)
    ctx = inst.ctx()
    times = {}
    for name in planner_names():
        if name == "optimal":
            continue
        plan = get_planner(name).plan(ctx, inst.request)
        assert_plan_resimulates(inst, plan)
        times[name] = plan.delivery_time_s
    if "optimal" not in planner_names():
        pytest.skip("planner 'optimal' is not registered yet")
    for charging in ("full", "partial"):
        best = get_planner("optimal", charging=charging).plan(ctx, inst.request)
        for name, t in times.items():
            assert best.delivery_time_s <= t + 1e-6, (inst.describe(), charging, name, t,
                                                      best.delivery_time_s)
