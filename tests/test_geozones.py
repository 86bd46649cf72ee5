"""UAS geographical zones: the ED-269 sample, malformed ED-269 files, GeoJSON zones, circles."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pyproj
import pytest
import shapely

from skyroute.errors import GeozoneFileError
from skyroute.io.geozones import (
    CIRCLE_VERTICES,
    circle_lonlat,
    parse_ed269,
    parse_geojson_zones,
    read_zones,
)
from skyroute.model.vertical_limits import VerticalLimits

SAMPLE = Path(__file__).resolve().parents[1] / "examples" / "helsinki" / "zones.ed269.json"
FT = 0.3048


def _sample() -> dict:
    return json.loads(SAMPLE.read_text())


def test_sample_is_valid_ed269_by_the_uas_standards_schema() -> None:
    from uas_standards.eurocae_ed269 import ED269Schema

    parsed = ED269Schema.from_dict(_sample())
    assert len(parsed.features) == 4


def test_sample_zones_limits_units_and_skips() -> None:
    zs = read_zones(SAMPLE)
    assert zs.skipped_no_restriction == 1
    by_name = {z.name: z for z in zs.zones}
    assert set(by_name) == {
        "Senate Square and Government Palace",
        "Central railway station approach",
        "Esplanadi park events",
    }
    senate = by_name["Senate Square and Government Palace"]
    assert senate.limits == VerticalLimits(0.0, "AGL", 120.0, "AGL")
    assert senate.restriction == "PROHIBITED"
    rail = by_name["Central railway station approach"]
    # 200 ft and 500 ft AMSL, converted to metres, not truncated.
    assert rail.limits.lower_m == pytest.approx(200 * FT)
    assert rail.limits.upper_m == pytest.approx(500 * FT)
    assert (rail.limits.lower_reference, rail.limits.upper_reference) == ("AMSL", "AMSL")
    assert rail.reason == "AIR_TRAFFIC, POPULATION"
    assert rail.outline.equals(
        shapely.Polygon(
            [(24.9392, 60.1697), (24.9445, 60.1697), (24.9445, 60.1726), (24.9392, 60.1726)]
        )
    )


def test_time_windows_are_kept_and_permanent_zones_have_none() -> None:
    zs = read_zones(SAMPLE)
    timed = [z for z in zs.zones if z.timed]
    assert [z.name for z in timed] == ["Esplanadi park events"]
    window = json.loads(timed[0].applicability)
    assert window[0]["permanent"] == "NO"
    assert window[0]["schedule"][0]["day"] == ["ANY"]
    assert window[0]["startDateTime"] == "2026-05-01T00:00:00Z"


def test_circle_polygon_contains_the_circle_and_hugs_it() -> None:
    lon, lat, r = 24.9524, 60.1693, 110.0
    poly = circle_lonlat(lon, lat, r)
    geod = pyproj.Geod(ellps="WGS84")
    ring = list(poly.exterior.coords)[:-1]
    assert len(ring) == CIRCLE_VERTICES
    # Vertices lie on the circumscribed circle: r / cos(pi / n), measured geodesically.
    for vlon, vlat in ring:
        _, _, d = geod.inv(lon, lat, vlon, vlat)
        assert d == pytest.approx(r / math.cos(math.pi / CIRCLE_VERTICES), abs=0.01)
    # Points on the true circle are inside the polygon.
    for az in range(0, 360, 7):
        plon, plat, _ = geod.fwd(lon, lat, az, r * 0.9999)
        assert poly.contains(shapely.Point(plon, plat))


def test_circle_radius_in_feet() -> None:
    doc = _sample()
    vol = doc["features"][0]["geometry"][0]
    vol["uomDimensions"] = "FT"
    vol["horizontalProjection"]["radius"] = 100
    zone = parse_ed269(doc).zones[0]
    geod = pyproj.Geod(ellps="WGS84")
    vlon, vlat = zone.outline.exterior.coords[0]
    _, _, d = geod.inv(24.9524, 60.1693, vlon, vlat)
    assert d == pytest.approx(100 * FT / math.cos(math.pi / CIRCLE_VERTICES), abs=0.01)
    assert zone.limits.upper_m == pytest.approx(120 * FT)


def test_multiple_volumes_become_one_zone_each() -> None:
    doc = _sample()
    feat = doc["features"][0]
    second = copy.deepcopy(feat["geometry"][0])
    second["lowerLimit"], second["upperLimit"] = 120, 300
    second["horizontalProjection"]["radius"] = 400
    feat["geometry"].append(second)
    zones = [z for z in parse_ed269(doc).zones if z.identifier == "HELSEN"]
    assert [z.name for z in zones] == [
        "Senate Square and Government Palace (volume 1)",
        "Senate Square and Government Palace (volume 2)",
    ]
    assert zones[1].limits == VerticalLimits(120.0, "AGL", 300.0, "AGL")


def _mutate(path: list, value: object) -> dict:
    doc = _sample()
    target = doc
    for key in path[:-1]:
        target = target[key]
    if value is KeyError:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return doc


GEOM = ["features", 0, "geometry", 0]
PROJ = [*GEOM, "horizontalProjection"]


@pytest.mark.parametrize(
    ("path", "value", "expected"),
    [
        (["features", 0, "geometry"], KeyError, 'features[0]: Required field "geometry"'),
        (
            ["features", 0, "restriction"],
            "MAYBE",
            "features[0].restriction: 'MAYBE' is not a valid",
        ),
        ([*GEOM, "lowerVerticalReference"], "QNH", "lowerVerticalReference: 'QNH' is not a valid"),
        ([*GEOM, "uomDimensions"], "KM", "uomDimensions: 'KM' is not a valid"),
        ([*PROJ, "type"], "Ellipse", "horizontalProjection.type: 'Ellipse' is not a valid"),
        ([*GEOM, "upperLimit"], "high", "features[0].geometry[0].upperLimit"),
        ([*GEOM, "upperLimit"], 12.5e300 * 1e10, "upperLimit: got inf, expected a number [M]"),
        ([*GEOM, "lowerLimit"], 500, "lower 500.0 m is above upper 120.0 m"),
        ([*PROJ, "radius"], -5, "horizontalProjection.radius: got -5, expected a number > 0 [M]"),
        ([*PROJ, "center"], [60.1693, 124.95], "center: got [60.1693, 124.95], expected lon in"),
        ([*PROJ, "center"], None, "horizontalProjection.center: got None, expected [lon, lat]"),
        (["features", 0, "geometry"], [], "features[0].geometry: empty, expected at least 1"),
    ],
)
def test_malformed_ed269_gives_one_line_naming_the_field(
    path: list, value: object, expected: str, tmp_path: Path
) -> None:
    f = tmp_path / "zones.json"
    f.write_text(json.dumps(_mutate(path, value)))
    with pytest.raises(GeozoneFileError) as info:
        read_zones(f)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(f))
    assert expected in message


@pytest.mark.parametrize(
    ("ring", "expected"),
    [
        ([[24.94, 60.17], [24.95, 60.17], [24.94, 60.17]], "needs at least 4 positions"),
        (
            [[24.94, 60.17], [24.95, 60.17], [24.95, 60.18], [24.94, 60.18]],
            "ring is not closed",
        ),
        (
            [[24.94, 60.17], [24.95, 60.18], [24.95, 60.17], [24.94, 60.18], [24.94, 60.17]],
            "invalid polygon (Self-intersection",
        ),
    ],
)
def test_malformed_polygons_are_refused(ring: list, expected: str) -> None:
    doc = _sample()
    doc["features"][1]["geometry"][0]["horizontalProjection"]["coordinates"] = [ring]
    with pytest.raises(GeozoneFileError, match=expected.replace("(", r"\(")):
        parse_ed269(doc, "z")


def test_not_json_and_wrong_top_level(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{features: [")
    with pytest.raises(GeozoneFileError, match=r"bad.json: not valid JSON \("):
        read_zones(bad)
    bad.write_text("[1, 2]")
    with pytest.raises(GeozoneFileError, match="expected an ED-269 object with a 'features' list"):
        read_zones(bad)
    with pytest.raises(GeozoneFileError, match="cannot read"):
        read_zones(tmp_path / "missing.json")


def _geojson(features: list[dict]) -> dict:
    return {"type": "FeatureCollection", "features": features}


def test_geojson_zones_polygon_multipolygon_and_circle(tmp_path: Path) -> None:
    square = [[[24.94, 60.17], [24.945, 60.17], [24.945, 60.172], [24.94, 60.172], [24.94, 60.17]]]
    other = [[[24.95, 60.17], [24.952, 60.17], [24.952, 60.171], [24.95, 60.17]]]
    doc = _geojson(
        [
            {
                "type": "Feature",
                "geometry": {"type": "Polygon", "coordinates": square},
                "properties": {"name": "P", "lowerLimit": 50, "upperLimit": 150},
            },
            {
                "type": "Feature",
                "geometry": {"type": "MultiPolygon", "coordinates": [square, other]},
                "properties": {
                    "name": "M",
                    "uomDimensions": "FT",
                    "upperLimit": 400,
                    "upperVerticalReference": "AMSL",
                },
            },
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [24.95, 60.17]},
                "properties": {"name": "C", "radius": 80, "restriction": "PROHIBITED"},
            },
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [24.95, 60.17]},
                "properties": {"name": "info", "radius": 80, "restriction": "NO_RESTRICTION"},
            },
        ]
    )
    f = tmp_path / "zones.geojson"
    f.write_text(json.dumps(doc))
    zs = read_zones(f)
    assert [z.name for z in zs.zones] == ["P", "M (part 1)", "M (part 2)", "C"]
    assert zs.skipped_no_restriction == 1
    assert zs.zones[0].limits == VerticalLimits(50.0, "AGL", 150.0, "AGL")
    assert zs.zones[1].limits == VerticalLimits(None, "AGL", 400 * FT, "AMSL")
    assert zs.zones[3].limits.unlimited
    assert len(zs.zones[3].outline.exterior.coords) == CIRCLE_VERTICES + 1


@pytest.mark.parametrize(
    ("feature", "expected"),
    [
        (
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [24.9, 60.1]},
                "properties": {"name": "C"},
            },
            "features[0].properties.radius: got None, expected a number > 0 [M]",
        ),
        (
            {
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": []},
                "properties": {"name": "L"},
            },
            "features[0].geometry.type: got 'LineString', expected Polygon, MultiPolygon",
        ),
        (
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [24.9, 60.1]},
                "properties": {"radius": 5},
            },
            "features[0].properties.name: got None, expected a non-empty string",
        ),
        (
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [24.9, 60.1]},
                "properties": {"name": "C", "radius": 5, "lowerVerticalReference": "MSL"},
            },
            "lowerVerticalReference: got 'MSL', expected AGL or AMSL",
        ),
    ],
)
def test_malformed_geojson_zones(feature: dict, expected: str) -> None:
    with pytest.raises(GeozoneFileError) as info:
        parse_geojson_zones(_geojson([feature]), "z.geojson")
    assert str(info.value).startswith("z.geojson: features[0]")
    assert expected in str(info.value)
    assert "\n" not in str(info.value)
