"""UAS geographical zones from EUROCAE ED-269 JSON and from GeoJSON.

ED-269 ("Minimum Operational Performance Standard for UAS Geo-Fencing", EUROCAE 2020) is the
format in which European aviation authorities publish UAS geographical zones. A file is an
object whose ``features`` are zones (``UASZoneVersion``); each zone has one or more airspace
volumes (``geometry``), each a horizontal projection (a ``Polygon`` of [lon, lat] rings, as
in GeoJSON, or a ``Circle`` with a ``center`` [lon, lat] and a ``radius``) between a lower
and an upper limit in ``uomDimensions`` (``M`` or ``FT``), each referenced to ``AGL`` or
``AMSL``. The structure is checked with the ED-269 data types of the ``uas-standards``
package (``uas_standards.eurocae_ed269.ED269Schema``); the numbers are then checked here
(limits are read as given, not truncated to integers).

GeoJSON zones are a FeatureCollection of Polygon, MultiPolygon or Point features; a Point is a
circle whose ``radius`` property is in ``uomDimensions``. Limits are the ED-269 property names
(``lowerLimit``, ``lowerVerticalReference``, ``upperLimit``, ``upperVerticalReference``,
``uomDimensions``), which national GeoJSON publications reuse; a missing limit means the
surface (lower) or no limit (upper), a missing reference means AGL, a missing unit metres.

Every zone is a no-fly zone except those whose ``restriction`` is ``NO_RESTRICTION`` (they
are skipped and counted). Time windows (``applicability`` that is not permanent) are kept
with the zone and reported; the network treats such zones as always active.

Circles become polygons of :data:`CIRCLE_VERTICES` vertices drawn around the true circle
(circumscribed, so the polygon contains the whole circle), in an azimuthal equidistant
projection centred on the circle.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyproj
import shapely
from shapely.validation import explain_validity

from skyroute.errors import GeozoneFileError, ValidationError
from skyroute.io._validate import finite_number
from skyroute.model.vertical_limits import VerticalLimits

CIRCLE_VERTICES = 64
"""Vertices of the polygon drawn around a circular zone."""

FEET_M = 0.3048
"""One international foot [m]."""

_UNITS = {"M": 1.0, "FT": FEET_M}


@dataclass(frozen=True, slots=True)
class Geozone:
    """One no-fly zone read from a zones file.

    Attributes
    ----------
    name
        Zone name (with the volume number when a zone has several volumes).
    identifier
        The file's identifier of the zone ("" if none).
    outline
        Horizontal projection in WGS84 lon/lat [deg].
    limits
        Vertical limits.
    restriction
        ED-269 restriction (``PROHIBITED``, ``REQ_AUTHORISATION``, ``CONDITIONAL``) or "".
    reason
        Reasons, comma separated.
    applicability
        ED-269 ``applicability`` as JSON text when it has time windows, else "".
    """

    name: str
    identifier: str
    outline: shapely.Polygon
    limits: VerticalLimits
    restriction: str = ""
    reason: str = ""
    applicability: str = ""

    @property
    def timed(self) -> bool:
        """True when the zone is active only in time windows."""
        return bool(self.applicability)


@dataclass(frozen=True, slots=True)
class ZoneSet:
    """The zones of one file and what was left out."""

    source: str
    zones: tuple[Geozone, ...]
    skipped_no_restriction: int = 0


def circle_lonlat(lon: float, lat: float, radius_m: float) -> shapely.Polygon:
    """Polygon around the circle of ``radius_m`` [m] centred on ``(lon, lat)`` [deg]."""
    aeqd = pyproj.Proj(proj="aeqd", lat_0=lat, lon_0=lon, datum="WGS84")
    r = radius_m / math.cos(math.pi / CIRCLE_VERTICES)
    ang = np.linspace(0.0, 2 * math.pi, CIRCLE_VERTICES, endpoint=False)
    x, y = r * np.cos(ang), r * np.sin(ang)
    glon, glat = aeqd(x, y, inverse=True)
    return shapely.Polygon(np.column_stack([glon, glat]))


def _num(value: Any) -> bool:
    return finite_number(value)


def _position(where: str, pos: Any) -> tuple[float, float]:
    if not isinstance(pos, list | tuple) or len(pos) != 2 or not all(_num(v) for v in pos):
        raise ValidationError(f"{where}: got {pos!r}, expected [lon, lat] numbers")
    lon, lat = float(pos[0]), float(pos[1])
    if not (-180 <= lon <= 180 and -90 <= lat <= 90):
        raise ValidationError(
            f"{where}: got [{lon}, {lat}], expected lon in [-180, 180] and lat in [-90, 90]"
        )
    return lon, lat


def _polygon(where: str, rings: Any) -> shapely.Polygon:
    if not isinstance(rings, list) or not rings:
        raise ValidationError(f"{where}: got {rings!r}, expected a list of [lon, lat] rings")
    parsed = []
    for k, ring in enumerate(rings):
        if not isinstance(ring, list) or len(ring) < 4:
            raise ValidationError(f"{where}[{k}]: a ring needs at least 4 positions")
        pts = [_position(f"{where}[{k}][{j}]", p) for j, p in enumerate(ring)]
        if pts[0] != pts[-1]:
            raise ValidationError(f"{where}[{k}]: ring is not closed (first and last differ)")
        parsed.append(pts)
    poly = shapely.Polygon(parsed[0], parsed[1:])
    if not poly.is_valid:
        raise ValidationError(f"{where}: invalid polygon ({explain_validity(poly)})")
    return poly


def _limits(where: str, vol: dict[str, Any]) -> VerticalLimits:
    uom = vol.get("uomDimensions", "M")
    if uom not in _UNITS:
        raise ValidationError(f"{where}.uomDimensions: got {uom!r}, expected M or FT")
    scale = _UNITS[uom]
    values: dict[str, float | None] = {}
    for key in ("lowerLimit", "upperLimit"):
        value = vol.get(key)
        if value is not None and not _num(value):
            raise ValidationError(f"{where}.{key}: got {value!r}, expected a number [{uom}]")
        values[key] = None if value is None else float(value) * scale
    refs = {}
    for key in ("lowerVerticalReference", "upperVerticalReference"):
        ref = vol.get(key, "AGL")
        if ref not in ("AGL", "AMSL"):
            raise ValidationError(f"{where}.{key}: got {ref!r}, expected AGL or AMSL")
        refs[key] = ref
    try:
        return VerticalLimits(
            values["lowerLimit"],
            refs["lowerVerticalReference"],
            values["upperLimit"],
            refs["upperVerticalReference"],
        )
    except ValidationError as exc:
        raise ValidationError(f"{where}: {exc}") from None


def _radius_m(where: str, radius: Any, uom: str) -> float:
    if not _num(radius) or radius <= 0:
        raise ValidationError(f"{where}: got {radius!r}, expected a number > 0 [{uom}]")
    return float(radius) * _UNITS.get(uom, 1.0)


def _timed(applicability: Any) -> str:
    """The applicability as JSON text if it is not simply permanent."""
    if not applicability:
        return ""
    periods = applicability if isinstance(applicability, list) else [applicability]
    if all(isinstance(p, dict) and p.get("permanent") == "YES" for p in periods):
        return ""
    return json.dumps(applicability, sort_keys=True, separators=(",", ":"))


def _reason(value: Any) -> str:
    if isinstance(value, list):
        return ", ".join(str(v) for v in value)
    return "" if value is None else str(value)


def _check_ed269_numbers(features: list[Any]) -> None:
    """Limits and radii are finite numbers (checked before the schema, which truncates them)."""
    for i, feat in enumerate(features):
        volumes = feat.get("geometry") if isinstance(feat, dict) else None
        for k, vol in enumerate(volumes if isinstance(volumes, list) else []):
            if not isinstance(vol, dict):
                continue
            uom = vol.get("uomDimensions", "M")
            proj = vol.get("horizontalProjection")
            items = [("lowerLimit", vol), ("upperLimit", vol)]
            if isinstance(proj, dict):
                items.append(("radius", proj))
            for key, holder in items:
                value = holder.get(key)
                if value is not None and not _num(value):
                    where = f"features[{i}].geometry[{k}]" + (
                        ".horizontalProjection" if key == "radius" else ""
                    )
                    raise ValidationError(
                        f"{where}.{key}: got {value!r}, expected a number [{uom}]"
                    )


def parse_ed269(data: Any, source: str = "zones") -> ZoneSet:
    """Zones of a parsed ED-269 document.

    Raises
    ------
    GeozoneFileError
        Naming the first field that breaks the ED-269 schema or holds a bad value.
    """
    from uas_standards.eurocae_ed269 import ED269Schema

    if not isinstance(data, dict) or not isinstance(data.get("features"), list):
        raise GeozoneFileError(source, "expected an ED-269 object with a 'features' list")
    try:
        _check_ed269_numbers(data["features"])
    except ValidationError as exc:
        raise GeozoneFileError(source, str(exc)) from None
    try:
        ED269Schema.from_dict(data)
    except (ValueError, TypeError, KeyError, ArithmeticError) as exc:
        raise GeozoneFileError(source, f"not ED-269: {str(exc).splitlines()[0]}") from None
    zones: list[Geozone] = []
    skipped = 0
    for i, feat in enumerate(data["features"]):
        where = f"features[{i}]"
        if feat.get("restriction") == "NO_RESTRICTION":
            skipped += 1
            continue
        name = feat.get("name") or feat.get("identifier") or where
        volumes = feat["geometry"]
        if not volumes:
            raise GeozoneFileError(source, f"{where}.geometry: empty, expected at least 1 volume")
        for k, vol in enumerate(volumes):
            vwhere = f"{where}.geometry[{k}]"
            try:
                limits = _limits(vwhere, vol)
                proj = vol["horizontalProjection"]
                if proj["type"] == "Circle":
                    lon, lat = _position(
                        f"{vwhere}.horizontalProjection.center", proj.get("center")
                    )
                    radius = _radius_m(
                        f"{vwhere}.horizontalProjection.radius",
                        proj.get("radius"),
                        vol.get("uomDimensions", "M"),
                    )
                    outline = circle_lonlat(lon, lat, radius)
                else:
                    outline = _polygon(
                        f"{vwhere}.horizontalProjection.coordinates", proj.get("coordinates")
                    )
            except ValidationError as exc:
                raise GeozoneFileError(source, str(exc)) from None
            label = name if len(volumes) == 1 else f"{name} (volume {k + 1})"
            zones.append(
                Geozone(
                    label,
                    str(feat.get("identifier", "")),
                    outline,
                    limits,
                    str(feat.get("restriction", "")),
                    _reason(feat.get("reason")),
                    _timed(feat.get("applicability")),
                )
            )
    return ZoneSet(source, tuple(zones), skipped)


def parse_geojson_zones(data: Any, source: str = "zones") -> ZoneSet:
    """Zones of a parsed GeoJSON FeatureCollection (see the module docstring)."""
    if not isinstance(data, dict) or data.get("type") != "FeatureCollection":
        raise GeozoneFileError(source, "expected a GeoJSON FeatureCollection")
    features = data.get("features")
    if not isinstance(features, list):
        raise GeozoneFileError(source, "'features' is missing or not a list")
    zones: list[Geozone] = []
    skipped = 0
    for i, feat in enumerate(features):
        where = f"features[{i}]"
        try:
            if not isinstance(feat, dict) or feat.get("type") != "Feature":
                raise ValidationError(f"{where}: expected a GeoJSON Feature")
            props = feat.get("properties") or {}
            geom = feat.get("geometry")
            if not isinstance(props, dict) or not isinstance(geom, dict):
                raise ValidationError(f"{where}: missing 'properties' or 'geometry' object")
            if props.get("restriction") == "NO_RESTRICTION":
                skipped += 1
                continue
            name = props.get("name") or props.get("identifier")
            if not isinstance(name, str) or not name.strip():
                raise ValidationError(
                    f"{where}.properties.name: got {name!r}, expected a non-empty string"
                )
            limits = _limits(f"{where}.properties", props)
            gtype = geom.get("type")
            coords = geom.get("coordinates")
            if gtype == "Point":
                lon, lat = _position(f"{where}.geometry.coordinates", coords)
                radius = _radius_m(
                    f"{where}.properties.radius",
                    props.get("radius"),
                    props.get("uomDimensions", "M"),
                )
                outlines = [circle_lonlat(lon, lat, radius)]
            elif gtype == "Polygon":
                outlines = [_polygon(f"{where}.geometry.coordinates", coords)]
            elif gtype == "MultiPolygon":
                if not isinstance(coords, list) or not coords:
                    raise ValidationError(f"{where}.geometry.coordinates: expected polygons")
                outlines = [
                    _polygon(f"{where}.geometry.coordinates[{k}]", c) for k, c in enumerate(coords)
                ]
            else:
                raise ValidationError(
                    f"{where}.geometry.type: got {gtype!r}, expected Polygon, MultiPolygon or "
                    "Point (a circle with a 'radius' property)"
                )
        except ValidationError as exc:
            raise GeozoneFileError(source, str(exc)) from None
        for k, outline in enumerate(outlines):
            zones.append(
                Geozone(
                    name if len(outlines) == 1 else f"{name} (part {k + 1})",
                    str(props.get("identifier", "")),
                    outline,
                    limits,
                    str(props.get("restriction", "")),
                    _reason(props.get("reason")),
                    _timed(props.get("applicability")),
                )
            )
    return ZoneSet(source, tuple(zones), skipped)


def read_zones(path: str | Path) -> ZoneSet:
    """Read a zones file: GeoJSON when it is a ``FeatureCollection``, else ED-269.

    Raises
    ------
    GeozoneFileError
        One line naming the file, the field and the problem.
    """
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise GeozoneFileError(str(p), f"cannot read ({exc.strerror})") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise GeozoneFileError(str(p), f"not valid JSON ({exc.msg} at line {exc.lineno})") from exc
    if isinstance(data, dict) and data.get("type") == "FeatureCollection":
        return parse_geojson_zones(data, str(p))
    return parse_ed269(data, str(p))
