"""Compiled stop choice of the ``exhaustive`` planner over all of a request's paths at once.

:func:`best_path` runs, for every path of Yen's list in order, the same Pareto label search
as :func:`skyroute.planners.exhaustive.best_stops` (labels ``(time, state of charge, landed)``
kept and pruned in the same order, charge to full at a stop, the earliest start on a pad of
the flattened calendar), and keeps the path whose best plan delivers first, the earlier path
on equal delivery times: the choice of the Python loop, which evaluates every path, made
without evaluating any. It applies when the prices do not change along the trip (a constant
wind: one price per segment) and charging is linear; the planner falls back to the Python
search otherwise.

Every arithmetic step is the Python search's, in its order, on the same float64 values (numba
compiles without fast-math), so the times compared are bit for bit those of the evaluator.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from skyroute.planners._pad_kernels import earliest_start

IntArray = NDArray[np.int64]


@njit(cache=True)
def paths_from_predecessors(pred: np.ndarray, src: int, dst: int) -> tuple[np.ndarray, np.ndarray]:
    """Yen's predecessor rows as flat paths: path ``i`` is ``nodes[ptr[i]:ptr[i + 1]]``."""
    n_paths = pred.shape[0]
    ptr = np.zeros(n_paths + 1, dtype=np.int64)
    buf = np.empty(pred.shape[1] + 1, dtype=np.int64)
    out = np.empty(n_paths * (pred.shape[1] + 1), dtype=np.int64)
    for row in range(n_paths):
        m = 0
        v = dst
        buf[m] = v
        m += 1
        while v != src:
            v = pred[row, v]
            buf[m] = v
            m += 1
        base = ptr[row]
        for j in range(m):
            out[base + j] = buf[m - 1 - j]
        ptr[row + 1] = base + m
    return out[: ptr[n_paths]].copy(), ptr


@njit(cache=True)
def _segment(indptr: np.ndarray, seg_dst: np.ndarray, u: int, v: int) -> int:
    lo, hi = indptr[u], indptr[u + 1]
    k: int = lo + np.searchsorted(seg_dst[lo:hi], v)
    if k < hi and seg_dst[k] == v:
        return k
    return -1


@njit(cache=True)
def _insert(
    n: int,
    ft: np.ndarray,
    fs: np.ndarray,
    fl: np.ndarray,
    fp: np.ndarray,
    fc: np.ndarray,
    t: float,
    s: float,
    landed: bool,
    parent: int,
    count: int,
) -> int:
    """Insert a label into the front of ``n`` labels unless one dominates it (new size)."""
    for j in range(n):
        if ft[j] <= t and fs[j] >= s and (landed or not fl[j]):
            return n
    m = 0
    for j in range(n):
        if not (t <= ft[j] and s >= fs[j] and (fl[j] or not landed)):
            ft[m], fs[m], fl[m], fp[m], fc[m] = ft[j], fs[j], fl[j], fp[j], fc[j]
            m += 1
    ft[m], fs[m], fl[m], fp[m], fc[m] = t, s, landed, parent, count
    return m + 1


