"""Reading and writing networks as GeoJSON FeatureCollections (RFC 7946).

Stations are Point features with properties ``id`` (str), ``name`` (str), ``altitude_m``
(number, rooftop altitude [m]) and ``pads`` (int >= 0). No-fly zones are Polygon features with
``name`` (and optionally ``reason``) and, optionally, vertical limits: ``lower_limit_m`` and
``upper_limit_m`` (numbers [m]; absent or null: from the surface, without upper limit) with
``lower_reference`` and ``upper_reference`` (``"AGL"``, the default, or ``"AMSL"``), and
``applicability`` (ED-269 time windows, kept; the zone counts as always active). Optional
LineString features with ``from`` and ``to`` list segments explicitly (both directions).
Collection-level ``properties`` (a foreign member) may set ``name``, ``los_range_m``,
``clearance_m``, ``cruise_altitude_m`` (the altitude segments fly at [m above ground]; absent:
the straight line between rooftops) and ``ground_elevation_m`` (the ground's height above mean
sea level [m], required when a zone limit is AMSL). Station altitudes are heights above the
ground. A zone blocks a segment, or rules out a station, only where their altitude bands meet
(:mod:`skyroute.model.vertical_limits`).
"""

from __future__ import annotations

import json
import os
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import shapely
import shapely.geometry

from skyroute.errors import NetworkFileError, ValidationError, show
from skyroute.io import _validate as v
from skyroute.io.files import atomic_write_text
from skyroute.model._files import decode_text, parse_json, read_bytes
from skyroute.model.network import DEFAULT_CLEARANCE_M, DEFAULT_LOS_RANGE_M, Network
from skyroute.model.vertical_limits import VerticalLimits

EMBEDDED = ("sydney-cbd",)
"""Names of the networks shipped with the package."""


def _number_prop(props: dict[str, Any], key: str, default: float, source: str) -> float:
    value = props.get(key, default)
    if not v.finite_number(value) or value < 0:
        raise NetworkFileError(
            source, [f"collection property {key!r} is {show(value)}, expected a finite number >= 0"]
        )
    return float(value)


def _optional_number_prop(props: dict[str, Any], key: str, source: str, lo: float) -> float | None:
    value = props.get(key)
    if value is None:
        return None
    if not v.finite_number(value) or value < lo:
        raise NetworkFileError(
            source,
            [f"collection property {key!r} is {value!r}, expected a finite number >= {lo:g}"],
        )
    return float(value)


