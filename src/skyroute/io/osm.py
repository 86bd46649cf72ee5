"""Building footprints and no-fly features from OpenStreetMap extracts.

The reader is pyosmium, the Python bindings of libosmium (https://osmcode.org/pyosmium/): it
reads ``.osm.pbf`` and ``.osm`` (XML) files and assembles closed ways and multipolygon
relations into polygons. OpenStreetMap data is (c) OpenStreetMap contributors, available
under the Open Database License (ODbL 1.0, https://www.openstreetmap.org/copyright).

Heights
-------
Each outline, a ``building`` or a ``building:part`` (OSM's Simple 3D Buildings scheme), has a
top and a bottom [m above ground]:

- top: its ``height`` tag (metres; feet when written ``40 ft`` or ``40'``), which runs from the
  ground to the top of the roof; else ``building:levels`` times the storey height (default
  :data:`DEFAULT_STOREY_HEIGHT_M`, 3 m, the figure Mapbox Streets uses to turn OSM levels into
  heights) plus the roof, ``roof:height`` or else ``roof:levels`` storeys (levels count the
  floors under the roof, as the scheme defines them);
- bottom: its ``min_height`` tag, else ``building:min_level`` storeys, else 0 (the ground). A
  bottom above 0 is a structure raised on supports, such as a bridge, that a path may pass
  beneath.

A building's parts are the ``building:part`` outlines whose representative point lies inside
its footprint (each part belongs to at most one building, the first such in the file). The
building's height is the highest of its own top and its parts' tops (source
``"building:part"`` when a part sets it); its bottom is the lowest of its parts' bottoms and,
if its own tags give it a height, its own bottom. The station on a roof sits at that height,
and the building is an obstacle as tall as its tallest part over its whole footprint
(conservative: where a part stands in the outline is not used). A part inside no building
is counted in :attr:`OsmExtract.orphan_parts` and not used.

A tag that is present but not a positive length is counted in :attr:`OsmExtract.bad_heights`
and skipped (the next rule applies; with neither, the building has no height and is not a
candidate rooftop, though it still counts as a place to serve). Buildings cut by the extract's
edge (nodes missing) cannot be assembled by libosmium and are left out.

No-fly features
---------------
:data:`ZONE_CATEGORIES` lists, per category, the tags that select a feature and the radius of
the circle drawn around a feature mapped as a single node. The categories are those that
UAS geographical-zone rules commonly name (for example Germany's LuftVO section 21h: aerodromes,
military sites, prisons, power plants, hospitals, government and diplomatic premises). The
first four (:data:`DEFAULT_ZONE_CATEGORIES`) are used unless others are asked for. A closed
way cut by the extract's edge (some of its nodes missing) is kept as the polygon of the nodes
that are present and flagged ``clipped``.
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Protocol

import numpy as np
import shapely
import shapely.wkb

from skyroute.errors import ValidationError
from skyroute.io.geozones import circle_lonlat

DEFAULT_STOREY_HEIGHT_M = 3.0
"""Height of one storey when only ``building:levels`` is known [m]."""

FEET_M = 0.3048
"""One international foot [m]."""

OSM_SUFFIXES = (".osm.pbf", ".pbf", ".osm", ".osm.gz", ".osm.bz2")
"""File endings pyosmium reads (PBF, and OSM XML plain or compressed)."""


@dataclass(frozen=True, slots=True)
class ZoneCategory:
    """Tags that make an OSM feature a no-fly zone.

    Attributes
    ----------
    name
        Category name (used on the command line).
    tags
        ``(key, value)`` pairs; value ``"*"`` matches any value except ``no``.
    node_radius_m
        Radius of the circle around a feature mapped as a node [m].
    reason
        Why such sites are closed (copied into the zone's ``reason``).
    """

    name: str
    tags: tuple[tuple[str, str], ...]
    node_radius_m: float
    reason: str


ZONE_CATEGORIES: Mapping[str, ZoneCategory] = MappingProxyType(
    {
        c.name: c
        for c in (
            ZoneCategory(
                "aerodrome",
                (("aeroway", "aerodrome"), ("aeroway", "airstrip")),
                1000.0,
                "aerodrome",
            ),
            ZoneCategory(
                "heliport", (("aeroway", "heliport"), ("aeroway", "helipad")), 100.0, "heliport"
            ),
            ZoneCategory(
                "military", (("landuse", "military"), ("military", "*")), 100.0, "military site"
            ),
            ZoneCategory("prison", (("amenity", "prison"),), 100.0, "prison"),
            ZoneCategory(
                "government",
                (("office", "government"), ("government", "*")),
                50.0,
                "government premises",
            ),
            ZoneCategory(
                "diplomatic",
                (("amenity", "embassy"), ("office", "diplomatic"), ("diplomatic", "*")),
                50.0,
                "diplomatic premises",
            ),
            ZoneCategory(
                "power",
                (("power", "plant"), ("power", "substation")),
                50.0,
                "power installation",
            ),
            ZoneCategory("hospital", (("amenity", "hospital"),), 100.0, "hospital"),
        )
    }
)
"""Every known no-fly category, by name."""

DEFAULT_ZONE_CATEGORIES = ("aerodrome", "heliport", "military", "prison")
"""Categories used when none are asked for."""


@dataclass(frozen=True, slots=True)
class Building:
    """One building footprint.

    Attributes
    ----------
    osm_id
        ``way/ID`` or ``relation/ID``.
    name
        Its ``name`` tag, else its address, else ``osm_id``.
    footprint
        Outline in WGS84 lon/lat [deg].
    height_m
        Height from the ground to the top of the roof [m], or None when unknown.
    height_source
        ``"height"``, ``"building:levels"``, ``"building:part"`` (a part is taller than the
        outline's own tags, or the only one with a height) or ``""`` (unknown).
    min_height_m
        Height of its lowest face above the ground [m] (0: it stands on the ground).
    tag_height_m
        Height from the outline's own tags, before its parts [m], or None.
    parts
        Number of ``building:part`` outlines assigned to it.
    """

    osm_id: str
    name: str
    footprint: shapely.Polygon | shapely.MultiPolygon
    height_m: float | None
    height_source: str
    min_height_m: float = 0.0
    tag_height_m: float | None = None
    parts: int = 0


@dataclass(frozen=True, slots=True)
class OsmZone:
    """One no-fly feature.

    Attributes
    ----------
    osm_id
        ``node/ID``, ``way/ID`` or ``relation/ID``.
    name
        Its ``name`` tag, else ``osm_id``.
    category
        The :data:`ZONE_CATEGORIES` entry that selected it.
    tag
        The ``key=value`` tag that matched.
    outline
        Outline in WGS84 lon/lat [deg] (a circle for a node).
    clipped
        True when some of its nodes lie outside the extract.
    """

    osm_id: str
    name: str
    category: str
    tag: str
    outline: shapely.Polygon | shapely.MultiPolygon
    clipped: bool = False


@dataclass(frozen=True, slots=True)
class OsmExtract:
    """What :func:`read_osm` found.

    Attributes
    ----------
    source
        The file read.
    bbox
        ``(west, south, east, north)`` [deg]: the ``bbox`` asked for, else the extent of
        everything read.
    buildings, zones
        Buildings whose footprint lies in ``bbox`` (by its representative point); no-fly
        features meeting ``bbox``.
    bad_heights
        Outlines (buildings and parts) whose ``height`` or ``building:levels`` tag is not a
        positive number.
    read_s
        Wall time spent reading the file [s].
    orphan_parts
        ``building:part`` outlines inside no building (not used).
    """

    source: str
    bbox: tuple[float, float, float, float]
    buildings: tuple[Building, ...]
    zones: tuple[OsmZone, ...]
    bad_heights: int
    read_s: float
    orphan_parts: int = 0


class Tags(Protocol):
    """What the reader needs of a tag list (a dict, or pyosmium's ``TagList``)."""

    def __contains__(self, key: str, /) -> bool: ...

    def __getitem__(self, key: str) -> str: ...

    def get(self, key: str, default: str | None = None) -> str | None:
        """The value of ``key``, or ``default``."""
        ...


_LENGTH = re.compile(r"^\s*([0-9]+(?:[.,][0-9]+)?)\s*(m|metres|meters|ft|feet|')?\s*$", re.I)
_FEET_INCHES = re.compile(r"^\s*([0-9]+)\s*'\s*([0-9]+(?:\.[0-9]+)?)\s*\"\s*$")


def parse_height_m(text: str) -> float | None:
    """A length tag in metres, or None if it is not a positive length.

    Accepts ``"12"``, ``"12.5"``, ``"12,5"``, ``"12 m"``, ``"40 ft"``, ``"40'"`` and
    ``"40'6\""`` (feet and inches), as OSM's ``height`` documentation allows.
    """
    m = _FEET_INCHES.match(text)
    if m:
        value = (float(m.group(1)) + float(m.group(2)) / 12.0) * FEET_M
    else:
        m = _LENGTH.match(text)
        if not m:
            return None
        value = float(m.group(1).replace(",", "."))
        unit = (m.group(2) or "m").lower()
        if unit in ("ft", "feet", "'"):
            value *= FEET_M
    return value if math.isfinite(value) and value > 0 else None


def _levels(tags: Tags, key: str) -> float | None:
    """A level count tag as a number >= 0, None if absent, NaN if unreadable."""
    if key not in tags:
        return None
    text = tags[key].strip().replace(",", ".")
    try:
        value = float(text)
    except ValueError:
        return math.nan
    return value if math.isfinite(value) and value >= 0 else math.nan


def building_height(tags: Tags, storey_height_m: float) -> tuple[float | None, str, bool]:
    """``(top [m] or None, source tag, bad)`` of one outline from its tags (module docstring)."""
    bad = False
    if "height" in tags:
        h = parse_height_m(tags["height"])
        if h is not None:
            return h, "height", False
        bad = True
    levels = _levels(tags, "building:levels")
    if levels is not None:
        if math.isfinite(levels) and levels > 0:
            roof = parse_height_m(tags["roof:height"]) if "roof:height" in tags else None
            if roof is None:
                roof_levels = _levels(tags, "roof:levels")
                roof_levels = roof_levels if roof_levels is not None else 0.0
                roof = roof_levels * storey_height_m if math.isfinite(roof_levels) else 0.0
            return levels * storey_height_m + roof, "building:levels", bad
        bad = True
    return None, "", bad


def building_base(tags: Tags, storey_height_m: float) -> float:
    """Bottom of one outline [m above ground]: ``min_height``, else ``building:min_level``."""
    if "min_height" in tags:
        h = parse_height_m(tags["min_height"])
        if h is not None:
            return h
    levels = _levels(tags, "building:min_level")
    if levels is not None and math.isfinite(levels):
        return levels * storey_height_m
    return 0.0


@dataclass(frozen=True, slots=True)
class _Part:
    footprint: shapely.Polygon | shapely.MultiPolygon
    top_m: float | None
    bottom_m: float


def _with_parts(
    buildings: list[Building], parts: list[_Part]
) -> tuple[list[Building], int]:
    """Buildings raised to their tallest part (module docstring), and the orphan count."""
    if not parts or not buildings:
        return buildings, len(parts)
    tree = shapely.STRtree([b.footprint for b in buildings])
    points = shapely.point_on_surface([p.footprint for p in parts])
    part_idx, bld_idx = tree.query(points, predicate="within")
    owner = np.full(len(parts), -1, dtype=np.int64)
    # the first building (lowest index) holding each part's point
    for pk, bk in sorted(zip(part_idx.tolist(), bld_idx.tolist(), strict=True), reverse=True):
        owner[pk] = bk
    by_building: dict[int, list[_Part]] = {}
    for pk, bk in enumerate(owner.tolist()):
        if bk >= 0:
            by_building.setdefault(bk, []).append(parts[pk])
    out = list(buildings)
    for bk, mine in by_building.items():
        b = buildings[bk]
        tops = [p.top_m for p in mine if p.top_m is not None]
        top, source = b.height_m, b.height_source
        if tops and (top is None or max(tops) > top):
            top, source = max(tops), "building:part"
        own_bottom = [b.min_height_m] if b.tag_height_m is not None else []
        bottom = min([*own_bottom, *(p.bottom_m for p in mine)])
        out[bk] = dataclasses.replace(
            b, height_m=top, height_source=source, min_height_m=bottom, parts=len(mine)
        )
    return out, int((owner < 0).sum())


def _match(tags: Tags, categories: Sequence[ZoneCategory]) -> tuple[str, str] | None:
    for cat in categories:
        for key, value in cat.tags:
            got = tags.get(key)
            if got is None:
                continue
            if (value == "*" and got != "no") or got == value:
                return cat.name, f"{key}={got}"
    return None


def _label(tags: Tags, osm_id: str) -> str:
    if tags.get("name"):
        return tags["name"]
    street, number = tags.get("addr:street"), tags.get("addr:housenumber")
    if street:
        return f"{street} {number}" if number else street
    return osm_id


def _polygonal(geom: shapely.Geometry) -> shapely.Polygon | shapely.MultiPolygon | None:
    """The polygonal part of a geometry, made valid: a Polygon if it is one piece."""
    geom = shapely.make_valid(geom)
    parts = [g for g in shapely.get_parts(geom) if isinstance(g, shapely.Polygon) and g.area > 0]
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts)


def _check_bbox(bbox: Sequence[float] | None) -> tuple[float, float, float, float] | None:
    if bbox is None:
        return None
    if len(bbox) != 4 or not all(math.isfinite(v) for v in bbox):
        raise ValidationError(f"bbox: got {list(bbox)!r}, expected four numbers W,S,E,N [deg]")
    w, s, e, n = (float(v) for v in bbox)
    if not (-180 <= w < e <= 180 and -90 <= s < n <= 90):
        raise ValidationError(
            f"bbox: got {w},{s},{e},{n}, expected W < E in [-180, 180] and S < N in [-90, 90]"
        )
    return w, s, e, n


def read_osm(
    path: str | Path,
    *,
    bbox: Sequence[float] | None = None,
    zone_categories: Iterable[str] = DEFAULT_ZONE_CATEGORIES,
    storey_height_m: float = DEFAULT_STOREY_HEIGHT_M,
) -> OsmExtract:
    """Read buildings and no-fly features from an OSM file.

    Parameters
    ----------
    path
        ``.osm.pbf`` or ``.osm`` file.
    bbox
        ``(west, south, east, north)`` [deg] to keep, or None for the whole file. A building
        is kept if its footprint's representative point lies inside, a zone if it meets it.
    zone_categories
        Names from :data:`ZONE_CATEGORIES`.
    storey_height_m
        Height of one storey [m] for buildings known only by ``building:levels``.

    Raises
    ------
    ValidationError
        For an unreadable or malformed file, an unknown category or a bad ``bbox``.
    """
    import osmium

    box = _check_bbox(bbox)
    cats = []
    for name in zone_categories:
        if name not in ZONE_CATEGORIES:
            raise ValidationError(
                f"zone category: unknown name {name!r}; valid names: {', '.join(ZONE_CATEGORIES)}"
            )
        cats.append(ZONE_CATEGORIES[name])
    if not math.isfinite(storey_height_m) or storey_height_m <= 0:
        raise ValidationError(
            f"storey_height_m: got {storey_height_m!r}, expected a finite number > 0 [m]"
        )
    p = Path(path)
    if not p.is_file():
        raise ValidationError(f"osm file {p}: not found")
    if not p.name.lower().endswith(OSM_SUFFIXES):
        raise ValidationError(f"osm file {p}: expected a file ending in {', '.join(OSM_SUFFIXES)}")

    keys = sorted({"building", "building:part"} | {k for c in cats for k, _ in c.tags})
    wkb = osmium.geom.WKBFactory()
    t0 = time.perf_counter()
    buildings: list[Building] = []
    parts: list[_Part] = []
    zones: list[OsmZone] = []
    way_zones: dict[int, tuple[str, str, str, list[tuple[float, float]], bool]] = {}
    areas_from_ways: set[int] = set()
    bad = 0
    try:
        fp = (
            osmium.FileProcessor(str(p))
            .with_areas(osmium.filter.KeyFilter(*keys))
            .with_filter(osmium.filter.KeyFilter(*keys))
        )
        for obj in fp:
            tags = obj.tags  # read in place: copying every tag list costs more than the parse
            if isinstance(obj, osmium.osm.Area):
                osm_id = f"{'way' if obj.from_way() else 'relation'}/{obj.orig_id()}"
                if obj.from_way():
                    areas_from_ways.add(obj.orig_id())
                try:
                    geom = _polygonal(shapely.wkb.loads(wkb.create_multipolygon(obj), hex=True))
                except (RuntimeError, shapely.errors.GEOSException):
                    geom = None
                if geom is None:
                    continue
                if "building" in tags and tags["building"] != "no":
                    h, src, is_bad = building_height(tags, storey_height_m)
                    bad += is_bad
                    base = building_base(tags, storey_height_m)
                    label = _label(tags, osm_id)
                    buildings.append(Building(osm_id, label, geom, h, src, base, h))
                elif "building:part" in tags and tags["building:part"] != "no":
                    h, _, is_bad = building_height(tags, storey_height_m)
                    bad += is_bad
                    parts.append(_Part(geom, h, building_base(tags, storey_height_m)))
                hit = _match(tags, cats)
                if hit:
                    zones.append(OsmZone(osm_id, _label(tags, osm_id), hit[0], hit[1], geom))
            elif isinstance(obj, osmium.osm.Node):
                hit = _match(tags, cats)
                if hit and obj.location.valid():
                    radius = ZONE_CATEGORIES[hit[0]].node_radius_m
                    osm_id = f"node/{obj.id}"
                    circle = circle_lonlat(obj.location.lon, obj.location.lat, radius)
                    zones.append(OsmZone(osm_id, _label(tags, osm_id), hit[0], hit[1], circle))
            elif isinstance(obj, osmium.osm.Way) and obj.is_closed():
                hit = _match(tags, cats)
                if hit:
                    pts = [(n.lon, n.lat) for n in obj.nodes if n.location.valid()]
                    way_zones[obj.id] = (
                        _label(tags, f"way/{obj.id}"),
                        hit[0],
                        hit[1],
                        pts,
                        len(pts) < len(obj.nodes),
                    )
    except RuntimeError as exc:
        raise ValidationError(f"osm file {p}: cannot read ({exc})") from exc
    for way_id, (name, cat, tag, pts, clipped) in way_zones.items():
        if way_id in areas_from_ways or len(pts) < 3:
            continue
        poly = _polygonal(shapely.Polygon(pts))
        if poly is not None:
            zones.append(OsmZone(f"way/{way_id}", name, cat, tag, poly, clipped))
    buildings, orphans = _with_parts(buildings, parts)
    read_s = time.perf_counter() - t0
    if box is None:
        shapes = [x.footprint for x in buildings] + [z.outline for z in zones]
        if not shapes:
            raise ValidationError(f"osm file {p}: no building or no-fly feature in the file")
        b = shapely.total_bounds(shapes)
        box = (float(b[0]), float(b[1]), float(b[2]), float(b[3]))
        return OsmExtract(str(p), box, tuple(buildings), tuple(zones), bad, read_s, orphans)
    area = shapely.box(*box)
    kept_b = tuple(x for x in buildings if area.contains(shapely.point_on_surface(x.footprint)))
    kept_z = tuple(z for z in zones if area.intersects(z.outline))
    return OsmExtract(str(p), box, kept_b, kept_z, bad, read_s, orphans)
