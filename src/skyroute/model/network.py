"""The skyway network: recharging stations, no-fly zones and line-of-sight segments.

A directed segment u->v exists iff the straight line between the two stations avoids every
no-fly zone grown by the clearance margin and is no longer than the line-of-sight range
(SPEC section 2). Both directions exist; they differ in heading and climb, hence under wind.
Segment arrays are stored in CSR order (sorted by source, then target).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import csr_array
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from skyroute.errors import StationNotFound, ValidationError
from skyroute.model.bounds import MAX_PADS_PER_STATION, MIN_STATION_SPACING_M
from skyroute.model.geo import LocalProjection, heading_rad
from skyroute.model.vertical_limits import UNLIMITED, VerticalLimits, bands_meet, segment_bands

if TYPE_CHECKING:
    from skyroute.model.flight_levels import LevelAssignment

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

DEFAULT_LOS_RANGE_M = 1000.0
"""Line-of-sight range used when a network file does not set ``los_range_m`` [m]."""
DEFAULT_CLEARANCE_M = 20.0
"""Clearance around no-fly zones used when a file does not set ``clearance_m`` [m]."""


@dataclass(frozen=True, slots=True)
class NoFlyZone:
    """A polygon nothing may fly through between its vertical limits.

    Attributes
    ----------
    name
        Label of the zone.
    polygon_lonlat
        Outline in WGS84 lon/lat [deg].
    polygon_m
        Outline in the network's local projection [m].
    reason
        Why it is closed (free text).
    limits
        Altitude band it closes (default: from the surface up, without limit).
    applicability
        Time windows as ED-269 ``applicability`` JSON text ("" = permanent). Kept and
        reported; the zone is treated as always active.
    """

    name: str
    polygon_lonlat: shapely.Polygon
    polygon_m: shapely.Polygon
    reason: str = ""
    limits: VerticalLimits = UNLIMITED
    applicability: str = ""


@dataclass(frozen=True, slots=True)
class Segments:
    """Directed line-of-sight segments in CSR order.

    Attributes
    ----------
    indptr
        ``indptr[u]:indptr[u+1]`` are the segments leaving station ``u``.
    src, dst
        Station indices of each segment.
    geometric_length_m
        Straight-line length in the local projection, before any distance scale [m].
    heading_rad
        Heading beta = atan2(dy, dx) [rad].
    climb_m
        Altitude of ``dst`` minus altitude of ``src`` [m]; on a network with flight levels
        the total altitude gain of the climb to the segment's level and the descent to
        ``dst`` (:func:`skyroute.model.levels.with_levels`). The energy model prices its
        positive part.
    """

    indptr: IntArray
    src: IntArray
    dst: IntArray
    geometric_length_m: FloatArray
    heading_rad: FloatArray
    climb_m: FloatArray

    def __len__(self) -> int:
        return int(self.src.shape[0])


def candidate_pairs(x: FloatArray, y: FloatArray, range_m: float) -> IntArray:
    """Unordered station pairs ``(i, j), i < j`` no farther apart than ``range_m`` [m]."""
    tree = cKDTree(np.column_stack([x, y]))
    pairs = tree.query_pairs(range_m, output_type="ndarray")
    return np.asarray(pairs, dtype=np.int64).reshape(-1, 2)


def blocked_pairs(
    x: FloatArray,
    y: FloatArray,
    pairs: IntArray,
    zones_m: Sequence[shapely.Polygon],
    clearance_m: float,
    *,
    pair_bands: tuple[FloatArray, FloatArray] | None = None,
    zone_bands: tuple[FloatArray, FloatArray] | None = None,
) -> NDArray[np.bool_]:
    """Mask of pairs whose straight line meets a no-fly zone grown by ``clearance_m``.

    The zones are indexed in a shapely STRtree and every line is tested in one vectorised
    ``query(..., predicate="intersects")``. With ``pair_bands`` (lowest and highest altitude
    of each pair's flight) and ``zone_bands`` (each zone's lower and upper limit, same frame
    [m]), a line that crosses a zone blocks the pair only if the two bands meet
    (:mod:`skyroute.model.vertical_limits`).
    """
    mask = np.zeros(pairs.shape[0], dtype=bool)
    if not len(zones_m) or not pairs.shape[0]:
        return mask
    grown = shapely.buffer(np.asarray(zones_m, dtype=object), clearance_m)
    tree = shapely.STRtree(grown)
    coords = np.empty((pairs.shape[0], 2, 2))
    coords[:, 0, 0] = x[pairs[:, 0]]
    coords[:, 0, 1] = y[pairs[:, 0]]
    coords[:, 1, 0] = x[pairs[:, 1]]
    coords[:, 1, 1] = y[pairs[:, 1]]
    lines = shapely.linestrings(coords)
    hit = tree.query(lines, predicate="intersects")
    if pair_bands is not None and zone_bands is not None:
        meet = bands_meet(
            pair_bands[0][hit[0]],
            pair_bands[1][hit[0]],
            zone_bands[0][hit[1]],
            zone_bands[1][hit[1]],
        )
        hit = hit[:, meet]
    mask[np.unique(hit[0])] = True
    return mask


def check_pads(ids: Sequence[str], pads: ArrayLike) -> IntArray:
    """Pads per station as int64, each in ``[0, MAX_PADS_PER_STATION]``.

    Raises
    ------
    ValidationError
        Naming the first stations out of range (and how many more there are).
    """
    raw = np.asarray(pads)
    if raw.shape != (len(ids),):
        raise ValidationError(f"pads: got {raw.shape[0] if raw.ndim else 0} values for "
                              f"{len(ids)} stations")
    if raw.size and not np.issubdtype(raw.dtype, np.integer):
        raise ValidationError(f"pads: got {raw.dtype} values, expected integers")
    bad = np.flatnonzero((raw < 0) | (raw > MAX_PADS_PER_STATION))
    if bad.size:
        shown = ", ".join(f"{ids[i]!r} has {int(raw[i])}" for i in bad[:3])
        more = f" and {bad.size - 3} more" if bad.size > 3 else ""
        raise ValidationError(
            f"pads: station {shown}{more}, expected 0 to {MAX_PADS_PER_STATION} pads per station"
        )
    return raw.astype(np.int64)


def check_spacing(ids: Sequence[str], x: FloatArray, y: FloatArray) -> None:
    """Refuse stations closer than :data:`MIN_STATION_SPACING_M` horizontally.

    Raises
    ------
    ValidationError
        Naming the first pairs too close (and how many more there are).
    """
    if len(ids) < 2:
        return
    close = candidate_pairs(x, y, MIN_STATION_SPACING_M * (1.0 - 1e-12))
    if not close.shape[0]:
        return
    close = close[np.lexsort((close[:, 1], close[:, 0]))]
    shown = "; ".join(
        f"{ids[i]!r} and {ids[j]!r} are {float(np.hypot(x[i] - x[j], y[i] - y[j])):.2f} m apart"
        for i, j in close[:3]
    )
    more = f" and {close.shape[0] - 3} more pairs" if close.shape[0] > 3 else ""
    raise ValidationError(
        f"stations: {shown}{more}; expected at least {MIN_STATION_SPACING_M:g} m between "
        "stations (one rooftop is one station with several pads)"
    )


def build_segments(
    x: FloatArray, y: FloatArray, altitude_m: FloatArray, pairs: IntArray
) -> Segments:
    """Directed segments (both directions of every pair) in CSR order."""
    n = x.shape[0]
    src = np.concatenate([pairs[:, 0], pairs[:, 1]]).astype(np.int64)
    dst = np.concatenate([pairs[:, 1], pairs[:, 0]]).astype(np.int64)
    order = np.lexsort((dst, src))
    src, dst = src[order], dst[order]
    dx, dy = x[dst] - x[src], y[dst] - y[src]
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(src, minlength=n), out=indptr[1:])
    return Segments(
        indptr=indptr,
        src=src,
        dst=dst,
        geometric_length_m=np.hypot(dx, dy),
        heading_rad=heading_rad(dx, dy),
        climb_m=altitude_m[dst] - altitude_m[src],
    )


def zone_bands(
    limits: Sequence[VerticalLimits], ground_elevation_m: float | None
) -> tuple[FloatArray, FloatArray]:
    """Lower and upper limits of zones above the ground [m] (see ``VerticalLimits.band_m``)."""
    bands = np.array([lim.band_m(ground_elevation_m) for lim in limits], dtype=np.float64)
    bands = bands.reshape(-1, 2)
    return bands[:, 0].copy(), bands[:, 1].copy()


@dataclass(frozen=True, eq=False)
class Network:
    """A skyway network (build it with :meth:`build` or :func:`skyroute.io.geojson.load_network`).

    Attributes
    ----------
    name
        Network name.
    ids, names
        Station ids and names, in index order.
    lon, lat
        Station coordinates [deg].
    x, y
        Station coordinates in the local projection [m].
    altitude_m
        Rooftop altitude [m].
    pads
        Number of recharging pads per station (0: may be overflown, not landed on).
    zones
        No-fly zones.
    los_range_m, clearance_m
        Line-of-sight range and no-fly clearance used to derive the segments [m].
    segments
        Directed segments.
    distance_scale
        Factor applied to every segment length when flying (1 = real size).
    explicit_segments
        True when the segments were listed in the file rather than derived.
    cruise_altitude_m
        Altitude segments climb or descend to [m above ground], or None when they fly the
        straight line between the rooftops (it widens each segment's altitude band; the
        energy model prices the net climb only).
    ground_elevation_m
        Height of the ground above mean sea level [m], used to read AMSL zone limits (None:
        unknown, then no zone may use AMSL limits).
    levels
        Flight levels per heading sector (:mod:`skyroute.model.levels`), or None: every
        segment at the rooftop-to-rooftop line or ``cruise_altitude_m``.
    """

    name: str
    ids: tuple[str, ...]
    names: tuple[str, ...]
    lon: FloatArray
    lat: FloatArray
    x: FloatArray
    y: FloatArray
    altitude_m: FloatArray
    pads: IntArray
    zones: tuple[NoFlyZone, ...]
    los_range_m: float
    clearance_m: float
    segments: Segments
    projection: LocalProjection
    distance_scale: float = 1.0
    explicit_segments: bool = False
    cruise_altitude_m: float | None = None
    ground_elevation_m: float | None = None
    levels: LevelAssignment | None = None
    _index: dict[str, int] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_index", {sid: i for i, sid in enumerate(self.ids)})
        if not np.isfinite(self.distance_scale) or self.distance_scale <= 0:
            raise ValidationError(
                f"distance_scale: got {self.distance_scale!r}, expected a finite number > 0"
            )

    @classmethod
    def build(
        cls,
        *,
        name: str,
        ids: Sequence[str],
        names: Sequence[str],
        lon: FloatArray,
        lat: FloatArray,
        altitude_m: FloatArray,
        pads: IntArray,
        zones_lonlat: Sequence[tuple[str, shapely.Polygon, str]] = (),
        los_range_m: float = DEFAULT_LOS_RANGE_M,
        clearance_m: float = DEFAULT_CLEARANCE_M,
        projection: LocalProjection | None = None,
        explicit_pairs: IntArray | None = None,
        distance_scale: float = 1.0,
        zone_limits: Sequence[VerticalLimits] | None = None,
        zone_applicability: Sequence[str] | None = None,
        cruise_altitude_m: float | None = None,
        ground_elevation_m: float | None = None,
    ) -> Network:
        """Project the stations and zones and derive the line-of-sight segments.

        Parameters
        ----------
        zones_lonlat
            ``(name, polygon in lon/lat, reason)`` per no-fly zone.
        zone_limits, zone_applicability
            Vertical limits and time windows per zone, in the order of ``zones_lonlat``
            (None: every zone from the surface up, permanent).
        cruise_altitude_m, ground_elevation_m
            See the class attributes [m].
        explicit_pairs
            If given, these unordered station pairs (both directions) replace the derived
            ones; each is still checked against the no-fly zones.

        Raises
        ------
        ValidationError
            If the per-station inputs (``ids``, ``names``, ``lon``, ``lat``, ``altitude_m``,
            ``pads``) do not all have one value per station, a pair names a station that does
            not exist, or a range is negative.
        """
        n = len(ids)
        for label, values in (
            ("names", names),
            ("lon", lon),
            ("lat", lat),
            ("altitude_m", altitude_m),
            ("pads", pads),
        ):
            shape = np.shape(values)
            if shape != (n,):
                raise ValidationError(
                    f"{label}: got {'shape ' + str(shape) if len(shape) != 1 else shape[0]} "
                    f"values, expected one per station ({n}, as many as ids)"
                )
        if explicit_pairs is not None:
            flat = np.asarray(explicit_pairs, dtype=np.int64).reshape(-1)
            bad = flat[(flat < 0) | (flat >= n)]
            if bad.size:
                raise ValidationError(
                    f"explicit_pairs: station index {int(bad[0])} out of range, expected 0..{n - 1}"
                )
        for label, value in (("los_range_m", los_range_m), ("clearance_m", clearance_m)):
            if not np.isfinite(value) or value < 0:
                raise ValidationError(f"{label}: got {value!r}, expected a finite number >= 0")
        for label, opt in (
            ("cruise_altitude_m", cruise_altitude_m),
            ("ground_elevation_m", ground_elevation_m),
        ):
            if opt is not None and not np.isfinite(opt):
                raise ValidationError(f"{label}: got {opt!r}, expected a finite number [m]")
        limits = list(zone_limits) if zone_limits is not None else [UNLIMITED] * len(zones_lonlat)
        windows = (
            list(zone_applicability) if zone_applicability is not None else [""] * len(zones_lonlat)
        )
        if len(limits) != len(zones_lonlat) or len(windows) != len(zones_lonlat):
            raise ValidationError(
                f"zone_limits/zone_applicability: got {len(limits)}/{len(windows)} entries, "
                f"expected one per zone ({len(zones_lonlat)})"
            )
        lon = np.asarray(lon, dtype=np.float64)
        lat = np.asarray(lat, dtype=np.float64)
        proj = projection or LocalProjection.centred_on(lon, lat)
        x, y = proj.forward(lon, lat)
        zones: list[NoFlyZone] = []
        for zname, poly, reason in zones_lonlat:
            ring = np.asarray(poly.exterior.coords)
            zx, zy = proj.forward(ring[:, 0], ring[:, 1])
            holes = []
            for interior in poly.interiors:
                h = np.asarray(interior.coords)
                hx, hy = proj.forward(h[:, 0], h[:, 1])
                holes.append(np.column_stack([hx, hy]))
            k = len(zones)
            zones.append(
                NoFlyZone(
                    zname,
                    poly,
                    shapely.Polygon(np.column_stack([zx, zy]), holes),
                    reason,
                    limits[k],
                    windows[k],
                )
            )
        altitude = np.asarray(altitude_m, dtype=np.float64)
        pads_arr = check_pads(ids, pads)
        check_spacing(ids, x, y)
        zone_lo, zone_hi = zone_bands([z.limits for z in zones], ground_elevation_m)
        if explicit_pairs is None:
            pairs = candidate_pairs(x, y, los_range_m)
        else:
            pairs = np.sort(np.asarray(explicit_pairs, dtype=np.int64).reshape(-1, 2), axis=1)
            pairs = np.unique(pairs, axis=0)
        blocked = blocked_pairs(
            x,
            y,
            pairs,
            [z.polygon_m for z in zones],
            clearance_m,
            pair_bands=segment_bands(
                altitude[pairs[:, 0]], altitude[pairs[:, 1]], cruise_altitude_m
            ),
            zone_bands=(zone_lo, zone_hi),
        )
        if explicit_pairs is not None and blocked.any():
            i, j = pairs[np.flatnonzero(blocked)[0]]
            raise ValidationError(
                f"segment {ids[i]}-{ids[j]}: crosses a no-fly zone (grown by {clearance_m} m)"
            )
        segments = build_segments(x, y, altitude, pairs[~blocked])
        return cls(
            name=name,
            ids=tuple(ids),
            names=tuple(names),
            lon=lon,
            lat=lat,
            x=x,
            y=y,
            altitude_m=altitude,
            pads=pads_arr,
            zones=tuple(zones),
            los_range_m=float(los_range_m),
            clearance_m=float(clearance_m),
            segments=segments,
            projection=proj,
            distance_scale=float(distance_scale),
            explicit_segments=explicit_pairs is not None,
            cruise_altitude_m=None if cruise_altitude_m is None else float(cruise_altitude_m),
            ground_elevation_m=None if ground_elevation_m is None else float(ground_elevation_m),
        )

    # ----------------------------------------------------------------- lookups
    @cached_property
    def zone_bands(self) -> tuple[FloatArray, FloatArray]:
        """Lower and upper limit of every zone [m above ground; -inf/inf when open]."""
        return zone_bands([z.limits for z in self.zones], self.ground_elevation_m)

    @property
    def n_stations(self) -> int:
        """Number of stations."""
        return len(self.ids)

    @property
    def n_segments(self) -> int:
        """Number of directed segments."""
        return len(self.segments)

    @cached_property
    def length_m(self) -> FloatArray:
        """Flown length of every segment: geometric length times ``distance_scale`` [m].

        Computed once per network object (a scaled copy gets its own).
        """
        return self.segments.geometric_length_m * self.distance_scale

    def index(self, station_id: str, field: str = "station") -> int:
        """Index of a station id; ``field`` names the input in the error message.

        Raises
        ------
        StationNotFound
            If the id is not in the network.
        """
        try:
            return self._index[station_id]
        except (KeyError, TypeError):
            raise StationNotFound(field, station_id, self.n_stations) from None

    def segment_index(self, u: int, v: int) -> int:
        """Index of segment u->v, or -1 if there is none."""
        lo, hi = int(self.segments.indptr[u]), int(self.segments.indptr[u + 1])
        k = lo + int(np.searchsorted(self.segments.dst[lo:hi], v))
        if k < hi and self.segments.dst[k] == v:
            return k
        return -1

    @cached_property
    def incoming(self) -> tuple[IntArray, IntArray]:
        """``(indptr, order)``: ``order[indptr[v]:indptr[v+1]]`` are the segments into ``v``."""
        order = np.argsort(self.segments.dst, kind="stable").astype(np.int64)
        indptr = np.zeros(self.n_stations + 1, dtype=np.int64)
        np.cumsum(np.bincount(self.segments.dst, minlength=self.n_stations), out=indptr[1:])
        return indptr, order

    def out_segments(self, u: int) -> slice:
        """Slice of the segment arrays leaving station ``u``."""
        return slice(int(self.segments.indptr[u]), int(self.segments.indptr[u + 1]))

    def matrix(self, weights: FloatArray) -> csr_array:
        """Sparse ``n x n`` matrix of the segments with finite ``weights`` (for scipy.csgraph).

        Segments whose weight is ``inf`` or NaN are left out. scipy reads a stored zero as
        "no edge" in some routines, so weights should be strictly positive.
        """
        n = self.n_stations
        w = np.asarray(weights, dtype=np.float64)
        keep = np.isfinite(w)
        # scipy.csgraph wants 32-bit indices; fresh arrays also keep in-place scipy
        # operations (eliminate_zeros, ...) away from the network's own arrays.
        indptr = np.zeros(n + 1, dtype=np.int32)
        np.cumsum(np.bincount(self.segments.src[keep], minlength=n), out=indptr[1:])
        indices = self.segments.dst[keep].astype(np.int32)
        return csr_array((w[keep], indices, indptr), shape=(n, n))

    def components(self) -> list[list[int]]:
        """Connected components of the segment graph, largest first (station indices)."""
        n = self.n_stations
        if n == 0:
            return []
        count, labels = connected_components(
            self.matrix(np.ones(self.n_segments)), directed=True, connection="strong"
        )
        groups = [np.flatnonzero(labels == c).tolist() for c in range(count)]
        return sorted(groups, key=lambda g: (-len(g), g[0]))

    @property
    def mean_out_degree(self) -> float:
        """Mean number of segments leaving a station."""
        return self.n_segments / self.n_stations if self.n_stations else 0.0

    def scaled(self, distance_scale: float) -> Network:
        """The same network flown at another distance scale."""
        import dataclasses

        return dataclasses.replace(self, distance_scale=float(distance_scale))

    def straight_line_m(self, u: int, v: int) -> float:
        """Scaled straight-line distance between two stations [m]."""
        return float(np.hypot(self.x[v] - self.x[u], self.y[v] - self.y[u])) * self.distance_scale
