"""Flight levels per heading sector: each track direction flies its own cruise altitude.

The semicircular rule of aviation (ICAO Annex 2, Appendix 3) gives tracks from 000 to 179
degrees one set of cruising levels and tracks from 180 to 359 the other, so that two aircraft
flying opposite ways are never at one level. ``count`` levels generalise it: the compass
track of a segment (degrees clockwise from north, ``heading_deg = 90 - beta``) falls in sector

    ``k = floor(heading_deg / (360 / count))``,  sectors half-open ``[k w, (k + 1) w)``,

and the segment is flown at level ``k``, at ``base + k * spacing_m`` above the ground. The
base is the network's ``cruise_altitude_m``; a network without one (rooftop-to-rooftop lines)
gets ``highest rooftop + ROOFTOP_MARGIN_M`` (the BlueSky export's own default fleet altitude),
so that every level is one altitude network-wide. A track within ``BOUNDARY_TOLERANCE_DEG`` of a
sector boundary is taken as on it (rounding of ``atan2``).

Consequences (docs/model.md, "Flight levels"):

* with ``count >= 2`` the two directions of a segment are always on different levels (a track
  and its reverse are 180 degrees apart, at least one sector), so one corridor flown both ways
  is two resources of the airspace, one per level (:func:`corridor_key`); head-on meetings on a
  corridor cannot arise;
* a crossing of two segments is a point only between directions on one level
  (:func:`skyroute.model.crossings.find_crossings`); the level flight is at exactly the level's
  altitude there;
* stations stay one point for every level: every leg climbs from and descends to a rooftop at
  its ends;
* the flown profile of u->v at altitude ``L`` is the cruise profile of
  :mod:`skyroute.model.obstacles` (a vertical climb or descent at u from the rooftop to ``L``,
  level flight, a vertical descent or climb at v). Its energy is that of every altitude gain
  along it, ``max(0, L - alt_u) + max(0, alt_v - L)``, priced like any climb by the energy
  model (``m g dh / climb_efficiency`` or the model's own climb energy; descents are free):
  :func:`with_levels` puts it into the levelled network's ``segments.climb_m``;
* a directed segment whose band at its level, ``[min(alt_u, alt_v, L), max(alt_u, alt_v, L)]``,
  meets the vertical band of a zone its line crosses (grown by the clearance) is left out of the
  levelled network: a level never enters a zone;
* buildings (:mod:`skyroute.model.obstacles`), when given, are cleared at the level's altitude:
  a directed segment whose cruise profile at its level comes within the clearance of one is
  left out too. A network file keeps no buildings (``skyroute network build`` cuts its
  segments at the file's own altitudes), so at planning time the levels rely on that cut:
  a level above a cut cruise altitude clears every building the cut cleared except one raised
  on supports (a bridge) that the lower level passed under.

References
----------
ICAO Annex 2, Rules of the Air, Appendix 3, "Tables of cruising levels".
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from skyroute.errors import ValidationError
from skyroute.model.flight_levels import (
    BOUNDARY_TOLERANCE_DEG,
    DEFAULT_LEVEL_SPACING_M,
    MAX_LEVEL_SPACING_M,
    MAX_LEVELS,
    FlightLevels,
    LevelAssignment,
    check_level_count,
    compass_heading_deg,
    sector_of,
)
from skyroute.model.network import Network, Segments, blocked_pairs
from skyroute.model.obstacles import blocked_by_obstacles
from skyroute.model.vertical_limits import segment_bands

__all__ = [
    "BOUNDARY_TOLERANCE_DEG",
    "DEFAULT_LEVEL_SPACING_M",
    "MAX_LEVELS",
    "MAX_LEVEL_SPACING_M",
    "ROOFTOP_MARGIN_M",
    "FlightLevels",
    "LevelAssignment",
    "Obstacles",
    "base_altitude_m",
    "blocked_at_levels",
    "check_level_count",
    "compass_heading_deg",
    "corridor_key",
    "leg_cruise_altitude_m",
    "leg_level",
    "levelled",
    "profile_climb_m",
    "sector_of",
    "with_levels",
]

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]

ROOFTOP_MARGIN_M = 30.0
"""Base level above the highest rooftop on a network without a cruise altitude [m] (the
BlueSky export's default fleet altitude, ``skyroute.io.bluesky.CRUISE_CLEARANCE_M``)."""


def base_altitude_m(network: Network) -> float:
    """Altitude of level 0 on ``network`` [m above ground]: its cruise altitude, else the
    highest rooftop plus :data:`ROOFTOP_MARGIN_M` (0 + margin without stations)."""
    if network.cruise_altitude_m is not None:
        return float(network.cruise_altitude_m)
    top = float(np.max(network.altitude_m)) if network.n_stations else 0.0
    return top + ROOFTOP_MARGIN_M


def profile_climb_m(alt_u: FloatArray, alt_v: FloatArray, level_m: FloatArray) -> FloatArray:
    """Total altitude gain of the level profile u -> level -> v [m] (descents not counted)."""
    return np.maximum(level_m - alt_u, 0.0) + np.maximum(alt_v - level_m, 0.0)


@dataclass(frozen=True, slots=True)
class Obstacles:
    """Buildings as prisms (see :func:`skyroute.model.obstacles.blocked_by_obstacles`).

    Attributes
    ----------
    footprints_m
        Outlines in the network's local projection [m].
    bottom_m, top_m
        Lower and upper faces [m above ground].
    own
        Per station, the obstacle it stands on (-1: none), or None.
    """

    footprints_m: tuple[shapely.Geometry, ...]
    bottom_m: FloatArray
    top_m: FloatArray
    own: IntArray | None = None


def blocked_at_levels(
    network: Network, level_m: FloatArray, obstacles: Obstacles
) -> NDArray[np.bool_]:
    """Mask of directed segments whose cruise profile at ``level_m`` (one altitude per
    segment [m]) comes within the network's clearance of an obstacle."""
    seg = network.segments
    mask = np.zeros(len(seg), dtype=bool)
    pairs = np.column_stack([seg.src, seg.dst]).astype(np.int64)
    for altitude in np.unique(level_m):
        at = np.flatnonzero(level_m == altitude)
        mask[at] = blocked_by_obstacles(
            network.x,
            network.y,
            network.altitude_m,
            pairs[at],
            obstacles.footprints_m,
            obstacles.bottom_m,
            obstacles.top_m,
            network.clearance_m,
            float(altitude),
            obstacles.own,
        )
    return mask


def with_levels(
    network: Network, levels: FlightLevels | None, obstacles: Obstacles | None = None
) -> Network:
    """``network`` flown with flight levels (None: ``network`` itself).

    Every directed segment gets the level of its heading sector. Segments whose band at their
    level meets a zone they cross, or whose profile at their level meets one of ``obstacles``,
    are left out (both directions may differ: they fly different levels); levels never add a
    segment. ``segments.climb_m`` becomes each segment's profile gain (:func:`profile_climb_m`),
    which the energy model prices. Applying levels again to a
    levelled network is refused.

    Raises
    ------
    ValidationError
        If ``network`` already has levels.
    """
    if levels is None:
        return network
    if network.levels is not None:
        raise ValidationError("levels: the network already flies flight levels")
    seg = network.segments
    base = base_altitude_m(network)
    level = sector_of(compass_heading_deg(seg.heading_rad), levels.count)
    level_m = np.asarray(base + level * levels.spacing_m, dtype=np.float64)
    alt = network.altitude_m
    keep = np.ones(len(seg), dtype=bool)
    if network.zones and len(seg):
        pairs = np.column_stack([seg.src, seg.dst]).astype(np.int64)
        lo, hi = segment_bands(alt[seg.src], alt[seg.dst], None)
        lo, hi = np.minimum(lo, level_m), np.maximum(hi, level_m)
        keep = ~blocked_pairs(
            network.x,
            network.y,
            pairs,
            [z.polygon_m for z in network.zones],
            network.clearance_m,
            pair_bands=(lo, hi),
            zone_bands=network.zone_bands,
        )
    if obstacles is not None and len(seg):
        keep &= ~blocked_at_levels(network, level_m, obstacles)
    src, dst = seg.src[keep], seg.dst[keep]
    n = network.n_stations
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(src, minlength=n), out=indptr[1:])
    segments = Segments(
        indptr=indptr,
        src=src,
        dst=dst,
        geometric_length_m=seg.geometric_length_m[keep],
        heading_rad=seg.heading_rad[keep],
        climb_m=profile_climb_m(alt[src], alt[dst], level_m[keep]),
    )
    assignment = LevelAssignment(levels, base, level[keep])
    return dataclasses.replace(network, segments=segments, levels=assignment)


