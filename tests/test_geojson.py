"""Network files (skyroute.io.geojson) on small hand-written GeoJSON documents.

Each test builds a document of two to four stations near (151.2 E, 33.87 S), a few hundred
metres apart, and checks what a user of the file format relies on: the values read, the
defaults, each refusal's whole message, and what writing a network back produces. The
embedded network's counts and the per-station property checks are in tests/test_network.py.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import shapely

from skyroute.errors import NetworkFileError, ValidationError
from skyroute.io.geojson import (
    EMBEDDED,
    load_network,
    network_from_geojson,
    network_to_geojson,
    save_network,
)

LON, LAT = 151.2, -33.87


def station(sid: str, dlon: float, dlat: float = 0.0, *, pads: int = 1, alt: float = 10.0,
            name: str | None = None) -> dict[str, Any]:
    props: dict[str, Any] = {"id": sid, "altitude_m": alt, "pads": pads}
    if name is not None:
        props["name"] = name
    return {"type": "Feature", "properties": props,
            "geometry": {"type": "Point", "coordinates": [LON + dlon, LAT + dlat]}}


def zone(name: Any, lon0: float, lon1: float, lat0: float, lat1: float,
         **props: Any) -> dict[str, Any]:
    ring = [[lon0, lat0], [lon1, lat0], [lon1, lat1], [lon0, lat1], [lon0, lat0]]
    return {"type": "Feature", "properties": {"name": name, **props},
            "geometry": {"type": "Polygon", "coordinates": [ring]}}


def segment(a: Any, b: Any) -> dict[str, Any]:
    return {"type": "Feature", "properties": {"from": a, "to": b},
            "geometry": {"type": "LineString", "coordinates": [[LON, LAT], [LON, LAT]]}}


def doc(*features: dict[str, Any], **props: Any) -> dict[str, Any]:
    out: dict[str, Any] = {"type": "FeatureCollection", "features": list(features)}
    if props:
        out["properties"] = props
    return out


def three() -> list[dict[str, Any]]:
    """A, B, C on an east-west line, 0.004 deg (about 370 m) apart."""
    return [station("A", 0.0, name="Alpha"), station("B", 0.004, pads=2, alt=25.5),
            station("C", 0.008, pads=0)]


def problems(data: Any, source: str = "net.geojson", **kwargs: Any) -> list[str]:
    with pytest.raises(NetworkFileError) as err:
        network_from_geojson(data, source, **kwargs)
    assert err.value.source == source
    return err.value.problems


# ------------------------------------------------------------------ reading
def test_stations_and_defaults_are_read() -> None:
    net = network_from_geojson(doc(*three()), "dir/my-net.geojson")
    assert net.name == "my-net"  # the file's stem when no name is given
    assert net.ids == ("A", "B", "C")
    assert net.names == ("Alpha", "B", "C")  # the id when a station has no name
    assert net.pads.tolist() == [1, 2, 0]
    assert net.altitude_m.tolist() == [10.0, 25.5, 10.0]
    assert net.lon.tolist() == [LON, LON + 0.004, LON + 0.008]
    assert net.lat.tolist() == [LAT, LAT, LAT]
    assert net.los_range_m == 1000.0  # DEFAULT_LOS_RANGE_M
    assert net.clearance_m == 20.0  # DEFAULT_CLEARANCE_M
    assert net.cruise_altitude_m is None
    assert net.ground_elevation_m is None
    assert not net.explicit_segments
    assert net.zones == ()
    # 370 m and 740 m apart, all within 1000 m: every pair both ways
    assert net.n_segments == 6


def test_collection_properties_are_read() -> None:
    net = network_from_geojson(
        doc(*three(), name="Town", los_range_m=500, clearance_m=0, cruise_altitude_m=60.0,
            ground_elevation_m=-500),
        "x.geojson",
    )
    assert net.name == "Town"
    assert net.los_range_m == 500.0
    assert net.clearance_m == 0.0
    assert net.cruise_altitude_m == 60.0
    assert net.ground_elevation_m == -500.0
    # A-C is 740 m: beyond the 500 m range
    assert net.n_segments == 4
    named = doc(*three())
    named["name"] = "Top level"
    assert network_from_geojson(named, "x.geojson").name == "Top level"


def test_arguments_override_the_files_range_and_clearance() -> None:
    net = network_from_geojson(doc(*three(), los_range_m=500, clearance_m=30),
                               los_range_m=800.0, clearance_m=5.0)
    assert (net.los_range_m, net.clearance_m) == (800.0, 5.0)
    assert net.n_segments == 6


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("los_range_m", "far", "collection property 'los_range_m' is 'far', expected a finite "
                               "number >= 0"),
        ("los_range_m", True, "collection property 'los_range_m' is True, expected a finite "
                              "number >= 0"),
        ("clearance_m", -1, "collection property 'clearance_m' is -1, expected a finite "
                            "number >= 0"),
        ("clearance_m", float("inf"), "collection property 'clearance_m' is inf, expected a "
                                      "finite number >= 0"),
        ("cruise_altitude_m", -1, "collection property 'cruise_altitude_m' is -1, expected a "
                                  "finite number >= 0"),
        ("cruise_altitude_m", "x", "collection property 'cruise_altitude_m' is 'x', expected a "
                                   "finite number >= 0"),
        ("cruise_altitude_m", False, "collection property 'cruise_altitude_m' is False, "
                                     "expected a finite number >= 0"),
        ("ground_elevation_m", -500.5, "collection property 'ground_elevation_m' is -500.5, "
                                       "expected a finite number >= -500"),
        ("ground_elevation_m", float("nan"), "collection property 'ground_elevation_m' is nan, "
                                             "expected a finite number >= -500"),
    ],
)
def test_bad_collection_properties(key: str, value: Any, message: str) -> None:
    assert problems(doc(*three(), **{key: value})) == [message]


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ([], "expected a GeoJSON FeatureCollection"),
        ({"type": "Feature", "features": []}, "expected a GeoJSON FeatureCollection"),
        ({"type": "FeatureCollection"}, "'features' is missing or not a list"),
        ({"type": "FeatureCollection", "features": {}}, "'features' is missing or not a list"),
        ({"type": "FeatureCollection", "features": [], "properties": [1]},
         "collection 'properties' is not an object"),
        ({"type": "FeatureCollection", "features": []}, "no station (Point) features"),
    ],
)
def test_bad_collections(data: Any, message: str) -> None:
    assert problems(data) == [message]
    with pytest.raises(NetworkFileError) as err:
        network_from_geojson(data, "net.geojson")
    assert str(err.value) == f"net.geojson: {message}"


def test_bad_features_are_each_named() -> None:
    found = problems(doc(
        *three(),
        "text",
        {"type": "Thing"},
        {"type": "Feature", "properties": {"name": "Z"}},
        {"type": "Feature", "properties": None, "geometry": None},
        {"type": "Feature", "properties": {"id": "Q"},
         "geometry": {"type": "MultiPoint", "coordinates": []}},
        {"type": "Feature", "properties": {},
         "geometry": {"type": None}},
    ))
    assert found == [
        "feature 3: expected a GeoJSON Feature",
        "feature 4: expected a GeoJSON Feature",
        "feature 5 ('Z'): missing 'properties' or 'geometry' object",
        "feature 6: missing 'properties' or 'geometry' object",
        "station 'Q' (feature 7): geometry type 'MultiPoint', expected Point (station), "
        "Polygon (no-fly zone) or LineString (segment)",
        "feature 8: geometry type None, expected Point (station), Polygon (no-fly zone) or "
        "LineString (segment)",
    ]


def test_a_duplicate_id_names_the_first_feature_with_it() -> None:
    found = problems(doc(*three(), station("B", 0.012)))
    assert found == ["station 'B' (feature 3): duplicate id 'B' (first used by feature 1)"]


def test_a_zone_needs_a_name() -> None:
    found = problems(doc(*three(), zone(None, 151.3, 151.31, -33.9, -33.89),
                         zone("  ", 151.3, 151.31, -33.9, -33.89)))
    assert found == [
        "feature 3: no-fly zone property 'name' is None, expected a non-empty string",
        "feature 4 ('  '): no-fly zone property 'name' is '  ', expected a non-empty string",
    ]


def test_zones_keep_their_name_reason_limits_and_windows() -> None:
    window = [{"startDateTime": "2026-01-01T00:00:00Z", "endDateTime": "2026-02-01T00:00:00Z"}]
    far = zone("Park", 151.3, 151.31, -33.9, -33.89, reason="event", lower_limit_m=100,
               upper_limit_m=200, applicability=window)
    plain = zone("Base", 151.32, 151.33, -33.9, -33.89)
    net = network_from_geojson(doc(*three(), far, plain, ground_elevation_m=5.0))
    park, base = net.zones
    assert (park.name, park.reason) == ("Park", "event")
    assert (park.limits.lower_m, park.limits.upper_m) == (100.0, 200.0)
    assert park.applicability == (
        '[{"endDateTime":"2026-02-01T00:00:00Z","startDateTime":"2026-01-01T00:00:00Z"}]'
    )
    assert (base.name, base.reason, base.applicability) == ("Base", "", "")
    assert base.limits.unlimited
    assert park.polygon_lonlat.equals(shapely.Polygon(far["geometry"]["coordinates"][0]))


def test_a_zone_between_two_stations_removes_their_segment() -> None:
    # A wall north-south between A and B (B is 370 m east of A), 40 m wide
    wall = zone("Wall", LON + 0.0018, LON + 0.0022, LAT - 0.01, LAT + 0.01)
    net = network_from_geojson(doc(station("A", 0.0), station("B", 0.004), wall))
    assert net.n_segments == 0
    assert net.components() == [[0], [1]]


def test_explicit_segments() -> None:
    net = network_from_geojson(doc(*three(), segment("A", "C"), segment("C", "A"),
                                   segment("B", "C")))
    assert net.explicit_segments
    # A-C given twice (both ways) counts once; each pair both directions
    pairs = sorted(zip(net.segments.src.tolist(), net.segments.dst.tolist(), strict=True))
    assert pairs == [(0, 2), (1, 2), (2, 0), (2, 1)]


def test_bad_explicit_segments() -> None:
    assert problems(doc(*three(), segment("A", 3), segment(None, "B"))) == [
        "feature 3: segment needs string properties 'from' and 'to'",
        "feature 4: segment needs string properties 'from' and 'to'",
    ]
    assert problems(doc(*three(), segment("A", "X"), segment("Y", "Z"), segment("B", "B"))) == [
        "feature 3: segment end 'X' is not a station id",
        "feature 4: segment end 'Y' is not a station id",
        "feature 4: segment end 'Z' is not a station id",
        "feature 5: segment from 'B' to itself",
    ]


def test_a_problem_of_the_network_itself_is_a_file_problem() -> None:
    # two stations 0.5 m apart: Network.build refuses them
    close = doc(station("A", 0.0), station("B", 0.000005))
    (message,) = problems(close)
    assert message.startswith("stations: 'A' and 'B' are 0.46 m apart;")


def test_a_station_inside_a_zone_is_refused() -> None:
    found = problems(doc(*three(), zone("Block", LON - 0.001, LON + 0.001, LAT - 0.001,
                                        LAT + 0.001)))
    assert len(found) == 1
    assert found[0].startswith("station 'A'")


# ------------------------------------------------------------------ files
def test_load_the_embedded_network_by_name_or_by_default() -> None:
    assert EMBEDDED == ("sydney-cbd",)
    default = load_network()
    named = load_network("sydney-cbd")
    assert default.ids == named.ids
    assert default.n_stations == 36
    assert load_network("sydney-cbd", los_range_m=300.0, clearance_m=1.0).los_range_m == 300.0
    assert load_network(None, clearance_m=7.0).clearance_m == 7.0


def test_load_refuses_an_empty_or_unknown_name(tmp_path: Path) -> None:
    with pytest.raises(ValidationError) as err:
        load_network("  ")
    assert str(err.value) == ("network: got an empty name, expected a GeoJSON file or an "
                              "embedded name (sydney-cbd)")
    with pytest.raises(ValidationError) as err:
        load_network("sydney")
    assert str(err.value) == ("network: 'sydney' is neither a file nor an embedded network; "
                              "embedded networks: sydney-cbd")
    missing = tmp_path / "missing.geojson"
    with pytest.raises(NetworkFileError) as nf:
        load_network(missing)
    assert nf.value.source == str(missing)
    assert len(nf.value.problems) == 1


def test_load_a_file_and_its_overrides(tmp_path: Path) -> None:
    path = tmp_path / "n.geojson"
    path.write_text(json.dumps(doc(*three(), los_range_m=500)))
    net = load_network(path)
    assert net.name == "n"
    assert net.los_range_m == 500.0
    assert load_network(str(path), los_range_m=900.0, clearance_m=3.0).clearance_m == 3.0
    assert load_network(path, los_range_m=900.0).n_segments == 6


def test_load_reports_bad_json_and_bad_bytes_as_file_problems(tmp_path: Path) -> None:
    path = tmp_path / "bad.geojson"
    path.write_text("{not json")
    with pytest.raises(NetworkFileError) as err:
        load_network(path)
    assert err.value.source == str(path)
    assert not err.value.problems[0].startswith("file")  # the "file: " prefix is dropped
    latin = tmp_path / "latin.geojson"
    latin.write_bytes(b"\xff\xfe\x00garbage\xff")
    with pytest.raises(NetworkFileError) as err2:
        load_network(latin)
    assert err2.value.source == str(latin)
    assert not err2.value.problems[0].startswith(f"network file {latin}")


# ------------------------------------------------------------------ writing
def test_written_network_properties() -> None:
    src = doc(*three(), segment("A", "B"), name="Town", los_range_m=500, clearance_m=12,
              cruise_altitude_m=80, ground_elevation_m=4)
    out = network_to_geojson(network_from_geojson(src))
    assert out["type"] == "FeatureCollection"
    assert out["properties"] == {"name": "Town", "los_range_m": 500.0, "clearance_m": 12.0,
                                 "cruise_altitude_m": 80.0, "ground_elevation_m": 4.0}
    stations = [f for f in out["features"] if f["properties"]["kind"] == "station"]
    assert stations[0] == {
        "type": "Feature",
        "geometry": {"type": "Point", "coordinates": [LON, LAT]},
        "properties": {"kind": "station", "id": "A", "name": "Alpha", "altitude_m": 10.0,
                       "pads": 1},
    }
    assert [f["properties"]["pads"] for f in stations] == [1, 2, 0]
    segs = [f for f in out["features"] if f["properties"]["kind"] == "segment"]
    assert segs == [{
        "type": "Feature",
        "geometry": {"type": "LineString",
                     "coordinates": [[LON, LAT], [LON + 0.004, LAT]]},
        "properties": {"kind": "segment", "from": "A", "to": "B"},
    }]
    plain = network_to_geojson(network_from_geojson(doc(*three())))
    assert plain["properties"] == {"name": "network", "los_range_m": 1000.0,
                                   "clearance_m": 20.0}
    assert all(f["properties"]["kind"] == "station" for f in plain["features"])


def test_written_coordinates_are_rounded_to_seven_decimals() -> None:
    net = network_from_geojson(doc(station("A", 0.0), station("B", 0.00412345678)))
    out = network_to_geojson(net)
    assert out["features"][1]["geometry"]["coordinates"] == [round(LON + 0.00412345678, 7), LAT]


def test_written_zones() -> None:
    window = [{"startDateTime": "2026-01-01T00:00:00Z"}]
    limited = zone("Park", 151.3, 151.31, -33.9, -33.89, reason="event", lower_limit_m=100,
                   upper_limit_m=200, upper_reference="AMSL", applicability=window)
    plain = zone("Base", 151.32, 151.33, -33.9, -33.89)
    out = network_to_geojson(network_from_geojson(doc(*three(), limited, plain,
                                                      ground_elevation_m=5.0)))
    zones = [f for f in out["features"] if f["properties"]["kind"] == "no_fly_zone"]
    assert zones[0]["properties"] == {
        "kind": "no_fly_zone", "name": "Park", "reason": "event", "lower_limit_m": 100.0,
        "lower_reference": "AGL", "upper_limit_m": 200.0, "upper_reference": "AMSL",
        "applicability": window,
    }
    assert zones[1]["properties"] == {"kind": "no_fly_zone", "name": "Base", "reason": ""}
    assert zones[1]["geometry"]["type"] == "Polygon"


def test_save_and_load_again(tmp_path: Path) -> None:
    src = doc(*three(), segment("A", "B"), zone("Base", 151.32, 151.33, -33.9, -33.89,
                                                reason="r"), name="Town")
    net = network_from_geojson(src)
    path = tmp_path / "out" / "t.geojson"
    save_network(net, path)
    text = path.read_text()
    assert text.endswith("}\n")
    assert text.startswith('{\n "type": "FeatureCollection",')  # indent of one
    again = load_network(path)
    assert again.ids == net.ids
    assert again.name == "Town"
    assert again.explicit_segments
    assert again.n_segments == 2
    assert [z.reason for z in again.zones] == ["r"]
    save_network(net, path)  # replacing is allowed by default
    with pytest.raises(FileExistsError):
        save_network(net, path, exclusive=True)
    save_network(net, tmp_path / "new.geojson", exclusive=True)
    assert (tmp_path / "new.geojson").exists()


def test_problems_of_a_file_are_the_readers_messages_without_their_prefix(tmp_path: Path) -> None:
    latin = tmp_path / "latin.geojson"
    latin.write_bytes(b"\xff\xfe\x00garbage\xff")
    with pytest.raises(NetworkFileError) as err:
        load_network(latin)
    assert err.value.problems == [
        "not UTF-8 text (byte 0xff at offset 0); expected a UTF-8 text file"]
    # a message with ": " of its own keeps it (only the reader's prefix is cut)
    digits = "1" * 5000
    try:
        int(digits)
    except ValueError as exc:
        python_says = str(exc)
    huge = tmp_path / "huge.geojson"
    huge.write_text('{"type": ' + digits + "}")
    with pytest.raises(NetworkFileError) as err:
        load_network(huge)
    assert err.value.problems == [f"not valid JSON ({python_says[:100]})"]


def test_a_bare_file_name_in_the_working_folder_is_a_file(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    Path("town.geojson").write_text(json.dumps(doc(*three())))
    assert load_network("town.geojson").ids == ("A", "B", "C")
    # a path with a folder but no suffix is read as a file, and a missing one is a file problem
    with pytest.raises(NetworkFileError) as err:
        load_network(str(tmp_path / "nosuffix"))
    assert err.value.source == str(tmp_path / "nosuffix")


def test_written_latitudes_are_rounded_to_seven_decimals_too() -> None:
    net = network_from_geojson(doc(station("A", 0.0), station("B", 0.004, 0.00312345678)))
    out = network_to_geojson(net)
    assert out["features"][1]["geometry"]["coordinates"] == [
        round(LON + 0.004, 7), round(LAT + 0.00312345678, 7)]


def test_feature_problems_name_the_feature_whatever_its_properties() -> None:
    bad_props = {"type": "Feature", "properties": [1], "geometry": {"type": "Point"}}
    no_coords = station("Q", 0.02)
    no_coords["geometry"]["coordinates"] = [LON]
    bad_limit = zone("Z", 151.3, 151.31, -33.9, -33.89, lower_limit_m="high")
    found = problems(doc(*three(), bad_props, no_coords, bad_limit))
    assert found[0] == "feature 3: missing 'properties' or 'geometry' object"
    assert found[1].startswith("station 'Q' (feature 4): coordinates [")
    assert len(found) == 3
    assert found[2].startswith("feature 5 ('Z'): ")


def test_every_feature_is_checked_after_a_duplicate_id() -> None:
    found = problems(doc(*three(), station("A", 0.012), {"type": "Thing"}))
    assert found == ["station 'A' (feature 3): duplicate id 'A' (first used by feature 0)",
                     "feature 4: expected a GeoJSON Feature"]


def test_a_station_under_or_over_a_zones_band_is_not_inside_it() -> None:
    # a zone from 100 m to 200 m above the ground over station B (at 25.5 m): B stays
    high = zone("High", LON + 0.003, LON + 0.005, LAT - 0.001, LAT + 0.001,
                lower_limit_m=100, upper_limit_m=200)
    net = network_from_geojson(doc(*three(), high))
    assert net.ids == ("A", "B", "C")
    # from the surface to 20 m: B's rooftop at 25.5 m is above it
    low = zone("Low", LON + 0.003, LON + 0.005, LAT - 0.001, LAT + 0.001, upper_limit_m=20)
    assert network_from_geojson(doc(*three(), low)).ids == ("A", "B", "C")
    # from the surface to 30 m: B is inside
    assert problems(doc(*three(), zone("Mid", LON + 0.003, LON + 0.005, LAT - 0.001,
                                       LAT + 0.001, upper_limit_m=30))) == [
        "station 'B': lies inside no-fly zone 'Mid'"]


HUGE = 10**400
"""An integer JSON allows and no float holds (``float(HUGE)`` overflows)."""


@pytest.mark.parametrize(
    ("data", "named"),
    [
        (doc(*three(), cruise_altitude_m=HUGE), "'cruise_altitude_m'"),
        (doc(*three(), ground_elevation_m=-HUGE), "'ground_elevation_m'"),
        (doc(station("A", 0.0, alt=HUGE), *three()[1:]), "'altitude_m'"),
        (doc({**station("A", 0.0), "geometry": {"type": "Point", "coordinates": [HUGE, 0]}},
             *three()[1:]), "coordinates"),
        (doc(*three(), zone("Z", 0.01, 0.02, 0.0, 0.001, lower_limit_m=HUGE)), "'lower_limit_m'"),
    ],
)
def test_integers_too_large_for_a_float_are_refused_by_name(data: Any, named: str) -> None:
    # Found by the fuzzer: numpy.isfinite raised TypeError on 2**70, math.isfinite
    # OverflowError on 10**400, instead of the file's own error.
    found = problems(json.loads(json.dumps(data)))
    assert any(named in p for p in found), found


def test_a_large_integer_that_a_float_holds_is_read() -> None:
    # 2**70 is past numpy's int64 (numpy.isfinite raised TypeError on it), not past a float.
    net = network_from_geojson(json.loads(json.dumps(doc(*three(), los_range_m=2**70))))
    assert net.los_range_m == float(2**70)


def test_finite_number_is_false_for_what_no_float_holds() -> None:
    from skyroute.io._validate import finite_number
    from skyroute.io.plans_json import plan_number

    for ok in (0, -3, 2.5, 2**70, -(2**1000)):
        assert finite_number(ok), ok
    for bad in (True, False, None, "1", float("nan"), float("inf"), HUGE, -HUGE, [1]):
        assert not finite_number(bad), bad
    with pytest.raises(ValidationError, match=r"plan 1 depart_s: got 1000.*, expected a finite"):
        plan_number("plan 1", {"depart_s": HUGE}, "depart_s")