@njit(cache=True)
def _path_stops(
    nodes: np.ndarray,
    lo: int,
    hi: int,
    indptr: np.ndarray,
    seg_dst: np.ndarray,
    time_s: np.ndarray,
    energy_j: np.ndarray,
    feasible: np.ndarray,
    consts: np.ndarray,
    pad_base: np.ndarray,
    iv_ptr: np.ndarray,
    iv_start: np.ndarray,
    iv_end: np.ndarray,
    pool_parent: np.ndarray,
    pool_pos: np.ndarray,
) -> tuple[float, int, int]:
    """The best label of one path: ``(arrival time, pool index of its stops, stop count)``.

    ``arrival time`` is ``inf`` when no choice of stops delivers. The stops are a chain in the
    pool (``pool_parent``, ``pool_pos``; -1 ends it).
    """
    release, takeoff, landing, cap, reserve, full, full_charge_s, tol = (
        consts[0],
        consts[1],
        consts[2],
        consts[3],
        consts[4],
        consts[5],
        consts[6],
        consts[7],
    )
    ft = np.empty(1)
    fs = np.empty(1)
    fl = np.empty(1, dtype=np.bool_)
    fp = np.empty(1, dtype=np.int64)
    fc = np.empty(1, dtype=np.int64)
    ft[0], fs[0], fl[0], fp[0], fc[0] = release, 1.0, True, -1, 0
    n = 1
    n_pool = 0
    last = hi - lo - 1
    for i in range(last):
        k = _segment(indptr, seg_dst, nodes[lo + i], nodes[lo + i + 1])
        final = i + 1 == last
        cap_next = 2 * n
        nt = np.empty(cap_next)
        ns = np.empty(cap_next)
        nl = np.empty(cap_next, dtype=np.bool_)
        np_ = np.empty(cap_next, dtype=np.int64)
        nc = np.empty(cap_next, dtype=np.int64)
        m = 0
        if k < 0 or not feasible[k]:
            return np.inf, -1, 0
        v = nodes[lo + i + 1]
        for j in range(n):
            t, soc, landed, parent, count = ft[j], fs[j], fl[j], fp[j], fc[j]
            for option in range(2):
                if final and option == 0:
                    continue
                lands = option == 1
                e = energy_j[k] + (takeoff if landed else 0.0) + (landing if lands else 0.0)
                dt = time_s[k]
                soc_after = soc - e / cap
                if soc_after < reserve - tol:
                    continue
                if not lands or final:
                    m = _insert(m, nt, ns, nl, np_, nc, t + dt, soc_after, lands, parent, count)
                    continue
                slot_lo, slot_hi = pad_base[v], pad_base[v + 1]
                if slot_hi - slot_lo < 1:
                    continue
                arrive = t + dt
                if full <= soc_after:
                    depart, soc_out = arrive, soc_after
                else:
                    duration = max(full - soc_after, 0.0) * full_charge_s
                    start = earliest_start(
                        slot_lo, slot_hi, iv_ptr, iv_start, iv_end, arrive, duration
                    )
                    if not np.isfinite(start):
                        continue
                    depart, soc_out = start + duration, full
                if n_pool == pool_parent.shape[0]:
                    return -np.inf, -1, 0  # pool exhausted: the caller retries with a larger one
                pool_parent[n_pool] = parent
                pool_pos[n_pool] = i + 1
                m = _insert(m, nt, ns, nl, np_, nc, depart, soc_out, True, n_pool, count + 1)
                n_pool += 1
        ft, fs, fl, fp, fc = nt, ns, nl, np_, nc
        n = m
        if n == 0:
            return np.inf, -1, 0
    best = 0
    for j in range(1, n):
        if ft[j] < ft[best] or (ft[j] == ft[best] and fc[j] < fc[best]):
            best = j
    return ft[best], fp[best], fc[best]


@njit(cache=True)
def best_path(
    nodes: np.ndarray,
    ptr: np.ndarray,
    indptr: np.ndarray,
    seg_dst: np.ndarray,
    time_s: np.ndarray,
    energy_j: np.ndarray,
    feasible: np.ndarray,
    consts: np.ndarray,
    pad_base: np.ndarray,
    iv_ptr: np.ndarray,
    iv_start: np.ndarray,
    iv_end: np.ndarray,
    pool_size: int,
) -> tuple[int, np.ndarray]:
    """The path that delivers first and its stop positions (``-1`` and none if none does).

    ``consts``: release time [s], take-off and landing energy [J], capacity [J], reserve and
    full state of charge, seconds to charge from empty to full, reserve tolerance. A path
    index of ``-2`` means the label pool was too small (call again with a larger one).
    """
    pool_parent = np.empty(pool_size, dtype=np.int64)
    pool_pos = np.empty(pool_size, dtype=np.int64)
    release = consts[0]
    best_i = -1
    best_d = np.inf
    best_taken = np.empty(0, dtype=np.int64)
    for p in range(ptr.shape[0] - 1):
        t, chain, count = _path_stops(
            nodes, ptr[p], ptr[p + 1], indptr, seg_dst, time_s, energy_j, feasible, consts,
            pad_base, iv_ptr, iv_start, iv_end, pool_parent, pool_pos,
        )
        if t == -np.inf:
            return -2, best_taken
        if t == np.inf:
            continue
        d = t - release
        if best_i < 0 or d < best_d:
            best_i, best_d = p, d
            best_taken = np.empty(count, dtype=np.int64)
            c = chain
            for j in range(count - 1, -1, -1):
                best_taken[j] = pool_pos[c]
                c = pool_parent[c]
    return best_i, best_taken


def warm_up() -> None:
    """Compile (or load from the on-disk cache) the kernels on a two-path instance."""
    pred = np.array([[-9999, 0, 1], [-9999, -9999, 0]], dtype=np.int64)
    nodes, ptr = paths_from_predecessors(pred, 0, 2)
    indptr = np.array([0, 2, 3, 3], dtype=np.int64)
    seg_dst = np.array([1, 2, 2], dtype=np.int64)
    ones = np.ones(3)
    consts = np.array([0.0, 1.0, 1.0, 100.0, 0.0, 1.0, 60.0, 1e-9])
    pad_base = np.array([0, 1, 2, 3], dtype=np.int64)
    iv_ptr = np.zeros(4, dtype=np.int64)
    empty = np.empty(0)
    best_path(
        nodes, ptr, indptr, seg_dst, ones, ones, np.ones(3, dtype=np.bool_), consts,
        pad_base, iv_ptr, empty, empty, 16,
    )
