"""Where two segments of a network cross: the points the airspace shares between corridors.

Two segments with no common station cross when their straight lines in the local projection
meet at one point inside both, and their altitude bands
(:func:`skyroute.model.vertical_limits.segment_bands`) meet: two drones could then be at that
point at the same height. Each crossing is a point resource of the airspace
(:mod:`skyroute.model.airspace`); a leg passes it at the fraction of its length where the lines
meet. Segments that share a station meet at that station, which is a point resource already.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from numpy.typing import NDArray

from skyroute.model.network import Network
from skyroute.model.vertical_limits import segment_bands

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]

ENDPOINT_FRACTION = 1e-9
"""A meeting this close to a segment's end (as a fraction of its length) is at the station."""


@dataclass(frozen=True, slots=True)
class Crossings:
    """The crossing points of a network's segments, per directed segment.

    Attributes
    ----------
    n_points
        Number of crossing points.
    indptr
        ``indptr[k]:indptr[k+1]`` index the crossings of directed segment ``k``.
    point
        Crossing point id (0-based) of each entry.
    fraction
        Fraction of segment ``k``'s length, from its start station, at which it passes the
        point.
    pair
        ``pair[p]``: the two (directed, start below end) segments that cross at point ``p``.
    level
        ``level[p]``: the flight level of point ``p`` (None on a network without levels).
    """

    n_points: int
    indptr: IntArray
    point: IntArray
    fraction: FloatArray
    pair: IntArray
    level: IntArray | None = None
    _on: dict[tuple[int, int], tuple[tuple[int, float], ...]] = field(
        default_factory=dict, repr=False, compare=False
    )

    def of(self, k: int) -> list[tuple[int, float]]:
        """``(point, fraction)`` of every crossing on directed segment ``k``."""
        lo, hi = int(self.indptr[k]), int(self.indptr[k + 1])
        return [(int(self.point[i]), float(self.fraction[i])) for i in range(lo, hi)]

    def on(self, k: int, offset: int) -> tuple[tuple[int, float], ...]:
        """:meth:`of` with every point id shifted by ``offset`` (cached per segment)."""
        hit = self._on.get((k, offset))
        if hit is None:
            hit = tuple((p + offset, f) for p, f in self.of(k))
            self._on[(k, offset)] = hit
        return hit


