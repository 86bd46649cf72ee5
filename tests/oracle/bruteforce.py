"""A readable simulator and brute-force enumerators, written from docs/model.md alone.

Nothing here uses ``skyroute.model.evaluate`` or ``skyroute.planners``; only the shared low-level
pieces (network arrays, the drone's parameters, charging and wind models, and the raw busy
intervals of the pad calendar). Segments of Liu-model drones are priced with the equations of
``oracle/physics.py`` (written out in scalar math, not the library's pricing); other energy
models with their own :func:`skyroute.model.pricing.price_segments`.

Semantics implemented (docs/model.md):

* a request starts at its release time at its source, landed, with SoC = 1;
* a leg is priced with the wind in force at its departure time; it costs the drone's
  ``takeoff_j`` when it departs landed (the source or a stop) and ``landing_j`` when it ends in
  a landing (a stop or the destination); flying through a node costs neither;
* on arrival at every node SoC must be >= ``reserve_fraction`` - 1e-9 (``battery depletion``);
* a stop lands, waits for the earliest start ``t' >= arrival`` at which some pad is free over
  ``[t', t' + c)`` (half-open busy intervals, ties to the lowest pad) and charges for
  ``c = charge_time_s(soc, min(max(target, soc), full_soc))``; waiting is landed and free;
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

from oracle.physics import liu_coefficients, price_leg
from skyroute.model.charging import ExponentialCharging, LinearCharging
from skyroute.model.pricing import price_segments
from skyroute.model.wind import ConstantWind, WindSeries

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


def earliest_pad_start(calendar: Any, station: int, t_s: float,
                       charge_s: float) -> tuple[float, int]:
    """Earliest ``t' >= t_s`` at which some pad is free over ``[t', t' + charge_s)``.

    Written independently of :mod:`skyroute.model.pads`: the earliest feasible start on one pad is
    either ``t_s`` itself or the end of one of its reservations (moving a feasible start
    earlier keeps it feasible until it hits ``t_s`` or a reservation's end), so every such
    candidate is tried in increasing order against every interval. Ties go to the lowest pad.
    Returns ``(inf, -1)`` for a station without pads.
    """
    best, best_pad = math.inf, -1
    for pad in range(calendar.pad_count(station)):
        starts, ends = calendar.busy(station, pad)
        intervals = list(zip(starts, ends, strict=True))
        candidates = [t_s, *sorted(e for e in ends if e > t_s)]
        for cand in candidates:
            if all(not (s < cand + charge_s and e > cand) for s, e in intervals):
                break
        else:  # pragma: no cover - the last end always fits
            raise AssertionError("no start found")
        if cand < best:
            best, best_pad = cand, pad
    return best, best_pad


def _wind_states(wind: Any) -> list[tuple[float, float]] | None:
    """Every (speed, from_deg) the wind can take, or None if unknown."""
    if isinstance(wind, ConstantWind):
        return [(wind.speed_mps, wind.from_deg)]
    if isinstance(wind, WindSeries):
        return list(zip(wind.speeds_mps, wind.from_degs, strict=True))
    return None


def _charge_rate_s(charging: Any) -> float:
    """A constant r with ``charge_time(a, b) >= r (b - a)``, 0 if unknown (for lower bounds)."""
    if isinstance(charging, LinearCharging):
        return charging.full_charge_s
    if isinstance(charging, ExponentialCharging):
        # -tau ln((1-b)/(1-a)) = tau * integral_a^b ds/(1-s) >= tau (b - a)
        return charging.tau_s
    return 0.0


class Model:
    """The model of docs/model.md for one (network, drone, wind, calendar, request)."""

    def __init__(self, net: Any, drone: Any, wind: Any, calendar: Any, request: Any) -> None:
        self.net = net
        self.drone = drone
        self.wind = wind
        self.calendar = calendar
        self.request = request
        self.payload = float(request.payload_kg)
        self.src = net.index(request.source)
        self.dst = net.index(request.destination)
        self.cap = drone.capacity_j
        self.reserve = drone.reserve_fraction
        self.full = drone.charging.full_soc
        self.seg_src = [int(s) for s in net.segments.src]
        self.seg_dst = [int(d) for d in net.segments.dst]
        self.seg_of = {(u, v): k for k, (u, v) in enumerate(zip(self.seg_src, self.seg_dst,
                                                              strict=True))}
        self.out: list[list[int]] = [[] for _ in range(net.n_stations)]
        for k, u in enumerate(self.seg_src):
            self.out[u].append(k)
        self.pads = [int(p) for p in net.pads]
        self._cache: dict[tuple[float, float], tuple[list[float], list[float]]] = {}

    # ------------------------------------------------------------------ physics
    def prices(self, speed: float, from_deg: float) -> tuple[list[float], list[float]]:
        """(time_s, energy_j) of every segment under one wind (cruise + climb energy)."""
        key = (float(speed), float(from_deg))
        if key not in self._cache:
            seg = self.net.segments
            if liu_coefficients(self.drone) is None:
                # another energy model: its own pricing (checked in its own tests)
                p = price_segments(self.drone, self.net.length_m, seg.heading_rad, seg.climb_m,
                                   self.payload, key[0], key[1])
                self._cache[key] = ([float(x) for x in p.time_s], [float(x) for x in p.energy_j])
            else:
                # the Liu model: the equations as physics.py writes them out, segment by segment
                times, energies = [], []
                for length, heading, climb in zip(self.net.length_m, seg.heading_rad,
                                                  seg.climb_m, strict=True):
                    priced = price_leg(self.drone, float(length), float(heading), float(climb),
                                       self.payload, key[0], key[1])
                    times.append(math.inf if priced is None else priced[0])
                    energies.append(math.inf if priced is None else priced[1])
                self._cache[key] = (times, energies)
        return self._cache[key]

    def prices_at(self, t_s: float) -> tuple[list[float], list[float]]:
        """Segment prices with the wind in force at ``t_s``."""
        speed, from_deg = self.wind.at(t_s)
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
        charge_s = self.drone.charging.charge_time_s(soc, soc_to)
        if charge_s <= 0.0:
            # Nothing to charge: no pad is taken, the drone lands and takes off again.
            return arrive_s, soc
        start, _pad = earliest_pad_start(self.calendar, v, arrive_s, charge_s)
        return start + charge_s, max(soc, soc_to)

    # ------------------------------------------------------------ lower bounds
    def lower_bounds(self) -> tuple[list[int], list[float], list[float]]:
        """Per station: fewest legs, least flight time and least cruise energy to the
        destination (over every wind state; time/energy 0 when the states are unknown)."""
        n = self.net.n_stations
        states = _wind_states(self.wind)
        m = len(self.seg_src)
        if states is None:
            min_t = [0.0] * m
            min_e = [0.0] * m
        else:
            priced = [self.prices(s, d) for s, d in states]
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


def simulate(net: Any, drone: Any, wind: Any, calendar: Any, request: Any,
             route: Sequence[int], stops: Mapping[int, float] | None) -> Outcome:
    """Fly ``route`` (station indices; repeats allowed) stopping at the positions in ``stops``
    (route position -> target SoC). Returns ``(delivered, arrival_s, energy_j, reason)``;
    arrival and energy are ``inf`` when not delivered."""
    return _simulate(Model(net, drone, wind, calendar, request), route, stops or {})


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


def brute_force_optimal(net: Any, drone: Any, wind: Any, calendar: Any, request: Any,
                        max_legs: int, charging: Literal["full", "partial"] = "full",
                        grid: float = 0.01, prune: bool = True,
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
    m = Model(net, drone, wind, calendar, request)
    hops, tdist, edist = m.lower_bounds()
    rate = _charge_rate_s(drone.charging)
    takeoff, landing = drone.takeoff_j, drone.landing_j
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
        coarse = brute_force_optimal(net, drone, wind, calendar, request, max_legs, charging,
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


def all_walks(net: Any, source: int, destination: int, max_legs: int) -> Iterator[tuple[int, ...]]:
    """Every walk source -> destination of at most ``max_legs`` legs that ends at its first
    arrival at the destination (plain DFS, no pruning)."""
    src = [int(s) for s in net.segments.src]
    dst = [int(d) for d in net.segments.dst]
    out: list[list[int]] = [[] for _ in range(net.n_stations)]
    for u, v in zip(src, dst, strict=True):
        out[u].append(v)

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


def brute_force_optimal_naive(net: Any, drone: Any, wind: Any, calendar: Any, request: Any,
                              max_legs: int) -> BruteResult | None:
    """Charge-to-full optimum by listing every walk and every stop subset and calling
    :func:`simulate` on each (no pruning at all; for checking the enumerator on tiny cases)."""
    m = Model(net, drone, wind, calendar, request)
    best: BruteResult | None = None
    for walk in all_walks(net, m.src, m.dst, max_legs):
        inner = range(1, len(walk) - 1)
        for mask in itertools.product((False, True), repeat=len(inner)):
            stops = {p: m.full for p, s in zip(inner, mask, strict=True) if s}
            out = _simulate(m, walk, stops)
            if out.delivered and (best is None or out.arrival_s < best.arrival_s):
                best = BruteResult(out.arrival_s, out.arrival_s - float(request.release_s),
                                   out.energy_j, walk, stops)
    return best


# ----------------------------------------------------------- exhaustive (paths)
def flyable_segments(net: Any, drone: Any, wind: Any, request: Any,
                     t_s: float | None = None) -> list[bool]:
    """Segments whose energy with one take-off and one landing fits the usable battery
    (priced with the wind at ``t_s``, default the release time)."""
    m = Model(net, drone, wind, None, request)
    _time, energy = m.prices_at(float(request.release_s) if t_s is None else t_s)
    usable = drone.capacity_j * (1.0 - drone.reserve_fraction)
    return [math.isfinite(e) and e + drone.takeoff_j + drone.landing_j <= usable for e in energy]


def simple_paths(net: Any, source: int, destination: int,
                 allowed: Sequence[bool] | None = None) -> list[tuple[int, ...]]:
    """All simple paths source -> destination over the allowed segments, sorted by flown
    length, ties by the station sequence."""
    length = [float(x) for x in net.length_m]
    out: list[list[tuple[int, int]]] = [[] for _ in range(net.n_stations)]
    for k, (u, v) in enumerate(zip(net.segments.src, net.segments.dst, strict=True)):
        if allowed is None or allowed[k]:
            out[int(u)].append((int(v), k))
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


def brute_force_exhaustive(net: Any, drone: Any, wind: Any, calendar: Any, request: Any,
                           k: int) -> BruteResult | None:
    """Minimum arrival over the first ``k`` simple paths by length on the flyable segments,
    each with every subset of its intermediate nodes as charge-to-full stops."""
    m = Model(net, drone, wind, calendar, request)
    paths = simple_paths(net, m.src, m.dst, flyable_segments(net, drone, wind, request))[:k]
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
