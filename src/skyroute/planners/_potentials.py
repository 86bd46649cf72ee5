"""Exact A* potentials of the compiled ``optimal`` engine for trips that need a stop.

Backward Dijkstra searches over the reversed segments of the whole network towards the
destination, on the segment prices of one payload and wind (see ``docs/optimal.md``,
"Potentials for trips that need a stop"):

* ``energy``: least energy to the destination (landing included), restricted to one battery;
* ``time``: least flight time to the destination through stations within one battery of it;
* ``charge``: least ``flight time + charging time of the energy`` to a station from which one
  battery reaches the destination, plus that last flight's least time (``B``);
* ``batteries``: the least number of full batteries to the destination (``N``).

Every quantity ignores pad waits and relaxes the battery, so none overestimates. The
Dijkstra uses an indexed binary heap on flat arrays; the reversed prices are cached in the
context per payload and wind.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from skyroute.model.evaluate import SOC_TOLERANCE, Context
from skyroute.model.request import Request

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

PARALLEL_MIN_STATIONS = 20_000
"""Below this many stations the potentials are computed on one thread."""

SHRINK = 1.0 - 1e-9
"""Every potential is multiplied by this so rounding in sums can never make it exceed the
true remaining time."""


@njit(cache=True, nogil=True)
def _sift_up(heap: np.ndarray, pos: np.ndarray, key: np.ndarray, i: int) -> None:
    node = heap[i]
    k = key[node]
    while i > 0:
        p = (i - 1) >> 1
        pn = heap[p]
        if key[pn] <= k:
            break
        heap[i] = pn
        pos[pn] = i
        i = p
    heap[i] = node
    pos[node] = i


@njit(cache=True, nogil=True)
def _sift_down(heap: np.ndarray, pos: np.ndarray, key: np.ndarray, i: int, size: int) -> None:
    node = heap[i]
    k = key[node]
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and key[heap[c + 1]] < key[heap[c]]:
            c += 1
        cn = heap[c]
        if key[cn] >= k:
            break
        heap[i] = cn
        pos[cn] = i
        i = c
    heap[i] = node
    pos[node] = i


@njit(cache=True, nogil=True)
def _pop(heap: np.ndarray, pos: np.ndarray, key: np.ndarray, size: int) -> tuple[int, int]:
    """Remove the station with the least ``key`` from the indexed heap; ``(it, new size)``."""
    v = heap[0]
    size -= 1
    pos[v] = -1
    if size > 0:
        heap[0] = heap[size]
        pos[heap[0]] = 0
        _sift_down(heap, pos, key, 0, size)
    return v, size


@njit(cache=True, nogil=True)
def _lowered(heap: np.ndarray, pos: np.ndarray, key: np.ndarray, u: int, size: int) -> int:
    """Insert ``u`` or restore the heap after its ``key`` was lowered; the new size."""
    if pos[u] < 0:
        heap[size] = u
        pos[u] = size
        size += 1
    _sift_up(heap, pos, key, pos[u])
    return size


@njit(cache=True, nogil=True)
def backward_dijkstra(
    in_ptr: np.ndarray,
    src_in: np.ndarray,
    w_in: np.ndarray,
    dist: np.ndarray,
    allowed: np.ndarray,
    limit: float,
) -> None:
    """Multi-source Dijkstra on the reversed segments, in place.

    Parameters
    ----------
    in_ptr, src_in, w_in
        ``src_in[in_ptr[v]:in_ptr[v + 1]]`` are the stations with a segment into ``v`` and
        ``w_in`` its weight (``inf`` for an unflyable segment).
    dist
        Initial distances (finite at the sources); overwritten by the least distance.
    allowed
        Stations with ``allowed == 0`` are never entered.
    limit
        Distances above this are not kept (``inf`` for none).
    """
    n = dist.shape[0]
    heap = np.empty(n, np.int64)
    pos = np.full(n, -1, np.int64)
    done = np.zeros(n, np.uint8)
    size = 0
    for v in range(n):
        if math.isfinite(dist[v]):
            size = _lowered(heap, pos, dist, v, size)
    while size > 0:
        v, size = _pop(heap, pos, dist, size)
        done[v] = 1
        d = dist[v]
        for idx in range(in_ptr[v], in_ptr[v + 1]):
            u = src_in[idx]
            if done[u] or allowed[u] == 0:
                continue
            nd = d + w_in[idx]
            if nd < dist[u] and nd <= limit:
                dist[u] = nd
                size = _lowered(heap, pos, dist, u, size)


@njit(cache=True, nogil=True)
def battery_count(
    in_ptr: np.ndarray,
    src_in: np.ndarray,
    e_in: np.ndarray,
    dst: int,
    landing_j: float,
    takeoff_j: float,
    spendable_j: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Least number of full batteries from each station to ``dst`` (0 where none does), and
    the least energy of the first of them for that number (take-off excluded) [J].

    A backward Dijkstra over labels ``(batteries, energy of the current one)`` in
    lexicographic order; a battery may be swapped at any station (a relaxation of stopping
    only at pads), so the count never exceeds that of a real walk. Each battery pays a
    take-off and a landing and spends at most ``spendable_j`` [J].
    """
    n = in_ptr.shape[0] - 1
    count = np.zeros(n, np.int64)
    used = np.full(n, np.inf)
    key = np.full(n, np.inf)
    scale = spendable_j + 1.0
    heap = np.empty(n, np.int64)
    pos = np.full(n, -1, np.int64)
    done = np.zeros(n, np.uint8)
    count[dst] = 1
    used[dst] = landing_j
    key[dst] = scale + landing_j
    size = _lowered(heap, pos, key, dst, 0)
    while size > 0:
        v, size = _pop(heap, pos, key, size)
        done[v] = 1
        c, e = count[v], used[v]
        for idx in range(in_ptr[v], in_ptr[v + 1]):
            u = src_in[idx]
            w = e_in[idx]
            if done[u] or not math.isfinite(w):
                continue
            if e + w + takeoff_j <= spendable_j:
                nc, ne = c, e + w
            elif landing_j + w + takeoff_j <= spendable_j:
                nc, ne = c + 1, landing_j + w
            else:
                continue
            nk = nc * scale + ne
            if nk < key[u]:
                key[u] = nk
                count[u] = nc
                used[u] = ne
                size = _lowered(heap, pos, key, u, size)
    return count, used