def find_crossings(network: Network) -> Crossings:
    """Every crossing of two segments of ``network`` with no common station.

    Found with a shapely STRtree over the undirected segments' lines; both directions of a
    segment share its crossings (at fractions ``f`` and ``1 - f``), unless the network flies
    flight levels: then a point per level, passed by the directions on that level.
    """
    seg = network.segments
    n_seg = len(seg)
    src = np.asarray(seg.src, dtype=np.int64)
    dst = np.asarray(seg.dst, dtype=np.int64)
    # one line per station pair; ``forward`` names it by a directed segment (start below end
    # unless only the other direction exists, on a levelled network)
    lo_st, hi_st = np.minimum(src, dst), np.maximum(src, dst)
    _, first = np.unique(lo_st * max(network.n_stations, 1) + hi_st, return_index=True)
    forward = np.sort(first).astype(np.int64)
    a, b = lo_st[forward], hi_st[forward]
    x, y = network.x, network.y
    lines = shapely.linestrings(
        np.stack([np.column_stack([x[a], y[a]]), np.column_stack([x[b], y[b]])], axis=1)
    )
    lo, hi = segment_bands(network.altitude_m[a], network.altitude_m[b], network.cruise_altitude_m)
    tree = shapely.STRtree(lines)
    left, right = tree.query(lines, predicate="intersects")
    keep = left < right
    left, right = left[keep], right[keep]
    shared = (
        (a[left] == a[right])
        | (a[left] == b[right])
        | (b[left] == a[right])
        | (b[left] == b[right])
    )
    left, right = left[~shared], right[~shared]
    if network.levels is None:
        meet = (lo[left] <= hi[right]) & (hi[left] >= lo[right])
        left, right = left[meet], right[meet]
    # where the two lines meet, as fractions along each (vectorised over the pairs)
    p, q, r, s = a[left], b[left], a[right], b[right]
    d1x, d1y, d2x, d2y = x[q] - x[p], y[q] - y[p], x[s] - x[r], y[s] - y[r]
    wx, wy = x[r] - x[p], y[r] - y[p]
    denom = d1x * d2y - d1y * d2x  # 0 for parallel lines: no single meeting point
    with np.errstate(divide="ignore", invalid="ignore"):
        f1 = (wx * d2y - wy * d2x) / denom
        f2 = (wx * d1y - wy * d1x) / denom
    e = ENDPOINT_FRACTION
    inside = (denom != 0.0) & (f1 > e) & (f1 < 1 - e) & (f2 > e) & (f2 < 1 - e)
    left, right, f1, f2 = left[inside], right[inside], f1[inside], f2[inside]
    n = network.n_stations
    keys = src * n + dst  # CSR order: sorted by start station, then end station

    def index(u: IntArray, v: IntArray) -> IntArray:
        if not len(keys):
            return np.full(u.shape, -1, dtype=np.int64)
        want = u * n + v
        at = np.minimum(np.searchsorted(keys, want), len(keys) - 1)
        return np.where(keys[at] == want, at, -1).astype(np.int64)

    # the directed segments of both lines, with the fraction each passes the meeting at
    ends = [(a[left], b[left], f1), (a[right], b[right], f2)]
    directed = [[(index(u, v), f), (index(v, u), 1.0 - f)] for u, v, f in ends]
    level: IntArray | None
    if network.levels is None:
        meets = np.arange(len(left), dtype=np.int64)
        level = None
        on = [[k >= 0 for k, _ in line] for line in directed]
    else:
        seg_level = network.levels.segment_level

        def level_of(k: IntArray) -> IntArray:
            return np.where(k >= 0, seg_level[np.maximum(k, 0)], -1).astype(np.int64)

        cand_i, cand_l = [], []
        for k1, _ in directed[0]:
            for k2, _ in directed[1]:
                l1, l2 = level_of(k1), level_of(k2)
                ok = (l1 >= 0) & (l1 == l2)
                cand_i.append(np.flatnonzero(ok))
                cand_l.append(l1[ok])
        stacked = np.column_stack([np.concatenate(cand_i), np.concatenate(cand_l)])
        both = np.unique(stacked, axis=0) if len(stacked) else stacked.reshape(0, 2)
        meets, level = both[:, 0].astype(np.int64), both[:, 1].astype(np.int64)
        directed = [[(k[meets], f[meets]) for k, f in line] for line in directed]
        on = [[level_of(k) == level for k, _ in line] for line in directed]
    n_points = len(meets)
    points = np.arange(n_points, dtype=np.int64)
    ks, ps, fs = [], [], []
    for line, masks in zip(directed, on, strict=True):
        for (k_dir, f_dir), mask in zip(line, masks, strict=True):
            ks.append(k_dir[mask])
            ps.append(points[mask])
            fs.append(f_dir[mask])
    k = np.concatenate(ks) if ks else np.zeros(0, dtype=np.int64)
    point = np.concatenate(ps) if ps else np.zeros(0, dtype=np.int64)
    fraction = np.concatenate(fs) if fs else np.zeros(0, dtype=np.float64)
    order = np.lexsort((fraction, point, k))
    k, point, fraction = k[order], point[order], fraction[order]
    indptr = np.zeros(n_seg + 1, dtype=np.int64)
    np.cumsum(np.bincount(k, minlength=n_seg), out=indptr[1:])
    return Crossings(
        n_points=n_points,
        indptr=indptr,
        point=point,
        fraction=fraction,
        pair=np.column_stack([forward[left][meets], forward[right][meets]])
        .astype(np.int64)
        .reshape(-1, 2),
        level=level,
    )
