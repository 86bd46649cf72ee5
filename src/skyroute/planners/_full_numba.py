"""Compiled search of the ``optimal`` planner for charging to full when a stop is unavoidable.

The label-setting A* of :mod:`skyroute.planners.optimal` specialised to ``charging="full"``
(``docs/optimal.md``): every stop ends full, so a station keeps a single stop label (the
earliest departure); airborne labels are points ``(time, SoC)`` kept per station as a Pareto
front sorted by time (binary search instead of a scan); labels are keyed by the exact
potentials of :mod:`skyroute.planners._potentials`; labels whose key cannot beat the best
goal found are never queued. Segment prices are those of the whole network for one payload
and wind.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numba import njit

from skyroute.model.charging import LinearCharging
from skyroute.model.evaluate import SOC_TOLERANCE, Context
from skyroute.model.request import Request
from skyroute.planners._bounds import EPS_S, EPS_T, SearchBudgetExceeded, grow_labels
from skyroute.planners._pad_kernels import earliest_start, flatten
from skyroute.planners._potentials import reversed_prices, stop_potentials

LANDED, STOP, GOAL, DEAD = 1, 2, 4, 8
C_CAP, C_RESERVE, C_TAKEOFF, C_LANDING, C_FULL, C_SEC_PER_SOC, C_SOC_TOL = range(7)
P_TIME, P_ENERGY, P_CHARGE, P_BATTERIES, P_FIRST_J = range(5)


@njit(cache=True)
def _grow_pool(pool: np.ndarray, need: int) -> np.ndarray:
    size = pool.shape[0]
    while size < need:
        size *= 2
    out = np.empty(size, np.int64)
    out[: pool.shape[0]] = pool
    return out


@njit(cache=True)
def _key(v: int, t: float, s: float, landed: bool, c: np.ndarray, pot: np.ndarray) -> float:
    """``t`` plus a lower bound on the rest of the trip from ``(v, t, s)`` (docs/optimal.md).

    ``c`` holds the constants ``C_*``, ``pot[v]`` the potentials ``P_*`` of station ``v``.
    """
    cap, reserve, takeoff_j, landing_j = c[C_CAP], c[C_RESERVE], c[C_TAKEOFF], c[C_LANDING]
    full_soc, sec_per_soc, soc_tol = c[C_FULL], c[C_SEC_PER_SOC], c[C_SOC_TOL]
    tk = takeoff_j / cap if landed else 0.0
    direct = np.inf
    if s - tk - pot[v, P_ENERGY] >= reserve - soc_tol:
        direct = pot[v, P_TIME]
    # at least one more stop: its charge to full, then B from there
    first = full_soc - s + tk + landing_j / cap
    via_b = sec_per_soc * first + pot[v, P_CHARGE]
    if s - tk <= full_soc - takeoff_j / cap:
        # no more charge than a full landed battery: at least batteries - 1 stops, one
        # more if this charge cannot even fly the least first battery
        more = pot[v, P_BATTERIES] - 2.0
        if (s - reserve + soc_tol - tk) * cap < pot[v, P_FIRST_J] * (1.0 - 1e-9):
            more += 1.0
        via_b += sec_per_soc * (takeoff_j + landing_j) / cap * max(0.0, more)
    bound: float = min(direct, via_b)
    return t + bound


@njit(cache=True)
def search_full(
    indptr: np.ndarray,
    seg_dst: np.ndarray,
    time_s: np.ndarray,
    energy_j: np.ndarray,
    pads: np.ndarray,
    pad_base: np.ndarray,
    iv_ptr: np.ndarray,
    iv_start: np.ndarray,
    iv_end: np.ndarray,
    src: int,
    dst: int,
    release: float,
    c: np.ndarray,
    exp_tau: float,
    pot: np.ndarray,
    max_expansions: int,
) -> tuple[int, np.ndarray, np.ndarray, int]:
    """Returns (goal label or -1 / -2 over budget, labels' (time, SoC), labels' (node,
    parent, segment, flags), expansions)."""
    n = pads.shape[0]
    cap, reserve, takeoff_j, landing_j = c[C_CAP], c[C_RESERVE], c[C_TAKEOFF], c[C_LANDING]
    full_soc, sec_per_soc, soc_tol = c[C_FULL], c[C_SEC_PER_SOC], c[C_SOC_TOL]
    lf = np.empty((1024, 2))
    li = np.empty((1024, 4), dtype=np.int64)
    # the start label: full battery (SoC 1), landed
    lf[0, 0] = release
    lf[0, 1] = 1.0
    li[0, 0] = src
    li[0, 1] = -1
    li[0, 2] = -1
    li[0, 3] = LANDED
    count = 1
    stop_t = np.full(n, np.inf)
    stop_id = np.full(n, -1, np.int64)
    stop_t[src] = release  # the start label dominates any stop at the source
    stop_id[src] = 0
    front_base = np.full(n, -1, np.int64)
    front_len = np.zeros(n, np.int64)
    front_cap = np.zeros(n, np.int64)
    pool = np.empty(4096, np.int64)
    pool_top = 0
    best_goal = np.inf
    heap = [(0.0, 0)]
    heap.pop()
    heapq.heappush(heap, (release, 0))
    expanded = 0
    while len(heap) > 0:
        _, cur = heapq.heappop(heap)
        flags = li[cur, 3]
        if flags & DEAD:
            continue
        if flags & GOAL:
            return cur, lf[:count], li[:count], expanded
        expanded += 1
        if max_expansions >= 0 and expanded > max_expansions:
            return -2, lf[:count], li[:count], expanded
        u = li[cur, 0]
        t, s = lf[cur, 0], lf[cur, 1]
        landed = (flags & LANDED) != 0
        for k in range(indptr[u], indptr[u + 1]):
            base = energy_j[k]
            if not math.isfinite(base):
                continue
            if landed:
                base += takeoff_j
            sa = s - base / cap  # SoC on arrival, flying on
            if sa < reserve - soc_tol:
                continue
            v = seg_dst[k]
            a = t + time_s[k]
            sl = sa - landing_j / cap  # SoC on arrival, landing
            new_t = 0.0
            new_s = 0.0
            new_flags = -1
            if v == dst:
                if sl >= reserve - soc_tol and a < best_goal:
                    best_goal = a
                    new_t, new_s, new_flags = a, sl, LANDED | GOAL
            else:
                if pads[v] >= 1 and sl >= reserve - soc_tol:
                    # land and charge to full at the earliest pad that takes the whole charge
                    if exp_tau > 0.0:
                        duration = (
                            0.0
                            if sl >= full_soc
                            else -exp_tau * math.log((1.0 - full_soc) / (1.0 - sl))
                        )
                    else:
                        duration = max(full_soc - sl, 0.0) * sec_per_soc
                    if a + duration < stop_t[v] - EPS_T:
                        start = a
                        if duration > 0.0:
                            start = earliest_start(
                                pad_base[v],
                                pad_base[v] + pads[v],
                                iv_ptr,
                                iv_start,
                                iv_end,
                                a,
                                duration,
                            )
                        dep = start + duration
                        if dep < stop_t[v] - EPS_T:
                            key = _key(v, dep, full_soc, True, c, pot)
                            if key < best_goal:
                                old = stop_id[v]
                                if old >= 0:
                                    li[old, 3] |= DEAD
                                if count == lf.shape[0]:
                                    lf, li = grow_labels(lf, li)
                                lf[count, 0] = dep
                                lf[count, 1] = full_soc
                                li[count, 0] = v
                                li[count, 1] = cur
                                li[count, 2] = k
                                li[count, 3] = LANDED | STOP
                                stop_t[v] = dep
                                stop_id[v] = count
                                heapq.heappush(heap, (key, count))
                                count += 1
                # fly on through v: a point on v's Pareto front of (time, SoC)
                key = _key(v, a, sa, False, c, pot)
                if key >= best_goal:
                    continue
                fb = front_base[v]
                ln = front_len[v]
                # i: number of front labels with time <= a + EPS_T
                lo, hi = 0, ln
                while lo < hi:
                    mid = (lo + hi) >> 1
                    if lf[pool[fb + mid], 0] <= a + EPS_T:
                        lo = mid + 1
                    else:
                        hi = mid
                if lo > 0 and lf[pool[fb + lo - 1], 1] >= sa - EPS_S:
                    continue  # an earlier label is at least as full
                # j0: first label with time >= a - EPS_T; kill the run it dominates
                lo2, hi2 = 0, lo
                while lo2 < hi2:
                    mid = (lo2 + hi2) >> 1
                    if lf[pool[fb + mid], 0] < a - EPS_T:
                        lo2 = mid + 1
                    else:
                        hi2 = mid
                j0 = lo2
                j1 = j0
                while j1 < ln and lf[pool[fb + j1], 1] <= sa + EPS_S:
                    li[pool[fb + j1], 3] |= DEAD
                    j1 += 1
                new_len = ln - (j1 - j0) + 1
                if new_len > front_cap[v]:
                    ncap = max(4, 2 * front_cap[v])
                    if pool_top + ncap > pool.shape[0]:
                        pool = _grow_pool(pool, pool_top + ncap)
                    nb = pool_top
                    pool_top += ncap
                    for q in range(j0):
                        pool[nb + q] = pool[fb + q]
                    for q in range(j1, ln):
                        pool[nb + q - j1 + j0 + 1] = pool[fb + q]
                    front_base[v] = nb
                    front_cap[v] = ncap
                    fb = nb
                elif j1 != j0 + 1:
                    if j1 > j0 + 1:  # shift the tail left
                        for q in range(j1, ln):
                            pool[fb + q - j1 + j0 + 1] = pool[fb + q]
                    else:  # j1 == j0: shift the tail right by one
                        for q in range(ln - 1, j0 - 1, -1):
                            pool[fb + q + 1] = pool[fb + q]
                front_len[v] = new_len
                if count == lf.shape[0]:
                    lf, li = grow_labels(lf, li)
                pool[fb + j0] = count
                lf[count, 0] = a
                lf[count, 1] = sa
                li[count, 0] = v
                li[count, 1] = cur
                li[count, 2] = k
                li[count, 3] = 0
                heapq.heappush(heap, (key, count))
                count += 1
                continue
            if new_flags >= 0:
                if count == lf.shape[0]:
                    lf, li = grow_labels(lf, li)
                lf[count, 0] = new_t
                lf[count, 1] = new_s
                li[count, 0] = v
                li[count, 1] = cur
                li[count, 2] = k
                li[count, 3] = new_flags
                heapq.heappush(heap, (new_t, count))
                count += 1
    return -1, lf[:count], li[:count], expanded


def search(
    ctx: Context,
    request: Request,
    src: int,
    dst: int,
    max_expansions: int | None = None,
    threads: int = 1,
    energy: np.ndarray | None = None,
) -> tuple[list[int], dict[int, float], float] | None:
    """Run the compiled search; ``(route, stops, label arrival time)`` or None.

    ``threads`` and ``energy`` are passed to the potentials (``_potentials.stop_potentials``).
    """
    net, drone = ctx.network, ctx.drone
    seg = net.segments
    prices = reversed_prices(ctx, request)
    pot = stop_potentials(ctx, request, dst, prices, threads, energy)
    pad_base, iv_ptr, iv_start, iv_end = flatten(ctx.pads)
    ch = drone.charging
    exp_tau = 0.0 if isinstance(ch, LinearCharging) else ch.min_seconds_per_soc
    goal, lf, li, _ = search_full(
        seg.indptr,
        seg.dst,
        prices.time_s,
        prices.energy_j,
        net.pads,
        pad_base,
        iv_ptr,
        iv_start,
        iv_end,
        src,
        dst,
        float(request.release_s),
        np.array(
            [
                drone.capacity_j,
                drone.reserve_fraction,
                drone.takeoff_j,
                drone.landing_j,
                ch.full_soc,
                ch.min_seconds_per_soc,
                SOC_TOLERANCE,
            ]
        ),
        exp_tau,
        np.column_stack(
            [
                pot.time_s,
                pot.energy_soc,
                pot.charge_s,
                pot.batteries.astype(np.float64),
                pot.first_battery_j,
            ]
        ),
        -1 if max_expansions is None else int(max_expansions),
    )
    if goal == -2:
        raise SearchBudgetExceeded(int(max_expansions or 0))
    if goal < 0:
        return None
    chain: list[int] = []
    lab = int(goal)
    while lab >= 0:
        chain.append(lab)
        lab = int(li[lab, 1])
    chain.reverse()
    route = [int(li[chain[0], 0])]
    stops: dict[int, float] = {}
    for lab in chain[1:]:
        route.append(int(li[lab, 0]))
        if li[lab, 3] & STOP:
            stops[len(route) - 1] = ch.full_soc
    return route, stops, float(lf[goal, 0])
