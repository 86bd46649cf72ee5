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
    entries: list[tuple[int, int, float]] = []  # (directed segment, point, fraction)
    pairs: list[tuple[int, int]] = []
    point = 0
    for i, j in zip(left.tolist(), right.tolist(), strict=True):
        fi, fj = _fractions(x, y, int(a[i]), int(b[i]), int(a[j]), int(b[j]))
        if fi is None or fj is None:
            continue
        for u, v, f in ((a[i], b[i], fi), (a[j], b[j], fj)):
            k_uv = network.segment_index(int(u), int(v))
            k_vu = network.segment_index(int(v), int(u))
            entries.append((k_uv, point, f))
            if k_vu >= 0:
                entries.append((k_vu, point, 1.0 - f))
        pairs.append((int(forward[i]), int(forward[j])))
        point += 1
    entries.sort()
    counts = np.bincount(
        np.asarray([e[0] for e in entries], dtype=np.int64), minlength=n_seg
    ).astype(np.int64)
    indptr = np.zeros(n_seg + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    return Crossings(
        n_points=point,
        indptr=indptr,
        point=np.asarray([e[1] for e in entries], dtype=np.int64),
        fraction=np.asarray([e[2] for e in entries], dtype=np.float64),
        pair=np.asarray(pairs, dtype=np.int64).reshape(-1, 2),
    )


def _fractions(
    x: FloatArray, y: FloatArray, p: int, q: int, r: int, s: int
) -> tuple[float | None, float | None]:
    """Fractions along p->q and r->s where the two lines meet inside both, else None."""
    d1 = np.array([x[q] - x[p], y[q] - y[p]])
    d2 = np.array([x[s] - x[r], y[s] - y[r]])
    denom = d1[0] * d2[1] - d1[1] * d2[0]
    if denom == 0.0:  # parallel: overlapping collinear segments share no single point
        return None, None
    w = np.array([x[r] - x[p], y[r] - y[p]])
    f1 = float((w[0] * d2[1] - w[1] * d2[0]) / denom)
    f2 = float((w[0] * d1[1] - w[1] * d1[0]) / denom)
    inside = ENDPOINT_FRACTION < f1 < 1 - ENDPOINT_FRACTION and (
        ENDPOINT_FRACTION < f2 < 1 - ENDPOINT_FRACTION
    )
    return (f1, f2) if inside else (None, None)
