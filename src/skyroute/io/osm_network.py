"""A skyway network from an OpenStreetMap extract and UAS-zone files.

Steps (each documented where it is implemented):

1. read buildings and no-fly features (:func:`skyroute.io.osm.read_osm`) and zone files
   (:func:`skyroute.io.geozones.read_zones`);
2. candidates: rooftops (the footprint's representative point) of buildings with a known height
   of at least ``min_height_m``, outside every zone grown by the clearance at the rooftop's
   height (a rooftop under a zone's floor stays a candidate);
3. line-of-sight links between candidates, with the same rule as the network's segments
   (:func:`skyroute.model.network.blocked_pairs`, altitude bands included) and clear of every
   building (:func:`skyroute.model.obstacles.blocked_by_obstacles`: the flown path, rooftop,
   climb to the cruise altitude, cruise, descent to the rooftop, clears each building's prism
   by ``clearance_m`` sideways, above and below; the two stations' own buildings excepted);
4. stations by greedy maximum coverage (:func:`skyroute.model.siting.greedy_coverage`) of
   every building within ``coverage_radius_m`` (default half the line-of-sight range);
5. the network: station altitude = building height [m above ground], ``pads_per_station``
   pads each, zones with their vertical limits, segments derived as for any network and then
   cut by the same building test in the network's own projection; the surviving segments
   are listed in the network file (explicit segments), so every later reader flies only
   those.

Buildings without a known height are obstacles too, at ``unknown_height_m`` (default: the
median of the known heights in the extract, so an untagged block is taken as a typical one);
they are never candidates.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from skyroute.errors import ValidationError
from skyroute.io._validate import finite_number
from skyroute.io.geozones import ZoneSet, read_zones
from skyroute.io.osm import DEFAULT_STOREY_HEIGHT_M, DEFAULT_ZONE_CATEGORIES, OsmExtract, read_osm
from skyroute.model.geo import LocalProjection
from skyroute.model.network import (
    DEFAULT_CLEARANCE_M,
    DEFAULT_LOS_RANGE_M,
    Network,
    blocked_pairs,
    candidate_pairs,
)
from skyroute.model.obstacles import blocked_by_obstacles
from skyroute.model.siting import greedy_coverage
from skyroute.model.vertical_limits import VerticalLimits, points_in_zones, segment_bands

DEFAULT_PADS = 2
"""Pads per station when not given."""

DEFAULT_MIN_SPACING_M = 50.0
"""Smallest distance between two stations when not given [m]."""


@dataclass(frozen=True, slots=True)
class OsmBuildOptions:
    """Settings of :func:`build_osm_network` (see the module docstring).

    Attributes
    ----------
    bbox
        ``(west, south, east, north)`` [deg], or None for the whole extract.
    stations
        Largest number of stations (None: until every coverable building is covered).
    min_height_m
        Lowest rooftop that may hold a station [m].
    pads_per_station
        Pads of every station.
    los_range_m, clearance_m
        Line-of-sight range, and clearance around no-fly zones (sideways) and buildings
        (sideways, above and below) [m].
    cruise_altitude_m
        Altitude segments fly at [m above ground], or None for rooftop-to-rooftop lines.
    coverage_radius_m
        Service radius of a station [m] (None: half ``los_range_m``).
    min_spacing_m
        Smallest distance between two stations [m].
    ground_elevation_m
        Ground height above mean sea level [m], needed when a zone limit is AMSL.
    storey_height_m
        Height of one storey for ``building:levels`` [m].
    zone_categories
        OSM no-fly categories (see :data:`skyroute.io.osm.ZONE_CATEGORIES`).
    seed
        Seed of the siting's tie-breaking.
    name
        Network name (None: the OSM file's stem).
    building_obstacles
        Whether buildings cut segments (False: only the zones do, as before buildings were
        obstacles; for comparison).
    unknown_height_m
        Obstacle height of a building without a known height [m] (None: the median of the
        known heights).
    """

    bbox: tuple[float, float, float, float] | None = None
    stations: int | None = None
    min_height_m: float = 0.0
    pads_per_station: int = DEFAULT_PADS
    los_range_m: float = DEFAULT_LOS_RANGE_M
    clearance_m: float = DEFAULT_CLEARANCE_M
    cruise_altitude_m: float | None = None
    coverage_radius_m: float | None = None
    min_spacing_m: float = DEFAULT_MIN_SPACING_M
    ground_elevation_m: float | None = None
    storey_height_m: float = DEFAULT_STOREY_HEIGHT_M
    zone_categories: tuple[str, ...] = DEFAULT_ZONE_CATEGORIES
    seed: int = 0
    name: str | None = None
    building_obstacles: bool = True
    unknown_height_m: float | None = None

    def __post_init__(self) -> None:
        def finite(label: str, value: float | None, lo: float, strict: bool = False) -> None:
            if value is None:
                return
            bad = not finite_number(value)
            bad = bad or (value <= lo if strict else value < lo)
            if bad:
                rel = ">" if strict else ">="
                raise ValidationError(
                    f"{label}: got {value!r}, expected a finite number {rel} {lo:g}"
                )

        finite("min_height_m", self.min_height_m, 0.0)
        finite("los_range_m", self.los_range_m, 0.0, strict=True)
        finite("clearance_m", self.clearance_m, 0.0)
        finite("cruise_altitude_m", self.cruise_altitude_m, 0.0)
        finite("coverage_radius_m", self.coverage_radius_m, 0.0, strict=True)
        finite("min_spacing_m", self.min_spacing_m, 0.0)
        finite("ground_elevation_m", self.ground_elevation_m, -500.0)
        finite("unknown_height_m", self.unknown_height_m, 0.0)
        if self.stations is not None and (not isinstance(self.stations, int) or self.stations < 1):
            raise ValidationError(f"stations: got {self.stations!r}, expected an integer >= 1")
        if not isinstance(self.pads_per_station, int) or self.pads_per_station < 1:
            raise ValidationError(
                f"pads_per_station: got {self.pads_per_station!r}, expected an integer >= 1"
            )


@dataclass(frozen=True)
class OsmBuild:
    """A built network and how it was made.

    Attributes
    ----------
    network
        The skyway network.
    extract
        What the OSM reader found.
    zone_sets
        What every zone file held.
    candidates
        Rooftops tall enough and outside the zones.
    candidates_in_zones
        Tall-enough rooftops left out because a zone covers them.
    covered_fraction
        Share of buildings within the coverage radius of a station.
    new_components
        Stations that had to start a new component during siting.
    read_s, geometry_s
        Wall time reading the OSM file, and everything after it (zones, siting, segments) [s].
    timed_zones
        Names of the zones with time windows.
    phases_s
        Wall time of each step after the OSM read: ``zones`` (zone files), ``candidates``
        (rooftops and their line-of-sight links), ``siting``, ``network`` (the segments) [s].
    links_cut_by_buildings, segments_cut_by_buildings
        Candidate links, and directed segments of the network, that clear every zone but
        not every building.
    unknown_height_m
        Obstacle height used for buildings without a known height [m].
    """

    network: Network
    extract: OsmExtract
    zone_sets: tuple[ZoneSet, ...]
    candidates: int
    candidates_in_zones: int
    covered_fraction: float
    new_components: int
    read_s: float
    geometry_s: float
    timed_zones: tuple[str, ...] = field(default=())
    phases_s: dict[str, float] = field(default_factory=dict)
    links_cut_by_buildings: int = 0
    segments_cut_by_buildings: int = 0
    unknown_height_m: float = 0.0


def _zone_list(
    extract: OsmExtract, zone_sets: Sequence[ZoneSet]
) -> list[tuple[str, shapely.Polygon, str, VerticalLimits, str]]:
    zones: list[tuple[str, shapely.Polygon, str, VerticalLimits, str]] = []
    for z in extract.zones:
        parts = (
            list(z.outline.geoms) if isinstance(z.outline, shapely.MultiPolygon) else [z.outline]
        )
        for k, part in enumerate(parts):
            label = f"{z.name} ({z.osm_id})" + (f" part {k + 1}" if len(parts) > 1 else "")
            reason = f"OpenStreetMap {z.tag}" + (" (clipped by the extract)" if z.clipped else "")
            zones.append((label, part, reason, VerticalLimits(), ""))
    for zs in zone_sets:
        for g in zs.zones:
            reason = ", ".join(x for x in (g.restriction, g.reason) if x)
            zones.append((g.name, g.outline, reason, g.limits, g.applicability))
    return zones


def _project(proj: LocalProjection, poly: shapely.Polygon) -> shapely.Polygon:
    """A lon/lat polygon in the local projection [m]."""

    def ring(coords: object) -> np.ndarray:
        pts = np.asarray(coords)
        x, y = proj.forward(pts[:, 0], pts[:, 1])
        return np.column_stack([x, y])

    return shapely.Polygon(ring(poly.exterior.coords), [ring(h.coords) for h in poly.interiors])


@dataclass(frozen=True)
class _Obstacles:
    """Every building as a prism in lon/lat, with its bottom and top [m above ground]."""

    footprints: list[shapely.Geometry]
    bottom_m: np.ndarray
    top_m: np.ndarray
    unknown_height_m: float

    @classmethod
    def of(cls, extract: OsmExtract, unknown_height_m: float | None) -> _Obstacles:
        known = [b.height_m for b in extract.buildings if b.height_m is not None]
        fill = unknown_height_m
        if fill is None:
            fill = float(np.median(known)) if known else 0.0
        top = np.array(
            [fill if b.height_m is None else b.height_m for b in extract.buildings], dtype=float
        )
        bottom = np.array([b.min_height_m for b in extract.buildings], dtype=float)
        return cls([b.footprint for b in extract.buildings], np.minimum(bottom, top), top, fill)

    def blocked(
        self,
        proj: LocalProjection,
        xy: tuple[np.ndarray, np.ndarray],
        altitude_m: np.ndarray,
        pairs: np.ndarray,
        own: np.ndarray,
        opt: OsmBuildOptions,
    ) -> np.ndarray:
        """Mask of ``pairs`` whose flown path meets a building (module docstring)."""
        if not opt.building_obstacles:
            return np.zeros(pairs.shape[0], dtype=bool)

        def forward(coords: np.ndarray) -> np.ndarray:
            return np.column_stack(proj.forward(coords[:, 0], coords[:, 1]))

        footprints_m = shapely.transform(np.asarray(self.footprints, dtype=object), forward)
        return blocked_by_obstacles(
            xy[0], xy[1], altitude_m, pairs, list(footprints_m), self.bottom_m, self.top_m,
            opt.clearance_m, opt.cruise_altitude_m, own,
        )


def build_osm_network(
    osm_path: str | Path,
    zone_files: Sequence[str | Path] = (),
    options: OsmBuildOptions | None = None,
) -> OsmBuild:
    """Build a skyway network from an OSM extract and zone files.

    Raises
    ------
    ValidationError
        For bad options, unreadable or malformed files, or an extract without candidates.
    """
    opt = options or OsmBuildOptions()
    extract = read_osm(
        osm_path,
        bbox=opt.bbox,
        zone_categories=opt.zone_categories,
        storey_height_m=opt.storey_height_m,
    )
    t0 = time.perf_counter()
    marks = [t0]
    zone_sets = tuple(read_zones(f) for f in zone_files)
    marks.append(time.perf_counter())
    zones = _zone_list(extract, zone_sets)
    limits = [z[3] for z in zones]
    if opt.ground_elevation_m is None:
        for z in zones:
            if z[3].uses_amsl:
                raise ValidationError(
                    f"ground_elevation_m: zone {z[0]!r} has AMSL limits ({z[3].describe()}); "
                    "give the ground's height above mean sea level [m]"
                )
    w, s, e, n = extract.bbox
    proj = LocalProjection.centred_on(np.array([w, e]), np.array([s, n]))
    obstacles = _Obstacles.of(extract, opt.unknown_height_m)
    demand = [shapely.point_on_surface(b.footprint) for b in extract.buildings]
    cands = [
        (i, b)
        for i, b in enumerate(extract.buildings)
        if b.height_m is not None and b.height_m >= opt.min_height_m
    ]
    if not cands:
        raise ValidationError(
            f"osm file {extract.source}: no building with a known height >= "
            f"{opt.min_height_m:g} m in the area (of {len(extract.buildings)} buildings)"
        )
    cand_lon = np.array([demand[i].x for i, _ in cands])
    cand_lat = np.array([demand[i].y for i, _ in cands])
    cand_alt = np.array([b.height_m for _, b in cands], dtype=np.float64)
    cx, cy = proj.forward(cand_lon, cand_lat)
    zones_m = [_project(proj, z[1]) for z in zones]
    bands = np.array([lim.band_m(opt.ground_elevation_m) for lim in limits]).reshape(-1, 2)
    hit_pts, _ = points_in_zones(
        cx, cy, cand_alt, zones_m, bands[:, 0], bands[:, 1], opt.clearance_m
    )
    ok = np.ones(len(cands), dtype=bool)
    ok[hit_pts] = False
    keep = np.flatnonzero(ok)
    cx, cy, cand_alt = cx[keep], cy[keep], cand_alt[keep]
    cands = [cands[k] for k in keep]
    pairs = candidate_pairs(cx, cy, opt.los_range_m)
    lo, hi = segment_bands(cand_alt[pairs[:, 0]], cand_alt[pairs[:, 1]], opt.cruise_altitude_m)
    blocked = blocked_pairs(
        cx,
        cy,
        pairs,
        zones_m,
        opt.clearance_m,
        pair_bands=(lo, hi),
        zone_bands=(bands[:, 0], bands[:, 1]),
    )
    own = np.array([i for i, _ in cands], dtype=np.int64)
    free = pairs[~blocked]
    by_buildings = obstacles.blocked(proj, (cx, cy), cand_alt, free, own, opt)
    links: list[list[int]] = [[] for _ in cands]
    for a, b in free[~by_buildings]:
        links[a].append(int(b))
        links[b].append(int(a))
    dlon = np.array([p.x for p in demand])
    dlat = np.array([p.y for p in demand])
    dx, dy = proj.forward(dlon, dlat)
    radius = opt.coverage_radius_m or opt.los_range_m / 2.0
    marks.append(time.perf_counter())
    siting = greedy_coverage(
        np.column_stack([cx, cy]),
        np.column_stack([dx, dy]),
        radius,
        links,
        max_stations=opt.stations,
        min_spacing_m=opt.min_spacing_m,
        seed=opt.seed,
    )
    chosen = list(siting.chosen)
    width = max(3, len(str(len(chosen))))
    ids = [f"S{k + 1:0{width}d}" for k in range(len(chosen))]
    names = [cands[c][1].name for c in chosen]
    marks.append(time.perf_counter())
    build_args: dict[str, Any] = dict(
        name=opt.name or Path(osm_path).name.split(".")[0],
        ids=ids,
        names=names,
        lon=cand_lon[keep][chosen],
        lat=cand_lat[keep][chosen],
        altitude_m=cand_alt[chosen],
        pads=np.full(len(chosen), opt.pads_per_station, dtype=np.int64),
        zones_lonlat=[(z[0], z[1], z[2]) for z in zones],
        zone_limits=limits,
        zone_applicability=[z[4] for z in zones],
        los_range_m=opt.los_range_m,
        clearance_m=opt.clearance_m,
        # Centred on the stations, as the network file will be when it is loaded again.
        projection=None,
        cruise_altitude_m=opt.cruise_altitude_m,
        ground_elevation_m=opt.ground_elevation_m,
    )
    net = Network.build(**build_args)
    cut = 0
    if opt.building_obstacles:
        seg = net.segments
        up = seg.src < seg.dst
        seg_pairs = np.column_stack([seg.src[up], seg.dst[up]])
        hit = obstacles.blocked(
            net.projection, (net.x, net.y), net.altitude_m, seg_pairs, own[chosen], opt
        )
        cut = 2 * int(hit.sum())
        build_args.update(projection=net.projection, explicit_pairs=seg_pairs[~hit])
        net = Network.build(**build_args)
    marks.append(time.perf_counter())
    geometry_s = marks[-1] - t0
    phases = dict(
        zip(("zones", "candidates", "siting", "network"), np.diff(marks).tolist(), strict=True)
    )
    return OsmBuild(
        network=net,
        extract=extract,
        zone_sets=zone_sets,
        candidates=len(cands),
        candidates_in_zones=int((~ok).sum()),
        covered_fraction=siting.covered_fraction,
        new_components=siting.new_components,
        read_s=extract.read_s,
        geometry_s=geometry_s,
        timed_zones=tuple(z[0] for z in zones if z[4]),
        phases_s=phases,
        links_cut_by_buildings=int(by_buildings.sum()),
        segments_cut_by_buildings=cut,
        unknown_height_m=obstacles.unknown_height_m,
    )


def build_report(built: OsmBuild) -> dict[str, Any]:
    """What a build found and made, as numbers and as readable lines."""
    ex, net = built.extract, built.network
    heights = [b for b in ex.buildings if b.height_m is not None]
    by_tag = sum(b.height_source == "height" for b in heights)
    by_parts = sum(b.height_source == "building:part" for b in heights)
    by_levels = len(heights) - by_tag - by_parts
    raised = sum(
        b.height_source == "building:part" and b.tag_height_m is not None for b in heights
    )
    raised_bottom = sum(b.min_height_m > 0 for b in ex.buildings)
    osm_cats: dict[str, int] = {}
    for z in ex.zones:
        osm_cats[z.category] = osm_cats.get(z.category, 0) + 1
    clipped = sum(z.clipped for z in ex.zones)
    comps = [len(c) for c in net.components()]
    files = [
        {
            "file": zs.source,
            "zones": len(zs.zones),
            "no_restriction_skipped": zs.skipped_no_restriction,
        }
        for zs in built.zone_sets
    ]
    banded = [z.name for z in net.zones if not z.limits.unlimited]
    report: dict[str, Any] = {
        "osm_file": ex.source,
        "bbox": list(ex.bbox),
        "buildings": len(ex.buildings),
        "buildings_with_height": len(heights),
        "heights_from_height_tag": by_tag,
        "heights_from_levels": by_levels,
        "heights_from_parts": by_parts,
        "heights_raised_by_parts": raised,
        "buildings_with_parts": sum(b.parts > 0 for b in ex.buildings),
        "orphan_parts": ex.orphan_parts,
        "buildings_raised_above_ground": raised_bottom,
        "unreadable_heights": ex.bad_heights,
        "unknown_height_m": round(built.unknown_height_m, 3),
        "links_cut_by_buildings": built.links_cut_by_buildings,
        "segments_cut_by_buildings": built.segments_cut_by_buildings,
        "osm_zones": len(ex.zones),
        "osm_zone_categories": osm_cats,
        "osm_zones_clipped": clipped,
        "zone_files": files,
        "zones": len(net.zones),
        "zones_with_vertical_limits": banded,
        "zones_with_time_windows": list(built.timed_zones),
        "candidates": built.candidates,
        "candidates_in_zones": built.candidates_in_zones,
        "stations": net.n_stations,
        "covered_fraction": round(built.covered_fraction, 4),
        "segments": net.n_segments,
        "components": len(comps),
        "component_sizes": comps,
        "read_s": round(built.read_s, 4),
        "geometry_s": round(built.geometry_s, 4),
    }
    lines = [
        f"read {ex.source}: {len(ex.buildings)} buildings, {len(heights)} with a height "
        f"({by_tag} from 'height', {by_levels} from 'building:levels', {by_parts} from "
        f"'building:part'; {raised} raised by a taller part; {ex.bad_heights} unreadable), "
        f"{len(ex.zones)} OSM no-fly features"
        + (f" ({', '.join(f'{k} {v}' for k, v in sorted(osm_cats.items()))})" if osm_cats else "")
        + (f", {clipped} clipped by the extract's edge" if clipped else ""),
    ]
    for f in files:
        skipped = f["no_restriction_skipped"]
        lines.append(
            f"zones file {f['file']}: {f['zones']} zones"
            + (f" ({skipped} NO_RESTRICTION zones skipped)" if skipped else "")
        )
    lines.append(
        f"no-fly zones: {len(net.zones)} ({len(banded)} with vertical limits)"
        + (
            f"; {len(built.timed_zones)} with time windows, treated as always active: "
            + ", ".join(built.timed_zones)
            if built.timed_zones
            else ""
        )
    )
    lines.append(
        f"candidates: {built.candidates} rooftops ({built.candidates_in_zones} left out inside "
        "zones at their height)"
    )
    if built.segments_cut_by_buildings or built.links_cut_by_buildings:
        lines.append(
            f"buildings as obstacles ({raised_bottom} raised above the ground, those without "
            f"a height taken as {built.unknown_height_m:.1f} m): "
            f"{built.links_cut_by_buildings} candidate links and "
            f"{built.segments_cut_by_buildings} segments cut"
        )
    lines.append(
        f"stations: {net.n_stations}, covering {100 * built.covered_fraction:.1f} % of the "
        f"buildings; segments: {net.n_segments}; components: {len(comps)} "
        f"(sizes {', '.join(map(str, comps[:10]))}{', ...' if len(comps) > 10 else ''})"
    )
    lines.append(f"time: OSM read {built.read_s:.3f} s, geometry {built.geometry_s:.3f} s")
    report["lines"] = lines
    return report
