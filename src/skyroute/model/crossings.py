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
    """

    n_points: int
    indptr: IntArray
    point: IntArray
    fraction: FloatArray
    pair: IntArray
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
    segment share its crossings (at fractions ``f`` and ``1 - f``).
    """
    seg = network.segments
    n_seg = len(seg)
    src = np.asarray(seg.src, dtype=np.int64)
    dst = np.asarray(seg.dst, dtype=np.int64)
    forward = np.flatnonzero(src < dst)
    a, b = src[forward], dst[forward]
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
    n_points = len(left)
    points = np.arange(n_points, dtype=np.int64)
    n = network.n_stations
    keys = src * n + dst  # CSR order: sorted by start station, then end station

    def index(u: IntArray, v: IntArray) -> IntArray:
        want = u * n + v
        at = np.minimum(np.searchsorted(keys, want), len(keys) - 1)
        return np.where(keys[at] == want, at, -1).astype(np.int64)

    ks, ps, fs = [], [], []
    for u, v, f in ((a[left], b[left], f1), (a[right], b[right], f2)):
        k_uv, k_vu = index(u, v), index(v, u)
        back = k_vu >= 0
        ks += [k_uv, k_vu[back]]
        ps += [points, points[back]]
        fs += [f, 1.0 - f[back]]
    k = np.concatenate(ks)
    point = np.concatenate(ps)
    fraction = np.concatenate(fs)
    order = np.lexsort((fraction, point, k))
    k, point, fraction = k[order], point[order], fraction[order]
    indptr = np.zeros(n_seg + 1, dtype=np.int64)
    np.cumsum(np.bincount(k, minlength=n_seg), out=indptr[1:])
    return Crossings(
        n_points=n_points,
        indptr=indptr,
        point=point,
        fraction=fraction,
        pair=np.column_stack([forward[left], forward[right]]).astype(np.int64).reshape(-1, 2),
    )
