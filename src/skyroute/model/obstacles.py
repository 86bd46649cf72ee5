"""Buildings as three-dimensional obstacles to the segments' flown paths.

Vertical profile of a segment
-----------------------------
A segment u->v is flown along the straight horizontal line from u to v; ``s`` is the
distance along it [m], ``0 <= s <= L``. Its altitude [m above ground] is:

- without a cruise altitude, the straight line between the rooftops:
  ``z(s) = alt_u + (alt_v - alt_u) s / L``;
- with a cruise altitude ``c``: a vertical climb (or descent) at u from ``alt_u`` to ``c``,
  level flight at ``c`` for ``0 < s < L``, and a vertical descent (or climb) at v from ``c``
  to ``alt_v``.

Over the whole segment this profile fills exactly the band of
:func:`skyroute.model.vertical_limits.segment_bands`,
``[min(alt_u, alt_v, c), max(alt_u, alt_v, c)]``;
the zones' test and this one agree on what a segment occupies.

Clearance
---------
An obstacle is a vertical prism: a footprint [m, local projection] from ``bottom_m`` (0 for a
building standing on the ground, its ``min_height`` for one raised on supports, as a bridge
is) to ``top_m``. A path clears it by ``clearance_m`` when no point of the path lies within
``clearance_m`` of the footprint horizontally while within ``[bottom_m - clearance_m,
top_m + clearance_m]`` vertically: the prism is grown by the same margin sideways, above and
below (with mitred corners, so at a corner the margin reaches farther: up to ``sqrt(2)``
times at a right angle, five times at most). The part of the line inside the grown
footprint may be several pieces (a concave or holed outline); each piece is tested with
the altitudes the profile takes over it (its extreme ``s``, for the straight line between
rooftops).

Under a cruise altitude the level flight must clear every prism by the margin; the vertical
take-off climb and landing descent are the drone leaving and reaching its roof, so they are
tested against the prisms themselves, not grown sideways: a climb meets a building only if
the station stands inside its footprint (the margin above and below still applies). A
neighbour sharing a wall with the station's building therefore does not close the station,
while the level flight past it still keeps the margin.

Each station's own building, the one whose roof it stands on, is no obstacle to the segments
that leave or reach it: the drone takes off from and lands on that roof, so its path starts
and ends on it by construction. Every other building is one, including a neighbour within
the clearance of the station.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from skyroute.errors import ValidationError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def profile_range(
    s0: FloatArray,
    s1: FloatArray,
    length_m: FloatArray,
    alt_u: FloatArray,
    alt_v: FloatArray,
    cruise_altitude_m: float | None,
) -> tuple[FloatArray, FloatArray]:
    """Lowest and highest altitude the flown path takes for ``s0 <= s <= s1`` [m].

    Element-wise over pieces of segments (see the module docstring for the profile).
    ``s0``, ``s1`` and ``length_m`` are distances along the segment's line [m]; a piece
    within one part in a billion of an end (or 1 nm) counts as touching it.
    """
    if cruise_altitude_m is None:
        frac0 = np.divide(s0, length_m, out=np.zeros_like(s0), where=length_m > 0)
        frac1 = np.divide(s1, length_m, out=np.ones_like(s1), where=length_m > 0)
        z0 = alt_u + (alt_v - alt_u) * frac0
        z1 = alt_u + (alt_v - alt_u) * frac1
        return np.minimum(z0, z1), np.maximum(z0, z1)
    tol = 1e-9 * length_m + 1e-9
    lo = np.full(s0.shape, float(cruise_altitude_m))
    hi = lo.copy()
    at_u = s0 <= tol
    at_v = s1 >= length_m - tol
    lo = np.where(at_u, np.minimum(lo, alt_u), lo)
    hi = np.where(at_u, np.maximum(hi, alt_u), hi)
    lo = np.where(at_v, np.minimum(lo, alt_v), lo)
    hi = np.where(at_v, np.maximum(hi, alt_v), hi)
    return lo, hi


@dataclass(frozen=True)
class _Edges:
    """Boundary edges of polygons, grouped by polygon (CSR: ``indptr[k]:indptr[k+1]``)."""

    a: FloatArray
    b: FloatArray
    indptr: IntArray

    @classmethod
    def of(cls, shapes: NDArray[np.object_]) -> _Edges:
        parts, part_of = shapely.get_parts(shapes, return_index=True)
        rings, ring_of = shapely.get_rings(parts, return_index=True)
        coords, coord_of = shapely.get_coordinates(rings, return_index=True)
        same = coord_of[1:] == coord_of[:-1]
        a, b = coords[:-1][same], coords[1:][same]
        owner = part_of[ring_of[coord_of[:-1][same]]]
        indptr = np.zeros(len(shapes) + 1, dtype=np.int64)
        np.cumsum(np.bincount(owner, minlength=len(shapes)), out=indptr[1:])
        return cls(a, b, indptr)


def pieces_along(
    start: FloatArray,
    end: FloatArray,
    shapes: NDArray[np.object_],
    edges: _Edges | None = None,
    which: IntArray | None = None,
) -> tuple[IntArray, FloatArray, FloatArray]:
    """``(k, s0, s1)``: the pieces of each line ``start[k] -> end[k]`` inside a polygon.

    ``s`` is the distance from ``start`` along the line [m]. The line's crossings with the
    polygon's rings (exterior and holes) are found edge by edge in numpy; between them the
    line is alternately inside and outside, beginning as its start point is (a start on the
    boundary counts as inside). ``shapes`` are polygons (or multipolygons), one per line, or,
    with ``edges`` and ``which``, the polygons ``edges`` was made of, line ``k`` taking
    polygon ``which[k]``. The pieces agree with shapely's ``intersection`` (tested).
    """
    if which is None or edges is None:
        edges = _Edges.of(shapes)
        which = np.arange(len(shapes), dtype=np.int64)
        polys = shapes
    else:
        polys = shapes[which]
    n = start.shape[0]
    delta = end - start
    length = np.hypot(delta[:, 0], delta[:, 1])
    counts = edges.indptr[which + 1] - edges.indptr[which]
    line_of = np.repeat(np.arange(n, dtype=np.int64), counts)
    first = np.repeat(edges.indptr[which] - np.cumsum(counts) + counts, counts)
    edge = np.arange(line_of.shape[0], dtype=np.int64) + first
    p0, d = start[line_of], delta[line_of]
    ea, ev = edges.a[edge], edges.b[edge] - edges.a[edge]
    denom = d[:, 0] * ev[:, 1] - d[:, 1] * ev[:, 0]
    w = ea - p0
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (w[:, 0] * ev[:, 1] - w[:, 1] * ev[:, 0]) / denom  # along the line, 0..1
        t = (w[:, 0] * d[:, 1] - w[:, 1] * d[:, 0]) / denom  # along the edge, 0..1
    cross = (denom != 0) & (t >= 0) & (t < 1) & (u > 0) & (u < 1)
    owner, frac = line_of[cross], u[cross]
    inside0 = shapely.intersects_xy(polys, start[:, 0], start[:, 1])
    n_cross = np.bincount(owner, minlength=n)
    inside1 = (inside0.astype(np.int64) + n_cross) % 2 == 1
    owner = np.concatenate([owner, np.flatnonzero(inside0), np.flatnonzero(inside1)])
    frac = np.concatenate([frac, np.zeros(int(inside0.sum())), np.ones(int(inside1.sum()))])
    order = np.lexsort((frac, owner))
    owner, frac = owner[order], frac[order]
    k = owner[0::2]
    return k, frac[0::2] * length[k], frac[1::2] * length[k]


def _grow(footprints: NDArray[np.object_], clearance_m: float) -> NDArray[np.object_]:
    """Footprints grown by the margin with mitred corners [m].

    Mitred corners hold the round-cornered margin (the mitre, or its bevel at the limit of
    5 margins, lies outside the arc) with one or two vertices per corner.
    """
    grown: NDArray[np.object_] = shapely.buffer(
        footprints, clearance_m, join_style="mitre", mitre_limit=5.0
    )
    return grown


def _blocked_under_cruise(
    lines: NDArray[np.object_],
    pairs: IntArray,
    footprints: NDArray[np.object_],
    faces: tuple[FloatArray, FloatArray],
    stations: tuple[FloatArray, FloatArray, FloatArray],
    clearance_m: float,
    cruise_m: float,
    own: IntArray,
) -> NDArray[np.bool_]:
    """:func:`blocked_by_obstacles` under a cruise altitude: level flight, then the legs.

    The level flight at ``cruise_m`` meets only the obstacles whose grown prism holds that
    altitude, so only those are indexed; a vertical leg meets the obstacles standing under
    its station (their footprints, not grown) whose grown band meets the leg's.
    """
    bottom, top = faces
    x, y, altitude_m = stations
    a, b = pairs[:, 0], pairs[:, 1]
    mask = np.zeros(pairs.shape[0], dtype=bool)
    tall = np.flatnonzero((bottom - clearance_m <= cruise_m) & (top + clearance_m >= cruise_m))
    if tall.size:
        tree = shapely.STRtree(_grow(footprints[tall], clearance_m))
        pi, k = tree.query(lines, predicate="intersects")
        oi = tall[k]
        mine = (oi == own[a[pi]]) | (oi == own[b[pi]])
        mask[pi[~mine]] = True
    si, oi = shapely.STRtree(footprints).query(shapely.points(x, y), predicate="intersects")
    leg_lo = np.minimum(altitude_m[si], cruise_m)
    leg_hi = np.maximum(altitude_m[si], cruise_m)
    under = (oi != own[si]) & (leg_lo <= top[oi] + clearance_m)
    under &= leg_hi >= bottom[oi] - clearance_m
    for station, obstacle in zip(si[under].tolist(), oi[under].tolist(), strict=True):
        # the leg at ``station`` is closed, except on segments to the obstacle's own station
        at_a, at_b = a == station, b == station
        mask |= (at_a & (own[b] != obstacle)) | (at_b & (own[a] != obstacle))
    return mask


def blocked_by_obstacles(
    x: FloatArray,
    y: FloatArray,
    altitude_m: FloatArray,
    pairs: IntArray,
    footprints_m: Sequence[shapely.Geometry],
    bottom_m: FloatArray,
    top_m: FloatArray,
    clearance_m: float,
    cruise_altitude_m: float | None,
    own: IntArray | None = None,
) -> NDArray[np.bool_]:
    """Mask of pairs whose flown path (either way) comes within ``clearance_m`` of an obstacle.

    Parameters
    ----------
    x, y, altitude_m
        Station positions in the local projection [m] and rooftop altitudes [m above ground].
    pairs
        ``(k, 2)`` station indices; the path of ``(i, j)`` and of ``(j, i)`` cover the same
        points, so one test serves both directions.
    footprints_m, bottom_m, top_m
        Obstacle outlines [m, local projection] and their lower and upper faces [m above
        ground].
    clearance_m
        Margin sideways, above and below [m].
    cruise_altitude_m
        The network's cruise altitude [m above ground], or None (rooftop-to-rooftop lines).
    own
        Per station, the index of the obstacle it stands on (-1: none), ignored by that
        station's segments.

    Notes
    -----
    Obstacles are indexed in a shapely STRtree (Leutenegger et al., "STR: a simple and
    efficient algorithm for R-tree packing", ICDE 1997) grown by the clearance, and all lines
    are queried at once; only the line-obstacle pairs whose whole-segment band meets the
    grown prism are looked at further: cut into pieces (:func:`pieces_along`) for
    rooftop-to-rooftop lines, tested for holding an end under a cruise altitude.
    """
    n_obst = len(footprints_m)
    bottom = np.asarray(bottom_m, dtype=np.float64)
    top = np.asarray(top_m, dtype=np.float64)
    if bottom.shape != (n_obst,) or top.shape != (n_obst,):
        raise ValidationError(
            f"obstacles: got {bottom.shape} bottoms and {top.shape} tops, expected one per "
            f"footprint ({n_obst})"
        )
    if not np.isfinite(clearance_m) or clearance_m < 0:
        raise ValidationError(f"clearance_m: got {clearance_m!r}, expected a finite number >= 0")
    mask = np.zeros(pairs.shape[0], dtype=bool)
    if not n_obst or not pairs.shape[0]:
        return mask
    a, b = pairs[:, 0], pairs[:, 1]
    start = np.column_stack([x[a], y[a]])
    delta = np.column_stack([x[b], y[b]]) - start
    lines = shapely.linestrings(np.stack([start, start + delta], axis=1))
    own_arr = np.full(x.shape[0], -1, dtype=np.int64) if own is None else np.asarray(own)
    if cruise_altitude_m is not None:
        return _blocked_under_cruise(
            lines, pairs, np.asarray(footprints_m, dtype=object), (bottom, top),
            (x, y, altitude_m), clearance_m, float(cruise_altitude_m), own_arr,
        )
    grown = _grow(np.asarray(footprints_m, dtype=object), clearance_m)
    pi, oi = shapely.STRtree(grown).query(lines, predicate="intersects")
    pi, oi = pi.astype(np.int64), oi.astype(np.int64)
    mine = (oi == own_arr[a[pi]]) | (oi == own_arr[b[pi]])
    pi, oi = pi[~mine], oi[~mine]
    length = np.hypot(delta[:, 0], delta[:, 1])
    alt_a, alt_b = altitude_m[a], altitude_m[b]
    lo_all, hi_all = profile_range(
        np.zeros(pi.shape[0]), length[pi], length[pi], alt_a[pi], alt_b[pi], None
    )
    near = (lo_all <= top[oi] + clearance_m) & (hi_all >= bottom[oi] - clearance_m)
    seg, obst = pi[near], oi[near]
    hit, s0, s1 = pieces_along(start[seg], start[seg] + delta[seg], grown, _Edges.of(grown), obst)
    seg, obst = seg[hit], obst[hit]
    lo, hi = profile_range(s0, s1, length[seg], alt_a[seg], alt_b[seg], None)
    meet = (lo <= top[obst] + clearance_m) & (hi >= bottom[obst] - clearance_m)
    mask[np.unique(seg[meet])] = True
    return mask
