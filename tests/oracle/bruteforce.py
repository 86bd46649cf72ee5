"""A readable simulator and brute-force enumerators, written from docs/model.md alone.

Nothing here uses skyroute: the world (network geometry from the network file, drone from
``drones.toml``, wind rows, pad reservations) is the oracle's own (:mod:`oracle.world`), the
pricing is :mod:`oracle.physics`, the charging :mod:`oracle.charging`, the pad rule
:mod:`oracle.pads`. A request is read by its plain fields (``source``, ``destination``,
``release_s``, ``payload_kg``).

Semantics implemented (docs/model.md):

* a request starts at its release time at its source, landed, with SoC = 1;
* a leg is priced with the wind in force at its departure time; it costs the drone's
  ``takeoff_j`` when it departs landed (the source or a stop) and ``landing_j`` when it ends in
  a landing (a stop or the destination); flying through a node costs neither;
* on arrival at every node SoC must be >= ``reserve_fraction`` - 1e-9 (``battery depletion``);
* a stop lands, waits for the earliest start ``t' >= arrival`` at which some pad is free over
  ``[t', t' + c)`` (half-open busy intervals, ties to the lowest pad) and charges for
  ``c = charge_time(soc, min(max(target, soc), full_soc))``; waiting is landed and free;
  a stop at a station without pads is impossible (``no pad``);
* energy = sum of the legs' energies; delivery time = arrival at the destination - release.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections import deque
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple

from oracle.network import Network
from oracle.physics import price_leg
from oracle.world import World

RESERVE_SLACK = 1e-9
"""Rounding slack of the reserve check (docs/model.md)."""

PRUNE_EPS_S = 1e-6
"""A branch is cut only when its lower bound exceeds the incumbent by more than this [s]."""


class Outcome(NamedTuple):
    """Result of :func:`simulate`: ``(delivered, arrival_s, energy_j, reason)``."""

    delivered: bool
    arrival_s: float
    energy_j: float
    reason: str


@dataclass(frozen=True)
class BruteResult:
    """Best plan found by an enumerator."""

    arrival_s: float
    delivery_time_s: float
    energy_j: float
    route: tuple[int, ...]
    stops: dict[int, float]
    complete: bool = True
    """False when a node budget stopped the search: still a plan of the enumerated set (an
    upper bound on its optimum), but not necessarily the optimum."""

    @property
    def legs(self) -> int:
        """Number of flight legs."""
        return len(self.route) - 1


class Model:
    """The model of docs/model.md for one world and request."""

    def __init__(self, world: World, request: Any) -> None:
        self.world = world
        self.net = net = world.network
        self.drone = world.drone
        self.request = request
        self.payload = float(request.payload_kg)
        self.src = net.index(request.source)
        self.dst = net.index(request.destination)
        self.cap = self.drone.capacity_j
        self.reserve = self.drone.reserve_fraction
        self.full = self.drone.charging.full_soc
        self.links = net.links()
        self.seg_src = [lk.u for lk in self.links]
        self.seg_dst = [lk.v for lk in self.links]
        self.seg_of = {(lk.u, lk.v): k for k, lk in enumerate(self.links)}
        self.out: list[list[int]] = [[] for _ in range(net.n)]
        for k, u in enumerate(self.seg_src):
            self.out[u].append(k)
        self.pads = list(net.pads)
        self._cache: dict[tuple[float, float], tuple[list[float], list[float]]] = {}

    # ------------------------------------------------------------------ physics
    def prices(self, speed: float, from_deg: float) -> tuple[list[float], list[float]]:
        """(time_s, energy_j) of every segment under one wind (cruise + climb energy);
        ``inf`` where the wind forbids a segment."""
        key = (float(speed), float(from_deg))
        if key not in self._cache:
            times, energies = [], []
            for lk in self.links:
                priced = price_leg(self.drone, self.net.flown_m(lk), lk.heading_rad,
                                   lk.climb_m, self.payload, key[0], key[1])
                times.append(math.inf if priced is None else priced[0])
                energies.append(math.inf if priced is None else priced[1])
            self._cache[key] = (times, energies)
        return self._cache[key]

    def prices_at(self, t_s: float) -> tuple[list[float], list[float]]:
        """Segment prices with the wind in force at ``t_s``."""
        speed, from_deg = self.world.wind.at(t_s)
        return self.prices(speed, from_deg)

    def leg(self, k: int, t_s: float, soc: float, landed: bool,
            lands: bool) -> tuple[float, float, float] | str:
        """Fly segment ``k`` departing at ``t_s``: ``(arrival_s, soc_on_arrival, energy_j)``
        or the failure category."""
        time_s, energy_j = self.prices_at(t_s)
        if not (math.isfinite(time_s[k]) and math.isfinite(energy_j[k])):
            return "wind"
        e = energy_j[k]
        if landed:
            e += self.drone.takeoff_j
        if lands:
            e += self.drone.landing_j
        soc_after = soc - e / self.cap
        if soc_after < self.reserve - RESERVE_SLACK:
            return "battery depletion"
        return t_s + time_s[k], soc_after, e

    def stop(self, v: int, arrive_s: float, soc: float,
             target: float) -> tuple[float, float] | str:
        """Stop at ``v``: ``(departure_s, soc_on_departure)`` or the failure category."""
        if self.pads[v] < 1:
            return "no pad"
        soc_to = min(max(target, soc), self.full)
        charge_s = self.drone.charging.time_s(soc, soc_to)
        if charge_s <= 0.0:
            # Nothing to charge: no pad is taken, the drone lands and takes off again.
            return arrive_s, soc
        start, _pad = self.world.pads.earliest_start(v, arrive_s, charge_s)
        return start + charge_s, max(soc, soc_to)

    # ------------------------------------------------------------ lower bounds
    def lower_bounds(self) -> tuple[list[int], list[float], list[float]]:
        """Per station: fewest legs, least flight time and least cruise energy to the
        destination (over every wind state)."""
        n = self.net.n
        m = len(self.seg_src)
        priced = [self.prices(s, d) for s, d in self.world.wind.states()]
        min_t = [min(p[0][k] for p in priced) for k in range(m)]
        min_e = [min(p[1][k] for p in priced) for k in range(m)]
        into: list[list[int]] = [[] for _ in range(n)]
        for k, v in enumerate(self.seg_dst):
            into[v].append(k)
        hops = [10**9] * n
        hops[self.dst] = 0
        queue = deque([self.dst])
        while queue:
            v = queue.popleft()
            for k in into[v]:
                u = self.seg_src[k]
                if hops[u] > hops[v] + 1:
                    hops[u] = hops[v] + 1
                    queue.append(u)

        def dijkstra(w: list[float]) -> list[float]:
            dist = [math.inf] * n
            dist[self.dst] = 0.0
            heap = [(0.0, self.dst)]
            while heap:
                d, v = heapq.heappop(heap)
                if d > dist[v]:
                    continue
                for k in into[v]:
                    u = self.seg_src[k]
                    nd = d + w[k]
                    if nd < dist[u]:
                        dist[u] = nd
                        heapq.heappush(heap, (nd, u))
            return dist

        return hops, dijkstra(min_t), dijkstra(min_e)


def simulate(world: World, request: Any, route: Sequence[int],
             stops: Mapping[int, float] | None) -> Outcome:
    """Fly ``route`` (station indices; repeats allowed) stopping at the positions in ``stops``
    (route position -> target SoC). Returns ``(delivered, arrival_s, energy_j, reason)``;
    arrival and energy are ``inf`` when not delivered."""
    return _simulate(Model(world, request), route, stops or {})


def _fail(reason: str) -> Outcome:
    return Outcome(False, math.inf, math.inf, reason)


def _simulate(m: Model, route: Sequence[int], stops: Mapping[int, float]) -> Outcome:
    route = [int(r) for r in route]
    if len(route) < 2 or route[0] != m.src or route[-1] != m.dst:
        return _fail("no route")
    last = len(route) - 1
    t, soc, landed, energy = float(m.request.release_s), 1.0, True, 0.0
    for i in range(last):
        k = m.seg_of.get((route[i], route[i + 1]))
        if k is None:
            return _fail("no segment")
        lands = i + 1 == last or (i + 1) in stops
        r = m.leg(k, t, soc, landed, lands)
        if isinstance(r, str):
            return _fail(r)
        t, soc, e = r
        energy += e
        if i + 1 == last:
            return Outcome(True, t, energy, "")
        if (i + 1) in stops:
            s = m.stop(route[i + 1], t, soc, stops[i + 1])
            if isinstance(s, str):
                return _fail(s)
            t, soc = s
            landed = True
        else:
            landed = False
    raise AssertionError("unreachable")  # pragma: no cover


# ----------------------------------------------------------------- optimal (walks)
def _targets(soc: float, full: float, charging: str, step: float, stride: int) -> list[float]:
    """Stop targets: ``full`` only, or ``soc + j * step`` below ``full`` for j = 0, stride,
    2 stride, ... and exactly ``full``."""
    if charging == "full":
        return [full]
    out = []
    j = 0
    while True:
        x = soc + j * step
        if x >= full - 1e-12:
            break
        out.append(x)
        j += stride
    out.append(full)
    return out


def brute_force_optimal(world: World, request: Any, max_legs: int,
                        charging: Literal["full", "partial"] = "full", grid: float = 0.01,
                        prune: bool = True,
                        incumbent: BruteResult | None = None,
                        max_nodes: int | None = None, better_than_s: float | None = None,
                        _stride: int = 1) -> BruteResult | None:
    """Minimum arrival over ALL walks of at most ``max_legs`` legs and ALL stop decisions.

    A walk ends at its first arrival at the destination. Every intermediate position is
    either flown through or a stop; a stop charges to ``full_soc`` (``charging="full"``) or to
    one of the targets ``soc_on_arrival + j * grid`` below ``full_soc``, or exactly
    ``full_soc`` (``"partial"``).

    Pruning (none can change the minimum): a branch is abandoned once it fails the reserve;
    a branch is abandoned when it cannot reach the destination within the leg budget (fewest
    legs by BFS); with ``prune=True`` also branch-and-bound: a branch is cut when its time plus
    an admissible lower bound on the rest (least flight time to the destination over all wind
    states, plus the time to charge the least energy still missing at the slowest-bound
    charging rate) exceeds the best arrival found so far by more than ``PRUNE_EPS_S``.
    ``incumbent`` (a plan of the enumerated set, e.g. the charge-to-full optimum when
    ``charging="partial"``) starts the search as the best so far and is returned if nothing
    strictly earlier exists. There is no dominance pruning.

    ``max_nodes`` caps the work (search nodes plus stop evaluations); when it is hit the best
    plan found so far is returned with ``complete=False``, or :class:`SearchBudgetExceeded`
    is raised if there is none (infeasibility is not proven then).

    ``better_than_s`` turns it into a decision search: only plans arriving strictly before
    that time are sought (branches whose bound exceeds it are cut), and the best of them is
    returned, or None when the enumerated set has none. (This is how "a planner never loses
    to the grid" is checked: with ``better_than_s`` = the planner's arrival - tolerance,
    None proves it.)
    """
    m = Model(world, request)
    hops, tdist, edist = m.lower_bounds()
    rate = world.drone.charging.seconds_per_soc_bound()
    takeoff, landing = world.drone.takeoff_j, world.drone.landing_j
    best: list[Any] = [math.inf, None]
    if incumbent is not None:
        best = [incumbent.arrival_s,
                (incumbent.route, dict(incumbent.stops), incumbent.energy_j)]

    def bound(v: int, t: float, soc: float, landed: bool, departing: bool = True) -> float:
        """Lower bound on the arrival of any completion of a branch in state (v, t, soc).

        ``departing``: the drone leaves ``v`` now (it flies through, or has charged); it
        is False on landing at a stop before charging, where it may still charge here.
        """
        if not prune:
            return -math.inf
        need = edist[v] + landing + (takeoff if landed else 0.0)
        deficit = m.reserve + need / m.cap - soc - 2 * RESERVE_SLACK
        if deficit <= 0:
            return t + tdist[v]
        if departing:
            # Missing charge after leaving v: at least one more stop, which also costs a
            # landing and a take-off.
            deficit += (landing + takeoff) / m.cap
        return t + tdist[v] + rate * deficit

    route: list[int] = [m.src]
    stops: dict[int, float] = {}

    nodes = [0]

    def rec(u: int, t: float, soc: float, landed: bool, energy: float) -> None:
        nodes[0] += 1
        if max_nodes is not None and nodes[0] > max_nodes:
            raise _Budget
        legs = len(route) - 1
        # Children: (bound, v, departure time, soc, landed, energy so far, stop target).
        children: list[tuple[float, int, float, float, bool, float, float | None]] = []
        for k in m.out[u]:
            v = m.seg_dst[k]
            if v == m.dst:
                r = m.leg(k, t, soc, landed, True)
                if not isinstance(r, str) and r[0] < best[0]:
                    best[0] = r[0]
                    best[1] = (tuple([*route, v]), dict(stops), energy + r[2])
                continue
            if legs + 1 + hops[v] > max_legs:
                continue
            r = m.leg(k, t, soc, landed, False)
            if not isinstance(r, str):
                children.append((bound(v, r[0], r[1], False), v, r[0], r[1], False,
                                 energy + r[2], None))
            if m.pads[v] >= 1:
                r = m.leg(k, t, soc, landed, True)
                if isinstance(r, str) or (bound(v, r[0], r[1], True, departing=False)
                                          > best[0] + PRUNE_EPS_S):
                    continue
                t_arr, soc_arr, e = r
                for target in _targets(soc_arr, m.full, charging, grid, _stride):
                    nodes[0] += 1
                    s = m.stop(v, t_arr, soc_arr, target)
                    if not isinstance(s, str):
                        children.append((bound(v, s[0], s[1], True), v, s[0], s[1], True,
                                         energy + e, target))
        # Most promising first (a good incumbent early cuts more); ties keep their order.
        children.sort(key=lambda c: c[0])
        pos = len(route)
        for b, v, t_v, soc_v, landed_v, energy_v, target in children:
            if b > best[0] + PRUNE_EPS_S:
                break
            route.append(v)
            if target is not None:
                stops[pos] = target
            rec(v, t_v, soc_v, landed_v, energy_v)
            if target is not None:
                del stops[pos]
            route.pop()

    if better_than_s is not None and better_than_s <= best[0]:
        best = [better_than_s, None]
    if charging == "partial" and _stride == 1 and prune and better_than_s is None:
        # Warm start: the optimum over every fifth grid target is a plan of the fine grid's
        # set (same targets ``soc + j * grid``), so it is a valid incumbent.
        coarse = brute_force_optimal(world, request, max_legs, charging,
                                     grid, prune, incumbent, max_nodes, _stride=5)
        if coarse is not None and coarse.arrival_s < best[0]:
            best = [coarse.arrival_s, (coarse.route, dict(coarse.stops), coarse.energy_j)]
    complete = True
    try:
        rec(m.src, float(request.release_s), 1.0, True, 0.0)
    except _Budget:
        complete = False
    if best[1] is None:
        if not complete:
            raise SearchBudgetExceeded(f"{max_nodes} search steps, no plan found yet")
        return None
    walk, st, energy = best[1]
    return BruteResult(best[0], best[0] - float(request.release_s), energy, walk, st, complete)


class _Budget(Exception):
    """The search hit its node budget (internal)."""


class SearchBudgetExceeded(RuntimeError):
    """The search hit ``max_nodes`` before finding any plan: nothing is proven."""


def all_walks(net: Network, source: int, destination: int,
              max_legs: int) -> Iterator[tuple[int, ...]]:
    """Every walk source -> destination of at most ``max_legs`` legs that ends at its first
    arrival at the destination (plain DFS, no pruning)."""
    out: list[list[int]] = [[] for _ in range(net.n)]
    for lk in net.links():
        out[lk.u].append(lk.v)

    def rec(walk: list[int]) -> Iterator[tuple[int, ...]]:
        if len(walk) - 1 >= max_legs:
            return
        for v in out[walk[-1]]:
            if v == destination:
                yield (*walk, v)
            else:
                walk.append(v)
                yield from rec(walk)
                walk.pop()

    yield from rec([source])


def brute_force_optimal_naive(world: World, request: Any, max_legs: int) -> BruteResult | None:
    """Charge-to-full optimum by listing every walk and every stop subset and calling
    :func:`simulate` on each (no pruning at all; for checking the enumerator on tiny cases)."""
    m = Model(world, request)
    best: BruteResult | None = None
    for walk in all_walks(world.network, m.src, m.dst, max_legs):
        inner = range(1, len(walk) - 1)
        for mask in itertools.product((False, True), repeat=len(inner)):
            stops = {p: m.full for p, s in zip(inner, mask, strict=True) if s}
            out = _simulate(m, walk, stops)
            if out.delivered and (best is None or out.arrival_s < best.arrival_s):
                best = BruteResult(out.arrival_s, out.arrival_s - float(request.release_s),
                                   out.energy_j, walk, stops)
    return best


# ----------------------------------------------------------- exhaustive (paths)
def flyable_segments(world: World, request: Any, t_s: float | None = None) -> list[bool]:
    """Segments (in ``network.links()`` order) whose energy with one take-off and one landing
    fits the usable battery (priced with the wind at ``t_s``, default the release time)."""
    drone = world.drone
    m = Model(world, request)
    _time, energy = m.prices_at(float(request.release_s) if t_s is None else t_s)
    usable = drone.capacity_j * (1.0 - drone.reserve_fraction)
    return [math.isfinite(e) and e + drone.takeoff_j + drone.landing_j <= usable for e in energy]


def simple_paths(net: Network, source: int, destination: int,
                 allowed: Sequence[bool] | None = None) -> list[tuple[int, ...]]:
    """All simple paths source -> destination over the allowed segments (in
    ``network.links()`` order), sorted by flown length, ties by the station sequence."""
    links = net.links()
    length = [net.flown_m(lk) for lk in links]
    out: list[list[tuple[int, int]]] = [[] for _ in range(net.n)]
    for k, lk in enumerate(links):
        if allowed is None or allowed[k]:
            out[lk.u].append((lk.v, k))
    found: list[tuple[float, tuple[int, ...]]] = []

    def rec(path: list[int], seen: set[int], total: float) -> None:
        for v, k in out[path[-1]]:
            if v in seen:
                continue
            if v == destination:
                found.append((total + length[k], (*path, v)))
                continue
            path.append(v)
            seen.add(v)
            rec(path, seen, total + length[k])
            seen.remove(v)
            path.pop()

    rec([source], {source}, 0.0)
    found.sort()
    return [p for _, p in found]


def brute_force_exhaustive(world: World, request: Any, k: int) -> BruteResult | None:
    """Minimum arrival over the first ``k`` simple paths by length on the flyable segments,
    each with every subset of its intermediate nodes as charge-to-full stops."""
    m = Model(world, request)
    paths = simple_paths(world.network, m.src, m.dst, flyable_segments(world, request))[:k]
    best: BruteResult | None = None
    for path in paths:
        inner = range(1, len(path) - 1)
        for mask in itertools.product((False, True), repeat=len(inner)):
            stops = {p: m.full for p, s in zip(inner, mask, strict=True) if s}
            out = _simulate(m, path, stops)
            if out.delivered and (best is None or out.arrival_s < best.arrival_s):
                best = BruteResult(out.arrival_s, out.arrival_s - float(request.release_s),
                                   out.energy_j, path, stops)
    return best