def network_from_geojson(
    data: Any,
    source: str = "network",
    *,
    los_range_m: float | None = None,
    clearance_m: float | None = None,
) -> Network:
    """Validate a parsed GeoJSON FeatureCollection and build the network.

    Raises
    ------
    NetworkFileError
        With every problem found (duplicate ids, bad properties, bad coordinates, invalid
        polygons, stations inside no-fly zones, ...), each naming its feature.
    """
    if not isinstance(data, dict) or data.get("type") != "FeatureCollection":
        raise NetworkFileError(source, ["expected a GeoJSON FeatureCollection"])
    features = data.get("features")
    if not isinstance(features, list):
        raise NetworkFileError(source, ["'features' is missing or not a list"])
    props = data.get("properties") or {}
    if not isinstance(props, dict):
        raise NetworkFileError(source, ["collection 'properties' is not an object"])
    los = (
        los_range_m
        if los_range_m is not None
        else _number_prop(props, "los_range_m", DEFAULT_LOS_RANGE_M, source)
    )
    clearance = (
        clearance_m
        if clearance_m is not None
        else _number_prop(props, "clearance_m", DEFAULT_CLEARANCE_M, source)
    )
    name = str(props.get("name", data.get("name", Path(source).stem)))
    cruise = _optional_number_prop(props, "cruise_altitude_m", source, 0.0)
    ground = _optional_number_prop(props, "ground_elevation_m", source, -500.0)

    problems: list[str] = []
    ids: list[str] = []
    names: list[str] = []
    lon: list[float] = []
    lat: list[float] = []
    alt: list[float] = []
    pads: list[int] = []
    zones: list[tuple[str, shapely.Polygon, str]] = []
    zone_limits: list[VerticalLimits] = []
    zone_windows: list[str] = []
    links: list[tuple[str, str, str]] = []
    seen: dict[str, int] = {}
    for i, feat in enumerate(features):
        if not isinstance(feat, dict) or feat.get("type") != "Feature":
            problems.append(f"feature {i}: expected a GeoJSON Feature")
            continue
        fprops = feat.get("properties") or {}
        geom = feat.get("geometry")
        label = v.feature_label(i, fprops if isinstance(fprops, dict) else {})
        if not isinstance(fprops, dict) or not isinstance(geom, dict):
            problems.append(f"{label}: missing 'properties' or 'geometry' object")
            continue
        gtype = geom.get("type")
        if gtype == "Point":
            pos = v.check_position(label, geom.get("coordinates"), problems)
            if not v.check_station_props(label, fprops, problems) or pos is None:
                continue
            sid = fprops["id"]
            if sid in seen:
                problems.append(
                    f"{label}: duplicate id {show(sid)} (first used by feature {seen[sid]})"
                )
                continue
            seen[sid] = i
            ids.append(sid)
            names.append(str(fprops.get("name", sid)))
            lon.append(pos[0])
            lat.append(pos[1])
            alt.append(float(fprops["altitude_m"]))
            pads.append(int(fprops["pads"]))
        elif gtype == "Polygon":
            zname = fprops.get("name")
            if not isinstance(zname, str) or not zname.strip():
                problems.append(
                    f"{label}: no-fly zone property 'name' is {show(zname)}, "
                    "expected a non-empty string"
                )
                continue
            poly = v.check_polygon(label, geom, problems)
            limits = v.check_zone_limits(label, fprops, ground, problems)
            if poly is not None and limits is not None:
                zones.append((zname, poly, str(fprops.get("reason", ""))))
                zone_limits.append(limits)
                window = fprops.get("applicability")
                zone_windows.append(
                    "" if not window else json.dumps(window, sort_keys=True, separators=(",", ":"))
                )
        elif gtype == "LineString":
            a, b = fprops.get("from"), fprops.get("to")
            if not isinstance(a, str) or not isinstance(b, str):
                problems.append(f"{label}: segment needs string properties 'from' and 'to'")
                continue
            links.append((label, a, b))
        else:
            problems.append(
                f"{label}: geometry type {show(gtype)}, expected Point (station), "
                "Polygon (no-fly zone) or LineString (segment)"
            )
    if not ids and not problems:
        problems.append("no station (Point) features")
    v.check_swapped_outliers(ids, lon, lat, problems)
    if problems:
        raise NetworkFileError(source, problems)

    pairs = None
    if links:
        index = {sid: k for k, sid in enumerate(ids)}
        pair_list = []
        for label, a, b in links:
            for end in (a, b):
                if end not in index:
                    problems.append(f"{label}: segment end {show(end)} is not a station id")
            if a in index and b in index:
                if a == b:
                    problems.append(f"{label}: segment from {show(a)} to itself")
                pair_list.append((index[a], index[b]))
        if problems:
            raise NetworkFileError(source, problems)
        pairs = np.asarray(pair_list, dtype=np.int64)
    try:
        net = Network.build(
            name=name,
            ids=ids,
            names=names,
            lon=np.asarray(lon),
            lat=np.asarray(lat),
            altitude_m=np.asarray(alt),
            pads=np.asarray(pads),
            zones_lonlat=zones,
            los_range_m=los,
            clearance_m=clearance,
            explicit_pairs=pairs,
            zone_limits=zone_limits,
            zone_applicability=zone_windows,
            cruise_altitude_m=cruise,
            ground_elevation_m=ground,
        )
    except ValidationError as exc:
        raise NetworkFileError(source, [str(exc)]) from exc
    v.check_stations_outside_zones(
        list(ids),
        net.x,
        net.y,
        [(z.name, z.polygon_m) for z in net.zones],
        clearance,
        problems,
        altitude_m=net.altitude_m,
        zone_bands=net.zone_bands,
    )
    if problems:
        raise NetworkFileError(source, problems)
    return net


