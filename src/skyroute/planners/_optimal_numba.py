"""Compiled engine of the ``optimal`` planner (numba).

The same label-setting A* as :func:`skyroute.planners.optimal.search_python`, on flat arrays:
segments in CSR order, the pad calendar flattened per pad, labels in growable arrays and a
binary heap. Segment prices and the A* bounds are computed lazily, only for the segments and
stations the search touches, with the Liu power model inlined; for any other energy model the
whole network is priced once per payload and wind by the model itself (numpy) and passed in.
The compiled code is cached on disk (``cache=True``); the first call in a fresh environment
compiles it (a few seconds), see :func:`warm_up`.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numba import njit

from skyroute.model.charging import LinearCharging
from skyroute.model.evaluate import SOC_TOLERANCE, Context
from skyroute.model.request import Request
from skyroute.planners._bounds import (
    EPS_S,
    EPS_T,
    GAP_MARGIN_S,
    Charging,
    SearchBudgetExceeded,
    grow_labels,
    least_energy_per_metre,
)
from skyroute.planners._lazy_prices import backward_bounds, lazy_params, price_segment
from skyroute.planners._pad_kernels import earliest_start, earliest_starts, flatten
from skyroute.planners._potentials import (
    one_battery_energy,
    reachable_on_one_battery,
    reversed_prices,
)

LANDED, STOP, GOAL, DEAD = 1, 2, 4, 8
SPECIALISED_MIN_STATIONS = 2000
"""From this many stations on, trips that need a stop with charging to full use the search
specialised to it (:mod:`skyroute.planners._full_numba`); below, its fixed cost per request
(about 0.1 ms of array set-up around its potentials) exceeds what it saves."""
PROBE_NEED = 0.7
"""Trips whose straight line needs more than this share of the usable battery (but no more than
all of it) are checked for a walk of one battery before the general search is chosen; without
the check such a trip that does need a stop takes the general search, whose straight-line
bounds know nothing of stops (hundreds of milliseconds at 100,000 stations, against about one
hundred for the specialised search)."""
F_T0, F_S0, F_T1, F_ARR = 0, 1, 2, 3
I_NODE, I_PARENT, I_SEG, I_FLAGS, I_NEXT = 0, 1, 2, 3, 4


@njit(cache=True)
def _dominates(
    a_landed: bool,
    at0: float,
    as0: float,
    at1: float,
    b_landed: bool,
    bt0: float,
    bs0: float,
    bt1: float,
    rate: float,
) -> bool:
    """Label A does everything label B can, no later, with as much charge (see optimal.py)."""
    if a_landed and not b_landed:
        return False
    if bt0 < at0 - EPS_T:
        return False
    a_max = as0 + (at1 - at0) * rate if at1 > at0 else as0
    b_max = bs0 + (bt1 - bt0) * rate if bt1 > bt0 else bs0
    if b_max > a_max + EPS_S:
        return False
    if bt0 > at1:
        return True
    a_at = as0 + (bt0 - at0) * rate if at1 > at0 else as0
    return bs0 <= a_at + EPS_S


@njit(cache=True)
def _search(
    indptr: np.ndarray,
    seg_dst: np.ndarray,
    geo_len: np.ndarray,
    heading: np.ndarray,
    climb: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    pads: np.ndarray,
    pad_base: np.ndarray,
    iv_ptr: np.ndarray,
    iv_start: np.ndarray,
    iv_end: np.ndarray,
    time_s: np.ndarray,
    energy_j: np.ndarray,
    priced: np.ndarray,
    params: np.ndarray,
    lazy: bool,
    src: int,
    dst: int,
    release: float,
    cap: float,
    reserve: float,
    takeoff_j: float,
    landing_j: float,
    full_soc: float,
    sec_per_soc: float,
    exp_tau: float,
    partial: bool,
    per_m_lb: float,
    lb_t: np.ndarray,
    lb_e: np.ndarray,
    soc_tol: float,
    max_expansions: int,
) -> tuple[int, np.ndarray, np.ndarray, int]:
    """Returns (goal index or -1, float label array, int label array, expansions)."""
    n = x.shape[0]
    scale, policy, speed, wind, theta = params[0], params[1], params[2], params[3], params[4]
    rate = 1.0 / sec_per_soc
    head = np.full(n + 1, -1, dtype=np.int64)
    lf = np.empty((1024, 4))
    li = np.empty((1024, 5), dtype=np.int64)
    count = 0
    heap = [(0.0, 0)]
    heap.pop()
    gaps = np.empty((64, 4))
    expanded = 0

    # the start label
    lf[0, F_T0] = release
    lf[0, F_S0] = 1.0
    lf[0, F_T1] = release
    lf[0, F_ARR] = np.nan
    li[0, I_NODE] = src
    li[0, I_PARENT] = -1
    li[0, I_SEG] = -1
    li[0, I_FLAGS] = LANDED
    li[0, I_NEXT] = -1
    head[src] = 0
    count = 1
    heapq.heappush(heap, (release, 0))

    while len(heap) > 0:
        _, cur = heapq.heappop(heap)
        flags = li[cur, I_FLAGS]
        if flags & DEAD:
            continue
        if flags & GOAL:
            return cur, lf[:count], li[:count], expanded
        expanded += 1
        if max_expansions >= 0 and expanded > max_expansions:
            return -2, lf[:count], li[:count], expanded
        u = li[cur, I_NODE]
        t0, s0, t1 = lf[cur, F_T0], lf[cur, F_S0], lf[cur, F_T1]
        landed = (flags & LANDED) != 0
        for k in range(indptr[u], indptr[u + 1]):
            if lazy and priced[k] == 0:
                price_segment(k, geo_len, heading, climb, params, time_s, energy_j, priced)
            base = energy_j[k]
            if not math.isfinite(base):
                continue
            dt = time_s[k]
            v = seg_dst[k]
            if landed:
                base += takeoff_j
            for lands_i in range(2):
                lands = lands_i == 1
                if v == dst and not lands:
                    continue
                if lands and v != dst and pads[v] < 1:
                    continue
                e = (base + (landing_j if lands else 0.0)) / cap
                short = reserve + e - s0
                if short <= soc_tol:
                    dep = t0
                elif t1 > t0:
                    dep = t0 + short / rate
                    if dep > t1 + EPS_T:
                        continue
                    dep = min(dep, t1)
                else:
                    continue
                a0 = dep + dt
                soc_dep = s0 + (dep - t0) * rate if t1 > t0 else s0
                sa0 = soc_dep - e
                a1 = t1 + dt
                # candidate labels: (t0, s0, t1, arrive, flags)
                n_new = 0
                if v == dst:
                    gaps[0, 0] = a0
                    gaps[0, 1] = a0
                    gaps[0, 2] = a0
                    gaps[0, 3] = sa0
                    n_new = 1
                    new_flags = LANDED | GOAL
                elif not lands:
                    gaps[0, 0] = a0
                    gaps[0, 1] = a1
                    gaps[0, 2] = np.nan
                    gaps[0, 3] = sa0
                    n_new = 1
                    new_flags = 0
                elif not partial:
                    if exp_tau > 0.0:
                        duration = (
                            0.0
                            if sa0 >= full_soc
                            else -exp_tau * math.log((1.0 - full_soc) / (1.0 - sa0))
                        )
                    else:
                        duration = max(full_soc - sa0, 0.0) * sec_per_soc
                    if duration > 0.0:
                        start = earliest_start(
                            pad_base[v],
                            pad_base[v] + pads[v],
                            iv_ptr,
                            iv_start,
                            iv_end,
                            a0,
                            duration,
                        )
                    else:
                        start = a0
                    gaps[0, 0] = start + duration
                    gaps[0, 1] = start + duration
                    gaps[0, 2] = a0
                    gaps[0, 3] = full_soc
                    n_new = 1
                    new_flags = LANDED | STOP
                else:
                    new_flags = LANDED | STOP
                    for slot in range(pad_base[v], pad_base[v] + pads[v]):
                        lo, hi = iv_ptr[slot], iv_ptr[slot + 1]
                        j = lo + np.searchsorted(iv_end[lo:hi], a0, side="right")
                        prev_end = iv_end[j - 1] if j > lo else -np.inf
                        while True:
                            ge = iv_start[j] if j < hi else np.inf
                            gs = prev_end
                            if ge > a0 and ge > gs:
                                if max(a0, gs) <= a1:
                                    arrive = max(a0, gs)
                                    begin = arrive
                                else:
                                    arrive = a1
                                    begin = gs
                                soc = sa0 + (arrive - a0) * rate
                                end = min(ge - GAP_MARGIN_S, begin + (full_soc - soc) / rate)
                                if end >= begin:
                                    if n_new == gaps.shape[0]:
                                        g2 = np.empty((2 * n_new, 4))
                                        g2[:n_new] = gaps
                                        gaps = g2
                                    gaps[n_new, 0] = begin
                                    gaps[n_new, 1] = end
                                    gaps[n_new, 2] = arrive
                                    gaps[n_new, 3] = soc
                                    n_new += 1
                                    if soc + (end - begin) * rate >= full_soc - EPS_S:
                                        break
                            if j >= hi:
                                break
                            prev_end = iv_end[j]
                            j += 1
                if n_new > 1:
                    order = np.argsort(gaps[:n_new, 0], kind="mergesort")
                    sorted_gaps = gaps[:n_new][order].copy()
                    gaps[:n_new] = sorted_gaps
                first_full = np.inf
                bucket = n if v == dst else v
                for g in range(n_new):
                    nt0, nt1, narr, ns0 = gaps[g, 0], gaps[g, 1], gaps[g, 2], gaps[g, 3]
                    if new_flags == 0:
                        narr = np.nan
                    if (new_flags & STOP) and partial:
                        if nt0 >= first_full:
                            break
                        if ns0 + (nt1 - nt0) * rate >= full_soc - EPS_S:
                            first_full = min(first_full, nt1)
                    n_landed = (new_flags & LANDED) != 0
                    # key: t0 + admissible bound
                    if new_flags & GOAL:
                        key = nt0
                    else:
                        if math.isnan(lb_t[v]):
                            dx = (x[dst] - x[v]) * scale
                            dy = (y[dst] - y[v]) * scale
                            dist = math.hypot(dx, dy)
                            if policy == 0.0:
                                lbt = dist / speed
                            else:
                                alpha = theta - math.atan2(dy, dx)
                                along = wind * math.cos(alpha)
                                cross = wind * math.sin(alpha)
                                disc = speed * speed - cross * cross
                                vg = along + math.sqrt(max(disc, 0.0))
                                lbt = dist / vg if (disc > 0.0 and vg > 0.0) else np.inf
                                if dist == 0.0:
                                    lbt = 0.0
                            lb_t[v] = lbt * (1.0 - 1e-9)
                            lb_e[v] = (dist * per_m_lb + landing_j) / cap
                        need = lb_e[v] + (takeoff_j / cap if n_landed else 0.0)
                        shortfall = need - (ns0 - reserve)
                        if shortfall > 0 and not partial:
                            shortfall = max(shortfall, full_soc - ns0)
                        key = nt0 + lb_t[v] + (shortfall * sec_per_soc if shortfall > 0 else 0.0)
                    if not math.isfinite(key):
                        continue
                    # dominance against the bucket; dead labels are unlinked on the way
                    dominated = False
                    prev = -1
                    j = head[bucket]
                    while j >= 0:
                        nxt = li[j, I_NEXT]
                        of = li[j, I_FLAGS]
                        if of & DEAD:
                            if prev < 0:
                                head[bucket] = nxt
                            else:
                                li[prev, I_NEXT] = nxt
                            j = nxt
                            continue
                        if _dominates(
                            (of & LANDED) != 0,
                            lf[j, F_T0],
                            lf[j, F_S0],
                            lf[j, F_T1],
                            n_landed,
                            nt0,
                            ns0,
                            nt1,
                            rate,
                        ):
                            dominated = True
                            break
                        prev = int(j)
                        j = nxt
                    if dominated:
                        continue
                    prev = -1
                    j = head[bucket]
                    while j >= 0:
                        nxt = li[j, I_NEXT]
                        of = li[j, I_FLAGS]
                        if _dominates(
                            n_landed,
                            nt0,
                            ns0,
                            nt1,
                            (of & LANDED) != 0,
                            lf[j, F_T0],
                            lf[j, F_S0],
                            lf[j, F_T1],
                            rate,
                        ):
                            li[j, I_FLAGS] = of | DEAD
                            if prev < 0:
                                head[bucket] = nxt
                            else:
                                li[prev, I_NEXT] = nxt
                        else:
                            prev = int(j)
                        j = nxt
                    if count == lf.shape[0]:
                        lf, li = grow_labels(lf, li)
                    lf[count, F_T0] = nt0
                    lf[count, F_S0] = ns0
                    lf[count, F_T1] = nt1
                    lf[count, F_ARR] = narr
                    li[count, I_NODE] = v
                    li[count, I_PARENT] = cur
                    li[count, I_SEG] = k
                    li[count, I_FLAGS] = new_flags
                    li[count, I_NEXT] = head[bucket]
                    head[bucket] = count
                    heapq.heappush(heap, (key, count))
                    count += 1
    return -1, lf[:count], li[:count], expanded


def search(
    ctx: Context,
    request: Request,
    src: int,
    dst: int,
    charging: Charging,
    max_expansions: int | None = None,
    threads: int = 1,
) -> tuple[list[int], dict[int, float], float] | None:
    """Run the compiled search; ``(route, stops, label arrival time)`` or None.

    ``threads`` is passed to the potentials of the search specialised to charging to full.
    """
    net, drone = ctx.network, ctx.drone
    per_m = least_energy_per_metre(ctx, request)
    straight_m = net.straight_line_m(src, dst)
    need = (straight_m * per_m + drone.takeoff_j + drone.landing_j) / drone.capacity_j
    usable = 1.0 - drone.reserve_fraction
    if charging == "full" and net.n_stations >= SPECIALISED_MIN_STATIONS:
        from skyroute.planners import _full_numba

        # A stop is unavoidable when the straight line already needs more than one battery,
        # or (checked only when it comes close) when no walk of one battery reaches the
        # destination: the search specialised to charging to full, with exact potentials.
        energy = None
        stop = need > usable
        if not stop and need > PROBE_NEED * usable:
            energy = one_battery_energy(ctx, dst, reversed_prices(ctx, request))
            stop = not reachable_on_one_battery(ctx, src, energy)
        if stop:
            return _full_numba.search(ctx, request, src, dst, max_expansions, threads, energy)
    seg = net.segments
    params, lazy = lazy_params(ctx, request)
    cached = ctx.cached_prices(request.payload_kg, request.release_s)
    if cached is not None or not lazy:
        prices = ctx.prices(request.payload_kg, request.release_s)
        time_s, energy_j = prices.time_s, prices.energy_j
        priced = np.ones(net.n_segments, dtype=np.uint8)
        lazy = False
    else:
        time_s = np.empty(net.n_segments)
        energy_j = np.empty(net.n_segments)
        priced = np.zeros(net.n_segments, dtype=np.uint8)
    pad_base, iv_ptr, iv_start, iv_end = flatten(ctx.pads)
    ch = drone.charging
    exp_tau = 0.0 if isinstance(ch, LinearCharging) else ch.min_seconds_per_soc
    lb_t = np.full(net.n_stations, np.nan)
    lb_e = np.full(net.n_stations, np.nan)
    if need > 1.0 - drone.reserve_fraction:
        # A stop is unavoidable: straight-line bounds are weak there, exact potentials pay.
        in_ptr, in_order = net.incoming
        backward_bounds(
            in_ptr,
            in_order,
            seg.src,
            seg.geometric_length_m,
            seg.heading_rad,
            seg.climb_m,
            params,
            time_s,
            energy_j,
            priced,
            lazy,
            dst,
            drone.landing_j,
            drone.capacity_j,
            lb_t,
            lb_e,
        )
    goal, lf, li, _ = _search(
        seg.indptr,
        seg.dst,
        seg.geometric_length_m,
        seg.heading_rad,
        seg.climb_m,
        net.x,
        net.y,
        net.pads,
        pad_base,
        iv_ptr,
        iv_start,
        iv_end,
        time_s,
        energy_j,
        priced,
        params,
        lazy,
        src,
        dst,
        float(request.release_s),
        drone.capacity_j,
        drone.reserve_fraction,
        drone.takeoff_j,
        drone.landing_j,
        ch.full_soc,
        ch.min_seconds_per_soc,
        exp_tau,
        charging == "partial",
        per_m,
        lb_t,
        lb_e,
        SOC_TOLERANCE,
        -1 if max_expansions is None else int(max_expansions),
    )
    if goal == -2:
        raise SearchBudgetExceeded(int(max_expansions or 0))
    if goal < 0:
        return None
    rate = 1.0 / ch.min_seconds_per_soc
    chain: list[tuple[int, float]] = []
    lab, tau = int(goal), float(lf[goal, F_T0])
    while lab >= 0:
        chain.append((lab, tau))
        parent = int(li[lab, I_PARENT])
        if parent < 0:
            break
        dt = float(time_s[li[lab, I_SEG]])
        is_stop = bool(li[lab, I_FLAGS] & STOP)
        tau = (float(lf[lab, F_ARR]) if is_stop else tau) - dt
        lab = parent
    chain.reverse()
    route = [int(li[chain[0][0], I_NODE])]
    stops: dict[int, float] = {}
    for lab, tau in chain[1:]:
        route.append(int(li[lab, I_NODE]))
        if li[lab, I_FLAGS] & STOP:
            if charging == "full":
                stops[len(route) - 1] = ch.full_soc
            else:
                t0, s0, t1 = lf[lab, F_T0], lf[lab, F_S0], lf[lab, F_T1]
                soc = s0 + (tau - t0) * rate if t1 > t0 else s0
                stops[len(route) - 1] = min(float(soc), ch.full_soc)
    return route, stops, float(lf[goal, F_T0])


def warm_up() -> None:
    """Compile (or load from the on-disk cache) the kernels on a tiny instance."""
    from skyroute.model.drones import get_drone
    from skyroute.model.synthetic import synthetic_network

    net = synthetic_network(30, 0, los_range_m=800.0)
    ids = [i for i in range(net.n_stations) if net.pads[i] > 0]
    req = Request("warm-up", net.ids[ids[0]], net.ids[ids[-1]], 0.0, 0.0)
    modes: tuple[Charging, ...] = ("full", "partial")
    for scale in (1.0, 40.0):  # a short trip, and one that needs stops (potentials)
        ctx = Context(net.scaled(scale), get_drone("m100"))
        for mode in modes:
            search(ctx, req, ids[0], ids[-1], mode)
    # the search specialised to charging to full (used from SPECIALISED_MIN_STATIONS up)
    from skyroute.planners import _full_numba

    _full_numba.search(ctx, req, ids[0], ids[-1])
    pad_base, iv_ptr, iv_start, iv_end = flatten(ctx.pads)
    stations = np.array(ids[:2], dtype=np.int64)
    earliest_starts(
        stations, np.diff(pad_base), pad_base, iv_ptr, iv_start, iv_end, 0.0, np.ones(2)
    )