@dataclass(frozen=True, slots=True)
class ReversedPrices:
    """Segment prices in the order of the reversed adjacency (``Network.incoming``).

    Attributes
    ----------
    time_s, energy_j
        Prices in CSR order of the outgoing segments (``inf`` where infeasible) [s], [J].
    in_ptr, src_in
        Reversed adjacency: ``src_in[in_ptr[v]:in_ptr[v + 1]]`` fly into ``v``.
    time_in, energy_in
        ``time_s`` and ``energy_j`` in that order.
    charge_in
        The weight of ``B`` in that order: flight time plus charging time of the energy [s].
    """

    time_s: FloatArray
    energy_j: FloatArray
    in_ptr: IntArray
    src_in: IntArray
    time_in: FloatArray
    energy_in: FloatArray
    charge_in: FloatArray


def reversed_prices(ctx: Context, request: Request) -> ReversedPrices:
    """Whole-network prices for the request's payload and wind, and their reversed order.

    Both are cached in the context (per payload and wind state), so only the first request of
    a payload pays for pricing every segment.
    """
    key = ("optimal.reversed", float(request.payload_kg), ctx.wind.state_at(request.release_s))

    def compute() -> ReversedPrices:
        prices = ctx.prices(request.payload_kg, request.release_s)
        net, drone = ctx.network, ctx.drone
        in_ptr, order = net.incoming
        cap = drone.capacity_j
        time_in = np.ascontiguousarray(prices.time_s[order])
        energy_in = np.ascontiguousarray(prices.energy_j[order])
        per_soc = drone.charging.min_seconds_per_soc / cap
        return ReversedPrices(
            prices.time_s,
            prices.energy_j,
            in_ptr,
            np.ascontiguousarray(net.segments.src[order], dtype=np.int64),
            time_in,
            energy_in,
            time_in + energy_in * per_soc,
        )

    found: ReversedPrices = ctx.memo(key, compute)
    return found


def one_battery_energy(ctx: Context, dst: int, prices: ReversedPrices) -> FloatArray:
    """Least energy from each station to ``dst`` with its landing [J], searched only up to one
    battery above the reserve (``inf`` beyond)."""
    drone = ctx.drone
    energy = np.full(ctx.network.n_stations, np.inf)
    energy[dst] = drone.landing_j
    everywhere = np.ones(ctx.network.n_stations, dtype=np.uint8)
    limit = (1.0 - drone.reserve_fraction + SOC_TOLERANCE) * drone.capacity_j
    backward_dijkstra(prices.in_ptr, prices.src_in, prices.energy_in, energy, everywhere, limit)
    return energy