def load_network(
    path: str | Path | None = None,
    *,
    los_range_m: float | None = None,
    clearance_m: float | None = None,
) -> Network:
    """Load a network from a GeoJSON file, or an embedded one by name (default ``sydney-cbd``).

    Parameters
    ----------
    path
        File path, or the name of an embedded network, or None for ``sydney-cbd``.
    los_range_m, clearance_m
        Override the file's line-of-sight range and clearance [m].
    """
    if path is None or str(path) in EMBEDDED:
        key = "sydney-cbd" if path is None else str(path)
        text = resources.files("skyroute").joinpath(f"data/{key}.geojson").read_text()
        source = key
    else:
        p = Path(path)
        source = str(p)
        if not str(path).strip():
            raise ValidationError(
                f"network: got an empty name, expected a GeoJSON file or an embedded name "
                f"({', '.join(EMBEDDED)})"
            )
        if not p.exists() and p.suffix == "" and os.sep not in str(path):
            raise ValidationError(
                f"network: {str(path)!r} is neither a file nor an embedded network; "
                f"embedded networks: {', '.join(EMBEDDED)}"
            )
        try:
            text = decode_text(read_bytes(p, f"network file {p}"), f"network file {p}")
        except ValidationError as exc:
            raise NetworkFileError(source, [str(exc).split(": ", 1)[1]]) from None
    try:
        data = parse_json(text, "file")
    except ValidationError as exc:
        raise NetworkFileError(source, [str(exc).split(": ", 1)[1]]) from None
    return network_from_geojson(data, source, los_range_m=los_range_m, clearance_m=clearance_m)


def network_to_geojson(net: Network) -> dict[str, Any]:
    """The network as a GeoJSON FeatureCollection (segments included only if explicit)."""
    features: list[dict[str, Any]] = []
    for i, sid in enumerate(net.ids):
        features.append(
            {
                "type": "Feature",
                "geometry": {
                    "type": "Point",
                    "coordinates": [round(float(net.lon[i]), 7), round(float(net.lat[i]), 7)],
                },
                "properties": {
                    "kind": "station",
                    "id": sid,
                    "name": net.names[i],
                    "altitude_m": float(net.altitude_m[i]),
                    "pads": int(net.pads[i]),
                },
            }
        )
    for zone in net.zones:
        features.append(
            {
                "type": "Feature",
                "geometry": shapely.geometry.mapping(zone.polygon_lonlat),
                "properties": {
                    "kind": "no_fly_zone",
                    "name": zone.name,
                    "reason": zone.reason,
                    **_limit_props(zone.limits),
                    **(
                        {"applicability": json.loads(zone.applicability)}
                        if zone.applicability
                        else {}
                    ),
                },
            }
        )
    if net.explicit_segments:
        seg = net.segments
        for k in np.flatnonzero(seg.src < seg.dst):
            u, w = int(seg.src[k]), int(seg.dst[k])
            features.append(
                {
                    "type": "Feature",
                    "geometry": {
                        "type": "LineString",
                        "coordinates": [
                            [float(net.lon[u]), float(net.lat[u])],
                            [float(net.lon[w]), float(net.lat[w])],
                        ],
                    },
                    "properties": {"kind": "segment", "from": net.ids[u], "to": net.ids[w]},
                }
            )
    props: dict[str, Any] = {
        "name": net.name,
        "los_range_m": net.los_range_m,
        "clearance_m": net.clearance_m,
    }
    if net.cruise_altitude_m is not None:
        props["cruise_altitude_m"] = net.cruise_altitude_m
    if net.ground_elevation_m is not None:
        props["ground_elevation_m"] = net.ground_elevation_m
    return {"type": "FeatureCollection", "properties": props, "features": features}


def _limit_props(limits: VerticalLimits) -> dict[str, Any]:
    """A zone's vertical limits as network-file properties (none when unlimited)."""
    if limits.unlimited:
        return {}
    return {
        "lower_limit_m": limits.lower_m,
        "lower_reference": limits.lower_reference,
        "upper_limit_m": limits.upper_m,
        "upper_reference": limits.upper_reference,
    }


def save_network(net: Network, path: str | Path, *, exclusive: bool = False) -> None:
    """Write the network as GeoJSON, atomically (``exclusive``: never replace a file)."""
    doc = network_to_geojson(net)
    # shapely's mapping gives tuples; json handles them as lists.
    atomic_write_text(path, json.dumps(doc, indent=1) + "\n", exclusive=exclusive)
