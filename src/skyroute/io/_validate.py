"""Validation of network features: every problem found, one message each, naming the feature."""

from __future__ import annotations

import math
from typing import Any, TypeGuard

import numpy as np
import shapely
from shapely.validation import explain_validity

from skyroute.errors import ValidationError, show
from skyroute.model.bounds import MAX_PADS_PER_STATION
from skyroute.model.geo import LocalProjection
from skyroute.model.vertical_limits import REFERENCES, VerticalLimits, bands_meet


def finite_number(value: Any) -> TypeGuard[int | float]:
    """Whether ``value`` is an int or a float (not a bool) of finite value.

    An int too large for a float is not: JSON has no size limit on integers, and both
    ``math.isfinite`` and ``numpy.isfinite`` raise on one (``numpy`` already past 2**63).
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def feature_label(i: int, props: dict[str, Any]) -> str:
    """How a feature is named in messages: its id or name, and its position."""
    if isinstance(props.get("id"), str):
        return f"station {show(props['id'])} (feature {i})"
    if isinstance(props.get("name"), str):
        return f"feature {i} ({show(props['name'])})"
    return f"feature {i}"


def check_position(label: str, coords: Any, problems: list[str]) -> tuple[float, float] | None:
    """A [lon, lat] position, or None after recording why it is not one."""
    if not isinstance(coords, list | tuple) or len(coords) < 2:
        problems.append(f"{label}: coordinates {show(coords)}, expected [lon, lat]")
        return None
    lon, lat = coords[0], coords[1]
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in (lon, lat)):
        problems.append(f"{label}: coordinates {show(coords)}, expected numbers [lon, lat]")
        return None
    if not (finite_number(lon) and finite_number(lat)):
        problems.append(f"{label}: coordinates {show(coords)} are not finite")
        return None
    if not -90.0 <= lat <= 90.0 or not -180.0 <= lon <= 180.0:
        hint = " (lon and lat look swapped)" if -90 <= lon <= 90 and -180 <= lat <= 180 else ""
        problems.append(
            f"{label}: coordinates [{lon}, {lat}] out of range, expected lon in [-180, 180] "
            f"and lat in [-90, 90]{hint}"
        )
        return None
    return float(lon), float(lat)


def check_station_props(label: str, props: dict[str, Any], problems: list[str]) -> bool:
    """Record problems of a station's properties; True if usable."""
    ok = True
    sid = props.get("id")
    if not isinstance(sid, str) or not sid.strip():
        problems.append(f"{label}: property 'id' is {show(sid)}, expected a non-empty string")
        ok = False
    name = props.get("name", sid)
    if not isinstance(name, str):
        problems.append(f"{label}: property 'name' is {show(name)}, expected a string")
        ok = False
    alt = props.get("altitude_m")
    if not finite_number(alt):
        problems.append(
            f"{label}: property 'altitude_m' is {show(alt)}, expected a finite number [m]"
        )
        ok = False
    elif not -500.0 <= alt <= 9000.0:
        problems.append(f"{label}: property 'altitude_m' is {show(alt)}, expected -500 to 9000 m")
        ok = False
    pads = props.get("pads")
    if not isinstance(pads, int) or isinstance(pads, bool):
        problems.append(f"{label}: property 'pads' is {show(pads)}, expected an integer >= 0")
        ok = False
    elif not 0 <= pads <= MAX_PADS_PER_STATION:
        problems.append(
            f"{label}: property 'pads' is {show(pads)}, expected an integer from 0 to "
            f"{MAX_PADS_PER_STATION}"
        )
        ok = False
    return ok


def check_polygon(
    label: str, geometry: dict[str, Any], problems: list[str]
) -> shapely.Polygon | None:
    """A valid shapely polygon from a GeoJSON Polygon geometry, or None."""
    rings = geometry.get("coordinates")
    if not isinstance(rings, list) or not rings:
        problems.append(f"{label}: Polygon has no coordinates")
        return None
    checked: list[list[tuple[float, float]]] = []
    for ring in rings:
        if not isinstance(ring, list) or len(ring) < 4:
            problems.append(f"{label}: a polygon ring needs at least 4 positions")
            return None
        pts = []
        for pos in ring:
            p = check_position(label, pos, problems)
            if p is None:
                return None
            pts.append(p)
        if pts[0] != pts[-1]:
            problems.append(
                f"{label}: polygon ring is not closed (first and last positions differ)"
            )
            return None
        checked.append(pts)
    poly = shapely.Polygon(checked[0], checked[1:])
    if not poly.is_valid:
        problems.append(f"{label}: invalid polygon ({explain_validity(poly)})")
        return None
    return poly