def reachable_on_one_battery(ctx: Context, src: int, energy: FloatArray) -> bool:
    """Whether some walk from ``src`` reaches the destination on the full battery it starts
    with (take-off and landing included, the reserve kept); if not, a stop is unavoidable.
    ``energy`` is :func:`one_battery_energy` of that destination."""
    drone = ctx.drone
    spend = drone.takeoff_j + energy[src]
    return bool(spend <= (1.0 - drone.reserve_fraction + SOC_TOLERANCE) * drone.capacity_j)


@dataclass(frozen=True, slots=True)
class StopPotentials:
    """Lower bounds on the remaining time from each station to one destination.

    Attributes
    ----------
    time_s
        Least flight time to the destination through stations within one battery of it
        (``inf`` elsewhere) [s].
    energy_soc
        Least energy to the destination with its landing, as a fraction of the battery
        (``inf`` beyond one battery).
    charge_s
        ``B``: least flight plus charging time to a pad station from which one full battery
        reaches the destination, plus that last flight's least time [s].
    batteries
        Least number of full batteries from the station to the destination.
    first_battery_j
        With that number, the least energy the first of them spends, take-off excluded [J].
    """

    time_s: FloatArray
    energy_soc: FloatArray
    charge_s: FloatArray
    batteries: IntArray
    first_battery_j: FloatArray


def stop_potentials(
    ctx: Context,
    request: Request,
    dst: int,
    prices: ReversedPrices,
    threads: int = 1,
    energy: FloatArray | None = None,
) -> StopPotentials:
    """The backward searches of the module docstring, for charging to full.

    ``charge_s`` bounds the time after the next stop; the engine combines it with the charge
    that stop needs (see ``docs/optimal.md``). With ``threads > 1`` and at least
    ``PARALLEL_MIN_STATIONS`` stations, the two whole-network searches (``charge`` and the
    battery count) run on that many threads (the results do not depend on it). ``energy``:
    :func:`one_battery_energy` of ``dst`` if already computed.
    """
    net, drone = ctx.network, ctx.drone
    cap, reserve = drone.capacity_j, drone.reserve_fraction
    full = drone.charging.full_soc
    n = net.n_stations
    everywhere = np.ones(n, dtype=np.uint8)
    if energy is None:
        energy = one_battery_energy(ctx, dst, prices)
    time = np.full(n, np.inf)
    time[dst] = 0.0
    near = np.isfinite(energy).astype(np.uint8)
    backward_dijkstra(prices.in_ptr, prices.src_in, prices.time_in, time, near, np.inf)
    one_battery = (drone.takeoff_j + energy) / cap <= full - reserve + SOC_TOLERANCE
    last = np.where((net.pads > 0) & one_battery, time, np.inf)
    last[dst] = np.inf
    charge = last.copy()
    counted: list[tuple[IntArray, FloatArray]] = []
    # Two independent whole-network searches; the kernels release the GIL, so on a large
    # network they run on separate cores (below PARALLEL_MIN_STATIONS threads cost more than
    # they save).
    searches: list[Callable[[], object]] = [
        lambda: backward_dijkstra(
            prices.in_ptr, prices.src_in, prices.charge_in, charge, everywhere, np.inf
        ),
        lambda: counted.append(
            battery_count(
                prices.in_ptr,
                prices.src_in,
                prices.energy_in,
                dst,
                drone.landing_j,
                drone.takeoff_j,
                (full - reserve) * cap * (1.0 + 1e-9) + SOC_TOLERANCE * cap,
            )
        ),
    ]
    threads = min(threads, len(searches)) if n >= PARALLEL_MIN_STATIONS else 1
    if threads > 1:
        with ThreadPoolExecutor(max_workers=threads) as pool:
            for future in [pool.submit(run) for run in searches]:
                future.result()
    else:
        for run in searches:
            run()
    batteries, first = counted[0]
    return StopPotentials(
        time * SHRINK,
        energy / cap * SHRINK,
        charge * SHRINK,
        batteries,
        first,
    )