def levelled(
    network: Network, count: int | None, spacing_m: float = DEFAULT_LEVEL_SPACING_M
) -> Network:
    """``network`` with ``count`` flight levels ``spacing_m`` apart [m] (None: unchanged).

    Raises
    ------
    ValidationError
        For a count or spacing out of range (:class:`FlightLevels`).
    """
    return network if count is None else with_levels(network, FlightLevels(count, spacing_m))


def corridor_key(network: Network, u: int, v: int) -> tuple[int, int]:
    """The airspace resource of the corridor flown ``u -> v`` (station indices), as a pair.

    ``(min(u, v), max(u, v))``: both directions one resource, unless the network flies two or
    more levels, when each direction is its own level and its own resource ``(u, v)``.
    """
    lv = network.levels
    if lv is not None and lv.levels.count >= 2:
        return u, v
    return (u, v) if u < v else (v, u)


def leg_cruise_altitude_m(network: Network, segment: int) -> float | None:
    """Cruise altitude of a leg on directed ``segment`` of ``network`` [m above ground].

    The direction is the segment's (``segment`` indexes u->v, not v->u). On a network with
    levels (:func:`with_levels`): the altitude of the segment's level; without levels: the
    network's cruise altitude, or None (the straight line between the rooftops). For exports
    that fly each leg at its altitude.
    """
    n_seg = network.n_segments
    if (
        isinstance(segment, bool)
        or not isinstance(segment, int | np.integer)
        or not 0 <= int(segment) < n_seg
    ):
        raise ValidationError(f"segment: got {segment!r}, expected an index in [0, {n_seg})")
    lv = network.levels
    if lv is None:
        return network.cruise_altitude_m
    return lv.altitude_m(int(lv.segment_level[int(segment)]))


def leg_level(network: Network, origin: str, target: str) -> int | None:
    """Level of the leg ``origin -> target`` (station ids), or None without levels.

    Raises
    ------
    ValidationError
        If the network has no segment ``origin -> target``.
    """
    lv = network.levels
    if lv is None:
        return None
    k = network.segment_index(network.index(origin, "origin"), network.index(target, "target"))
    if k < 0:
        raise ValidationError(f"leg {origin}->{target}: no such segment in the levelled network")
    return int(lv.segment_level[k])