def check_swapped_outliers(
    ids: list[str], lon: list[float], lat: list[float], problems: list[str], limit_km: float = 200.0
) -> None:
    """Flag stations far from the others whose swapped coordinates would fit (lat/lon swap)."""
    if len(ids) < 3:
        return
    mlon, mlat = float(np.median(lon)), float(np.median(lat))
    proj = LocalProjection(mlon, mlat)
    x, y = proj.forward(lon, lat)
    far = np.hypot(x, y) > limit_km * 1000.0
    for i in np.flatnonzero(far):
        hint = ""
        if -90 <= lon[i] <= 90:
            sx, sy = proj.forward([lat[i]], [lon[i]])
            if math.hypot(float(sx[0]), float(sy[0])) <= limit_km * 1000.0:
                hint = "; lon and lat look swapped"
        problems.append(
            f"station {show(ids[i])}: [{lon[i]}, {lat[i]}] lies more than {limit_km:.0f} km "
            f"from the network's median position [{mlon:.5f}, {mlat:.5f}]{hint}"
        )


def check_stations_outside_zones(
    ids: list[str],
    x: np.ndarray,
    y: np.ndarray,
    zones: list[tuple[str, shapely.Polygon]],
    clearance_m: float,
    problems: list[str],
    *,
    altitude_m: np.ndarray | None = None,
    zone_bands: tuple[np.ndarray, np.ndarray] | None = None,
) -> None:
    """Flag stations inside a no-fly zone or within its clearance margin (projected zones).

    With ``altitude_m`` and ``zone_bands`` [m above ground], a station counts only if its
    altitude lies within the zone's band (a rooftop under a zone's floor is allowed).
    """
    if not zones:
        return
    tree = shapely.STRtree([z for _, z in zones])
    points = shapely.points(np.column_stack([x, y]))
    hit = tree.query(points, predicate="dwithin", distance=clearance_m)
    if altitude_m is not None and zone_bands is not None:
        alt = altitude_m[hit[0]]
        hit = hit[:, bands_meet(alt, alt, zone_bands[0][hit[1]], zone_bands[1][hit[1]])]
    for si, zi in sorted(zip(hit[0].tolist(), hit[1].tolist(), strict=True)):
        name, zone = zones[zi]
        where = (
            "inside" if zone.contains(points[si]) else f"within the {clearance_m} m clearance of"
        )
        problems.append(f"station {show(ids[si])}: lies {where} no-fly zone {show(name)}")


def check_zone_limits(
    label: str, props: dict[str, Any], ground_elevation_m: float | None, problems: list[str]
) -> VerticalLimits | None:
    """A zone's vertical limits from its properties, or None after recording the problem."""
    values: dict[str, float | None] = {}
    refs: dict[str, str] = {}
    ok = True
    for end in ("lower", "upper"):
        value = props.get(f"{end}_limit_m")
        if value is not None and not finite_number(value):
            problems.append(
                f"{label}: property '{end}_limit_m' is {show(value)}, expected a finite number [m] "
                "or null"
            )
            ok = False
        else:
            values[end] = None if value is None else float(value)
        ref = props.get(f"{end}_reference", "AGL")
        if ref not in REFERENCES:
            problems.append(
                f"{label}: property '{end}_reference' is {show(ref)}, expected one of "
                f"{', '.join(REFERENCES)}"
            )
            ok = False
        refs[end] = str(ref)
    if not ok:
        return None
    try:
        limits = VerticalLimits(values["lower"], refs["lower"], values["upper"], refs["upper"])
    except ValidationError as exc:
        problems.append(f"{label}: {exc}")
        return None
    if limits.uses_amsl and ground_elevation_m is None:
        problems.append(
            f"{label}: limits are AMSL ({limits.describe()}), but the collection has no "
            "'ground_elevation_m' to compare them with rooftop heights"
        )
        return None
    return limits
