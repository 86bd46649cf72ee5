from __future__ import annotations

import copy
import json
import math
from importlib import resources

import numpy as np
import pytest
import shapely

from skyroute.errors import NetworkFileError, StationNotFound
from skyroute.io.geojson import load_network, network_from_geojson, save_network
from skyroute.model.network import Network


def _doc() -> dict:
    return json.loads(resources.files("skyroute").joinpath("data/sydney-cbd.geojson").read_text())


def test_default_network_counts(sydney) -> None:
    assert sydney.n_stations == 36
    assert len(sydney.zones) == 7
    assert all(1 <= p <= 4 for p in sydney.pads)
    assert len(sydney.components()) == 1
    assert 5 <= sydney.mean_out_degree <= 40


def test_default_network_says_coordinates_are_approximate() -> None:
    assert "approximate" in _doc()["properties"]["coordinates_note"]


def test_segments_match_an_independent_pairwise_check(sydney) -> None:
    # Every pair tested one by one with plain shapely, without STRtree.
    grown = [z.polygon_m.buffer(sydney.clearance_m) for z in sydney.zones]
    expected = set()
    for i in range(sydney.n_stations):
        for j in range(sydney.n_stations):
            if i == j:
                continue
            a, b = (sydney.x[i], sydney.y[i]), (sydney.x[j], sydney.y[j])
            if math.dist(a, b) > sydney.los_range_m:
                continue
            line = shapely.LineString([a, b])
            if not any(line.intersects(z) for z in grown):
                expected.add((i, j))
    seg = sydney.segments
    got = set(zip(seg.src.tolist(), seg.dst.tolist(), strict=True))
    assert got == expected
    assert len(got) > 100


def test_segment_geometry_and_csr(sydney) -> None:
    seg = sydney.segments
    assert np.all(np.diff(seg.indptr) >= 0)
    assert seg.indptr[-1] == len(seg)
    for u in (0, 7, 35):
        sl = sydney.out_segments(u)
        assert np.all(seg.src[sl] == u)
        assert np.all(np.diff(seg.dst[sl]) > 0)
    k = 3
    u, v = seg.src[k], seg.dst[k]
    dx, dy = sydney.x[v] - sydney.x[u], sydney.y[v] - sydney.y[u]
    assert seg.geometric_length_m[k] == pytest.approx(math.hypot(dx, dy))
    assert seg.heading_rad[k] == pytest.approx(math.atan2(dy, dx))
    assert seg.climb_m[k] == pytest.approx(sydney.altitude_m[v] - sydney.altitude_m[u])
    assert sydney.segment_index(int(u), int(v)) == k
    back = sydney.segment_index(int(v), int(u))
    assert back >= 0
    assert seg.heading_rad[back] == pytest.approx(math.atan2(-dy, dx * -1.0))


def test_projection_lengths_match_geodesic(sydney) -> None:
    from pyproj import Geod

    geod = Geod(ellps="WGS84")
    seg = sydney.segments
    for k in range(0, len(seg), 37):
        u, v = seg.src[k], seg.dst[k]
        _, _, d = geod.inv(sydney.lon[u], sydney.lat[u], sydney.lon[v], sydney.lat[v])
        assert seg.geometric_length_m[k] == pytest.approx(d, rel=2e-3)


def test_distance_scale_multiplies_lengths_only(sydney) -> None:
    big = sydney.scaled(50)
    assert np.allclose(big.length_m, 50 * sydney.length_m)
    assert big.n_segments == sydney.n_segments
    with pytest.raises(ValueError, match="distance_scale"):
        sydney.scaled(0)


def test_unknown_station_names_the_field(sydney) -> None:
    with pytest.raises(StationNotFound, match="source: unknown station 'X1'"):
        sydney.index("X1", "source")


def test_round_trip(tmp_path, sydney) -> None:
    path = tmp_path / "net.geojson"
    save_network(sydney, path)
    again = load_network(path)
    assert again.ids == sydney.ids
    assert again.n_segments == sydney.n_segments
    assert np.allclose(again.lon, sydney.lon)
    assert np.array_equal(again.pads, sydney.pads)


def _bad(mutate) -> NetworkFileError:
    doc = _doc()
    mutate(doc)
    with pytest.raises(NetworkFileError) as info:
        network_from_geojson(doc, "bad.geojson")
    return info.value


def _station(doc: dict, k: int) -> dict:
    return doc["features"][k]


def test_duplicate_ids() -> None:
    def dup(doc):
        _station(doc, 1)["properties"]["id"] = "S01"

    err = _bad(dup)
    assert "duplicate id 'S01'" in str(err)
    assert "bad.geojson" in str(err)


@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [
        ("pads", -1, "'pads' is -1"),
        ("pads", 2.5, "'pads' is 2.5"),
        ("altitude_m", "high", "'altitude_m' is 'high'"),
        ("id", None, "'id' is None"),
    ],
)
def test_bad_properties(field, value, needle) -> None:
    def mutate(doc):
        _station(doc, 4)["properties"][field] = value

    assert needle in str(_bad(mutate))


def test_missing_property() -> None:
    def mutate(doc):
        del _station(doc, 2)["properties"]["altitude_m"]

    assert "station 'S03' (feature 2): property 'altitude_m' is None" in str(_bad(mutate))


def test_swapped_lat_lon_is_caught() -> None:
    def mutate(doc):
        c = _station(doc, 5)["geometry"]["coordinates"]
        c[0], c[1] = c[1], c[0]

    assert "look swapped" in str(_bad(mutate))


def test_swapped_lat_lon_caught_where_both_are_in_range() -> None:
    # A network near lon 10, lat 50 where a swap stays in the valid ranges.
    feats = []
    for i in range(5):
        lon, lat = 10.0 + 0.01 * i, 50.0
        if i == 3:
            lon, lat = lat, lon
        feats.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [lon, lat]},
                "properties": {"id": f"A{i}", "name": "a", "altitude_m": 10, "pads": 1},
            }
        )
    with pytest.raises(NetworkFileError, match=r"A3.*look swapped"):
        network_from_geojson({"type": "FeatureCollection", "features": feats}, "x")


def test_non_finite_coordinates() -> None:
    def mutate(doc):
        _station(doc, 0)["geometry"]["coordinates"] = [float("nan"), -33.8]

    assert "not finite" in str(_bad(mutate))


def test_invalid_polygon() -> None:
    def mutate(doc):
        zone = doc["features"][36]
        ring = zone["geometry"]["coordinates"][0]
        # bow-tie: swap two vertices
        ring[1], ring[2] = ring[2], ring[1]

    err = str(_bad(mutate))
    assert "invalid polygon" in err
    assert "feature 36" in err


def test_station_inside_no_fly_zone() -> None:
    def mutate(doc):
        zone = shapely.Polygon(doc["features"][36]["geometry"]["coordinates"][0])
        c = zone.representative_point()
        _station(doc, 0)["geometry"]["coordinates"] = [c.x, c.y]

    err = str(_bad(mutate))
    assert "station 'S01': lies inside no-fly zone" in err


def test_all_problems_are_reported_at_once() -> None:
    def mutate(doc):
        _station(doc, 1)["properties"]["pads"] = -3
        _station(doc, 2)["properties"]["altitude_m"] = None

    err = _bad(mutate)
    assert len(err.problems) == 2


def test_disconnected_components_are_reported() -> None:
    net = Network.build(
        name="two",
        ids=["a", "b", "c", "d"],
        names=list("abcd"),
        lon=np.array([151.2, 151.201, 151.3, 151.301]),
        lat=np.array([-33.8, -33.8, -33.8, -33.8]),
        altitude_m=np.zeros(4),
        pads=np.ones(4, dtype=int),
        los_range_m=500.0,
    )
    comps = net.components()
    assert [len(c) for c in comps] == [2, 2]


def test_explicit_segments_replace_derived() -> None:
    doc = _doc()
    doc = copy.deepcopy(doc)
    doc["features"].append(
        {
            "type": "Feature",
            "properties": {"from": "S01", "to": "S02"},
            "geometry": {"type": "LineString", "coordinates": [[0, 0], [0, 0]]},
        }
    )
    net = network_from_geojson(doc, "x")
    assert net.explicit_segments
    assert net.n_segments == 2
    doc["features"][-1]["properties"]["to"] = "NOPE"
    with pytest.raises(NetworkFileError, match="'NOPE' is not a station id"):
        network_from_geojson(doc, "x")


# ------------------------------------------------------------ Network.build on hand-made input
# Stations at known local coordinates [m] (LocalProjection centred at 151.2 E, 33.87 S), so
# every length, heading and segment below is known without running the model.
from skyroute.errors import ValidationError  # noqa: E402
from skyroute.model.geo import LocalProjection  # noqa: E402
from skyroute.model.network import (  # noqa: E402
    blocked_pairs,
    build_segments,
    candidate_pairs,
    check_pads,
    check_spacing,
)
from skyroute.model.vertical_limits import VerticalLimits  # noqa: E402

PROJ = LocalProjection(151.2, -33.87)


def _build(xy, *, pads=None, alt=None, zones=(), **kw) -> Network:
    x = np.array([p[0] for p in xy], dtype=float)
    y = np.array([p[1] for p in xy], dtype=float)
    lon, lat = PROJ.inverse(x, y)
    n = len(xy)
    return Network.build(
        name="hand", ids=[f"N{i}" for i in range(n)], names=[f"N{i}" for i in range(n)],
        lon=lon, lat=lat, altitude_m=np.zeros(n) if alt is None else np.asarray(alt, float),
        pads=np.ones(n, dtype=int) if pads is None else np.asarray(pads),
        zones_lonlat=list(zones), projection=PROJ, **kw,
    )


def _zone_m(name, x0, x1, y0, y1, reason="", holes=()):
    """A rectangle given in local metres, as the lon/lat polygon a file would hold."""
    def ring(xs, ys):
        lon, lat = PROJ.inverse(np.array(xs, float), np.array(ys, float))
        return list(zip(lon, lat, strict=True))
    outer = ring([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0])
    inner = [ring([a, b, b, a, a], [c, c, d, d, c]) for a, b, c, d in holes]
    return (name, shapely.Polygon(outer, inner), reason)


def _pairs(net: Network) -> list[tuple[int, int]]:
    return list(zip(net.segments.src.tolist(), net.segments.dst.tolist(), strict=True))


def test_segments_in_csr_order_with_lengths_headings_and_climbs() -> None:
    # N0 at the origin, N1 300 m east, N2 400 m north (N1-N2 is 500 m)
    net = _build([(0, 0), (300, 0), (0, 400)], alt=[10.0, 25.0, 5.0], los_range_m=510.0)
    assert _pairs(net) == [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]
    assert net.segments.indptr.tolist() == [0, 2, 4, 6]
    assert net.segments.geometric_length_m == pytest.approx([300, 400, 300, 500, 400, 500])
    assert net.segments.climb_m.tolist() == [15.0, -5.0, -15.0, -20.0, 5.0, 20.0]
    h = net.segments.heading_rad
    assert h[0] == pytest.approx(0.0, abs=1e-9)  # due east: atan2(0, 300)
    assert h[1] == pytest.approx(math.pi / 2)  # due north
    assert abs(h[2]) == pytest.approx(math.pi)  # due west
    assert h[3] == pytest.approx(math.atan2(400, -300))
    assert len(net.segments) == 6
    assert net.n_segments == 6
    assert net.mean_out_degree == 2.0
    assert net.incoming[0].tolist() == [0, 2, 4, 6]
    assert [net.incoming[1][a:b].tolist() for a, b in [(0, 2), (2, 4), (4, 6)]] == [
        [2, 4], [0, 5], [1, 3]]  # segments into N0: 1->0, 2->0; into N1: 0->1, 2->1 ...
    assert net.out_segments(1) == slice(2, 4)


def test_range_is_inclusive_and_pairs_farther_are_left_out() -> None:
    net = _build([(0, 0), (300, 0), (0, 400)], los_range_m=400.0)
    assert _pairs(net) == [(0, 1), (0, 2), (1, 0), (2, 0)]  # N1-N2 (500 m) is out of range
    assert candidate_pairs(np.array([0.0, 300.0, 0.0]), np.array([0.0, 0.0, 400.0]),
                           300.0).tolist() == [[0, 1]]
    assert candidate_pairs(np.array([0.0]), np.array([0.0]), 10.0).shape == (0, 2)


def test_segment_lookups() -> None:
    net = _build([(0, 0), (300, 0), (0, 400), (2000, 0)], los_range_m=510.0)
    assert net.segment_index(0, 2) == 1
    assert net.segment_index(1, 0) == 2
    assert net.segment_index(2, 1) == 5
    assert net.segment_index(0, 0) == -1
    assert net.segment_index(0, 3) == -1  # N3 has no segment at all
    assert net.segment_index(3, 0) == -1
    assert net.segment_index(2, 3) == -1  # past the last segment of N2
    assert net.out_segments(3) == slice(6, 6)
    assert net.index("N2") == 2
    with pytest.raises(StationNotFound):
        net.index("N9")
    with pytest.raises(StationNotFound):
        net.index(["N1"])  # type: ignore[arg-type]


def test_matrix_leaves_out_infinite_and_nan_weights() -> None:
    net = _build([(0, 0), (300, 0), (0, 400)], los_range_m=510.0)
    w = np.array([1.0, np.inf, 3.0, np.nan, 5.0, 6.0])
    m = net.matrix(w)
    assert m.shape == (3, 3)
    assert m.indptr.dtype == np.int32
    assert m.indices.dtype == np.int32
    assert m.toarray().tolist() == [[0.0, 1.0, 0.0], [3.0, 0.0, 0.0], [5.0, 6.0, 0.0]]
    m.data[:] = 0.0  # the network's own arrays are not shared
    assert net.segments.geometric_length_m[0] == pytest.approx(300.0)


def test_components_largest_first_then_by_first_station() -> None:
    # N0-N1 and N3-N4-N5 within range, N2 alone (strongly connected: both directions exist)
    net = _build([(0, 0), (300, 0), (5000, 0), (10000, 0), (10300, 0), (10600, 0)],
                 los_range_m=400.0)
    assert net.components() == [[3, 4, 5], [0, 1], [2]]
    two = _build([(0, 0), (5000, 0)], los_range_m=400.0)
    assert two.components() == [[0], [1]]
    assert two.mean_out_degree == 0.0
    empty = Network.build(name="e", ids=[], names=[], lon=np.zeros(0), lat=np.zeros(0),
                          altitude_m=np.zeros(0), pads=np.zeros(0, dtype=int),
                          projection=PROJ)
    assert empty.components() == []
    assert empty.mean_out_degree == 0.0
    assert empty.n_stations == 0


def test_distance_scale_scales_flown_lengths_and_straight_lines() -> None:
    net = _build([(0, 0), (300, 0), (0, 400)], los_range_m=510.0)
    far = net.scaled(10)
    assert far.distance_scale == 10.0
    assert far.length_m == pytest.approx([3000, 4000, 3000, 5000, 4000, 5000])
    assert net.length_m == pytest.approx([300, 400, 300, 500, 400, 500])
    assert far.straight_line_m(1, 2) == pytest.approx(5000.0)
    assert net.straight_line_m(2, 1) == pytest.approx(500.0)
    assert far.segments is net.segments
    built = _build([(0, 0), (300, 0)], los_range_m=500.0, distance_scale=2.5)
    assert built.distance_scale == 2.5
    assert built.length_m == pytest.approx([750.0, 750.0])


@pytest.mark.parametrize("scale", [0.0, -1.0, float("nan"), float("inf")])
def test_a_bad_distance_scale_is_refused(scale: float) -> None:
    net = _build([(0, 0), (300, 0)], los_range_m=510.0)
    with pytest.raises(ValidationError) as err:
        net.scaled(scale)
    assert str(err.value) == f"distance_scale: got {scale!r}, expected a finite number > 0"


def test_build_keeps_its_settings() -> None:
    net = _build([(0, 0), (300, 0)], los_range_m=500, clearance_m=7, cruise_altitude_m=60,
                 ground_elevation_m=12)
    assert net.name == "hand"
    assert (net.los_range_m, net.clearance_m) == (500.0, 7.0)
    assert isinstance(net.los_range_m, float)
    assert isinstance(net.clearance_m, float)
    assert (net.cruise_altitude_m, net.ground_elevation_m) == (60.0, 12.0)
    assert isinstance(net.cruise_altitude_m, float)
    assert isinstance(net.ground_elevation_m, float)
    assert net.explicit_segments is False
    assert net.x == pytest.approx([0.0, 300.0], abs=1e-6)
    assert net.y == pytest.approx([0.0, 0.0], abs=1e-6)
    assert net.pads.dtype == np.int64
    assert net.lon.dtype == np.float64
    assert net.altitude_m.dtype == np.float64
    default = _build([(0, 0), (300, 0)])
    assert (default.los_range_m, default.clearance_m) == (1000.0, 20.0)
    assert default.cruise_altitude_m is None
    assert default.ground_elevation_m is None


def test_a_zone_blocks_the_segments_that_cross_it_grown_by_the_clearance() -> None:
    # N0 (0, 0), N1 (400, 0), N2 (0, 300); a wall x in [190, 210], y in [-100, 50]
    zones = [_zone_m("Wall", 190, 210, -100, 50, reason="works")]
    net = _build([(0, 0), (400, 0), (0, 300)], zones=zones, los_range_m=600.0,
                 clearance_m=10.0)
    # N0-N1 crosses it; N1-N2 runs from (400, 0) to (0, 300): at x = 200, y = 150, which is
    # 100 m above the wall's top (50 m) plus the 10 m clearance
    assert _pairs(net) == [(0, 2), (1, 2), (2, 0), (2, 1)]
    (z,) = net.zones
    assert (z.name, z.reason, z.applicability) == ("Wall", "works", "")
    assert z.limits.unlimited
    assert z.polygon_m.bounds == pytest.approx((190, -100, 210, 50), abs=1e-6)
    # grown by 110 m the wall reaches y = 160, and N1-N2 is blocked too
    wide = _build([(0, 0), (400, 0), (0, 300)], zones=zones, los_range_m=600.0,
                  clearance_m=110.0)
    assert _pairs(wide) == [(0, 2), (2, 0)]


def test_a_line_inside_a_zones_hole_is_not_blocked() -> None:
    # a ring whose hole holds both stations: the line between them stays in the hole, 5 m
    # clearance included (the hole shrinks to x in [115, 285], y in [-35, 35])
    zones = [_zone_m("Ring", 100, 300, -50, 50, holes=[(110, 290, -40, 40)])]
    net = _build([(150, 0), (250, 0), (450, 0)], zones=zones, los_range_m=150.0,
                 clearance_m=5.0)
    assert _pairs(net) == [(0, 1), (1, 0)]  # N1-N2 (200 m) is out of range anyway
    across = _build([(150, 0), (250, 0), (400, 0)], zones=zones, los_range_m=150.0,
                    clearance_m=5.0)
    assert _pairs(across) == [(0, 1), (1, 0)]  # N1-N2 crosses the ring
    assert len(net.zones[0].polygon_m.interiors) == 1
    assert net.zones[0].polygon_m.area == pytest.approx(200 * 100 - 180 * 80, rel=1e-6)


def test_a_zone_with_vertical_limits_blocks_only_where_the_bands_meet() -> None:
    zones = [_zone_m("Low", 190, 210, -100, 100), _zone_m("High", 590, 610, -100, 100)]
    limits = [VerticalLimits(upper_m=40.0), VerticalLimits(lower_m=120.0)]
    # rooftops at 50 m: above "Low" (0-40 m) and below "High" (from 120 m)
    xy = [(0, 0), (400, 0), (800, 0)]
    net = _build(xy, alt=[50, 50, 50], zones=zones, zone_limits=limits,
                 zone_applicability=["", "[1]"], los_range_m=450.0, clearance_m=5.0)
    assert _pairs(net) == [(0, 1), (1, 0), (1, 2), (2, 1)]
    assert net.zones[1].applicability == "[1]"
    assert net.zone_bands[0].tolist() == [-math.inf, 120.0]
    assert net.zone_bands[1].tolist() == [40.0, math.inf]
    # at a cruise altitude of 130 m every flight reaches into "High"
    high = _build(xy, alt=[50, 50, 50], zones=zones, zone_limits=limits, los_range_m=450.0,
                  clearance_m=5.0, cruise_altitude_m=130.0)
    assert _pairs(high) == [(0, 1), (1, 0)]
    # rooftops at 40 m touch "Low"'s upper limit: blocked (closed bands)
    low = _build(xy, alt=[40, 40, 40], zones=zones, zone_limits=limits, los_range_m=450.0,
                 clearance_m=5.0)
    assert _pairs(low) == [(1, 2), (2, 1)]


def test_blocked_pairs_directly() -> None:
    x, y = np.array([0.0, 400.0, 0.0]), np.array([0.0, 0.0, 300.0])
    pairs = np.array([[0, 1], [0, 2], [1, 2]])
    wall = shapely.box(190, -100, 210, 50)
    assert blocked_pairs(x, y, pairs, [wall], 10.0).tolist() == [True, False, False]
    assert blocked_pairs(x, y, pairs, [wall], 110.0).tolist() == [True, False, True]
    assert blocked_pairs(x, y, pairs, [], 10.0).tolist() == [False, False, False]
    assert blocked_pairs(x, y, pairs[:0], [wall], 10.0).tolist() == []
    bands = (np.array([0.0, 0.0, 0.0]), np.array([30.0, 30.0, 30.0]))
    above = (np.array([50.0]), np.array([np.inf]))
    assert blocked_pairs(x, y, pairs, [wall], 10.0, pair_bands=bands,
                         zone_bands=above).tolist() == [False, False, False]
    assert blocked_pairs(x, y, pairs, [wall], 10.0, pair_bands=bands,
                         zone_bands=(np.array([30.0]), np.array([np.inf]))).tolist() == [
        True, False, False]


def test_build_segments_directly() -> None:
    seg = build_segments(np.array([0.0, 3.0, 0.0]), np.array([0.0, 0.0, 4.0]),
                         np.array([1.0, 2.0, 4.0]), np.array([[1, 2], [0, 2]]))
    assert seg.src.tolist() == [0, 1, 2, 2]
    assert seg.dst.tolist() == [2, 2, 0, 1]
    assert seg.indptr.tolist() == [0, 1, 2, 4]
    assert seg.geometric_length_m.tolist() == [4.0, 5.0, 4.0, 5.0]
    assert seg.climb_m.tolist() == [3.0, 2.0, -3.0, -2.0]
    assert seg.src.dtype == np.int64
    assert seg.dst.dtype == np.int64


def test_explicit_pairs_are_kept_once_and_checked_against_zones() -> None:
    xy = [(0, 0), (400, 0), (0, 300), (5000, 0)]
    net = _build(xy, explicit_pairs=np.array([[1, 0], [0, 1], [3, 0]]), los_range_m=10.0)
    assert net.explicit_segments is True
    assert _pairs(net) == [(0, 1), (0, 3), (1, 0), (3, 0)]  # beyond the range: still kept
    zones = [_zone_m("Wall", 190, 210, -100, 50)]
    with pytest.raises(ValidationError) as err:
        _build(xy, zones=zones, explicit_pairs=np.array([[0, 2], [1, 0]]), clearance_m=10.0)
    assert str(err.value) == "segment N0-N1: crosses a no-fly zone (grown by 10.0 m)"
    with pytest.raises(ValidationError) as err:
        _build(xy, explicit_pairs=np.array([[0, 4]]))
    assert str(err.value) == "explicit_pairs: station index 4 out of range, expected 0..3"
    with pytest.raises(ValidationError) as err:
        _build(xy, explicit_pairs=np.array([[-1, 0]]))
    assert str(err.value) == "explicit_pairs: station index -1 out of range, expected 0..3"
    assert _build(xy, explicit_pairs=np.array([[0, 3]])).n_segments == 2


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"los_range_m": -1.0}, "los_range_m: got -1.0, expected a finite number >= 0"),
        ({"los_range_m": math.inf}, "los_range_m: got inf, expected a finite number >= 0"),
        ({"clearance_m": -0.5}, "clearance_m: got -0.5, expected a finite number >= 0"),
        ({"clearance_m": math.nan}, "clearance_m: got nan, expected a finite number >= 0"),
        ({"cruise_altitude_m": math.nan},
         "cruise_altitude_m: got nan, expected a finite number [m]"),
        ({"ground_elevation_m": math.inf},
         "ground_elevation_m: got inf, expected a finite number [m]"),
    ],
)
def test_bad_ranges_are_refused(kw, message) -> None:
    with pytest.raises(ValidationError) as err:
        _build([(0, 0), (300, 0)], **kw)
    assert str(err.value) == message


def test_zero_ranges_are_accepted() -> None:
    net = _build([(0, 0), (300, 0)], los_range_m=0.0, clearance_m=0.0)
    assert net.n_segments == 0
    assert (net.los_range_m, net.clearance_m) == (0.0, 0.0)


def test_per_station_inputs_must_match_the_ids() -> None:
    lon, lat = PROJ.inverse(np.array([0.0, 300.0]), np.array([0.0, 0.0]))
    args = dict(name="m", ids=["A", "B"], names=["A", "B"], lon=lon, lat=lat,
                altitude_m=np.zeros(2), pads=np.ones(2, dtype=int), projection=PROJ)
    with pytest.raises(ValidationError) as err:
        Network.build(**{**args, "names": ["A"]})
    assert str(err.value) == "names: got 1 values, expected one per station (2, as many as ids)"
    with pytest.raises(ValidationError) as err:
        Network.build(**{**args, "pads": np.ones((2, 1), dtype=int)})
    assert str(err.value) == (
        "pads: got shape (2, 1) values, expected one per station (2, as many as ids)"
    )
    with pytest.raises(ValidationError) as err:
        Network.build(**{**args, "altitude_m": 5.0})
    assert str(err.value) == (
        "altitude_m: got shape () values, expected one per station (2, as many as ids)"
    )


def test_zone_limits_and_windows_must_match_the_zones() -> None:
    zones = [_zone_m("Z", 190, 210, 500, 600)]
    with pytest.raises(ValidationError) as err:
        _build([(0, 0), (300, 0)], zones=zones, zone_limits=[])
    assert str(err.value) == (
        "zone_limits/zone_applicability: got 0/1 entries, expected one per zone (1)"
    )
    with pytest.raises(ValidationError) as err:
        _build([(0, 0), (300, 0)], zones=zones, zone_applicability=["", ""])
    assert str(err.value) == (
        "zone_limits/zone_applicability: got 1/2 entries, expected one per zone (1)"
    )


def test_check_pads() -> None:
    assert check_pads(["a", "b"], [0, 1000]).tolist() == [0, 1000]
    assert check_pads(["a", "b"], np.array([1, 2], dtype=np.int32)).dtype == np.int64
    assert check_pads([], np.zeros(0)).tolist() == []
    with pytest.raises(ValidationError) as err:
        check_pads(["a", "b"], [1, 2, 3])
    assert str(err.value) == "pads: got 3 values for 2 stations"
    with pytest.raises(ValidationError) as err:
        check_pads(["a"], 1)
    assert str(err.value) == "pads: got 0 values for 1 stations"
    with pytest.raises(ValidationError) as err:
        check_pads(["a", "b"], [1.0, 2.0])
    assert str(err.value) == "pads: got float64 values, expected integers"
    with pytest.raises(ValidationError) as err:
        check_pads(["a", "b", "c"], [1, -1, 1001])
    assert str(err.value) == (
        "pads: station 'b' has -1, 'c' has 1001, expected 0 to 1000 pads per station"
    )
    ids = [f"s{i}" for i in range(6)]
    with pytest.raises(ValidationError) as err:
        check_pads(ids, [-1, -2, 0, -3, -4, -5])
    assert str(err.value) == (
        "pads: station 's0' has -1, 's1' has -2, 's3' has -3 and 2 more, expected 0 to 1000 "
        "pads per station"
    )
    with pytest.raises(ValidationError) as err:
        check_pads(ids[:3], [-1, -2, -3])
    assert str(err.value) == (
        "pads: station 's0' has -1, 's1' has -2, 's2' has -3, expected 0 to 1000 pads per "
        "station"
    )


def test_check_spacing() -> None:
    check_spacing(["a"], np.zeros(1), np.zeros(1))
    check_spacing(["a", "b"], np.array([0.0, 1.0]), np.array([0.0, 0.0]))  # exactly 1 m: fine
    with pytest.raises(ValidationError) as err:
        check_spacing(["a", "b", "c"], np.array([0.0, 0.5, 100.0]), np.zeros(3))
    assert str(err.value) == (
        "stations: 'a' and 'b' are 0.50 m apart; expected at least 1 m between stations (one "
        "rooftop is one station with several pads)"
    )
    ids = ["p", "q", "r", "s", "t"]
    x = np.array([0.0, 0.1, 0.2, 50.0, 50.3])
    with pytest.raises(ValidationError) as err:
        check_spacing(ids, x, np.zeros(5))
    # four close pairs, sorted: p-q, p-r, q-r, s-t; three are shown
    assert str(err.value) == (
        "stations: 'p' and 'q' are 0.10 m apart; 'p' and 'r' are 0.20 m apart; 'q' and 'r' "
        "are 0.10 m apart and 1 more pairs; expected at least 1 m between stations (one "
        "rooftop is one station with several pads)"
    )
    with pytest.raises(ValidationError) as err:
        check_spacing(ids[:4], x[:4], np.zeros(4))
    assert "apart; expected" in str(err.value)
    assert "more pairs" not in str(err.value)


def test_straight_lines_and_segments_away_from_the_origin() -> None:
    net = _build([(100, 100), (400, 500), (100, 2000)], los_range_m=600.0)
    assert net.straight_line_m(0, 1) == pytest.approx(500.0)
    assert net.scaled(3).straight_line_m(1, 0) == pytest.approx(1500.0)
    seg = build_segments(np.array([1.0, 4.0]), np.array([1.0, 5.0]), np.array([0.0, 0.0]),
                         np.array([[0, 1]]))
    assert seg.geometric_length_m.tolist() == [5.0, 5.0]
    assert seg.heading_rad[0] == pytest.approx(math.atan2(4.0, 3.0))
    assert seg.indptr.dtype == np.int64


def test_an_unknown_station_is_named_with_the_networks_size() -> None:
    net = _build([(0, 0), (300, 0), (0, 400)], los_range_m=510.0)
    with pytest.raises(StationNotFound) as err:
        net.index("N9")
    assert str(err.value) == _station_not_found("station", "N9", 3)
    with pytest.raises(StationNotFound) as err:
        net.index("N9", field="source")
    assert str(err.value) == _station_not_found("source", "N9", 3)


def _station_not_found(field: str, sid: str, n: int) -> str:
    return str(StationNotFound(field, sid, n))


def test_matrix_weights_are_floats() -> None:
    net = _build([(0, 0), (300, 0), (0, 400)], los_range_m=510.0)
    m = net.matrix(np.array([1, 2, 3, 4, 5, 6]))
    assert m.dtype == np.float64


def test_zone_bands_read_amsl_limits_against_the_ground() -> None:
    zones = [_zone_m("Z", 190, 210, 500, 600)]
    limits = [VerticalLimits(lower_m=150.0, lower_reference="AMSL", upper_m=250.0,
                             upper_reference="AMSL")]
    net = _build([(0, 0), (300, 0)], zones=zones, zone_limits=limits, ground_elevation_m=50.0)
    assert net.zone_bands[0].tolist() == [100.0]
    assert net.zone_bands[1].tolist() == [200.0]


def test_blocked_pairs_reads_each_pairs_own_band() -> None:
    # three pairs crossing one wall 30-40 m up: [10, 60] meets it, [45, 60] and [0, 20] do not
    x = np.array([0.0, 400.0, 0.0, 400.0, 0.0, 400.0])
    y = np.array([0.0, 0.0, 50.0, 50.0, -50.0, -50.0])
    pairs = np.array([[0, 1], [2, 3], [4, 5]])
    wall = shapely.box(190, -100, 210, 100)
    bands = (np.array([10.0, 45.0, 0.0]), np.array([60.0, 60.0, 20.0]))
    zone = (np.array([30.0]), np.array([40.0]))
    assert blocked_pairs(x, y, pairs, [wall], 1.0, pair_bands=bands,
                         zone_bands=zone).tolist() == [True, False, False]
    # bands of the pairs alone, without the zones': every crossing blocks
    assert blocked_pairs(x, y, pairs, [wall], 1.0, pair_bands=bands).tolist() == [
        True, True, True]
    assert blocked_pairs(x, y, pairs, [wall], 1.0, zone_bands=zone).tolist() == [
        True, True, True]


def test_check_spacing_of_two_stations_and_the_order_of_the_pairs() -> None:
    with pytest.raises(ValidationError) as err:
        check_spacing(["a", "b"], np.array([0.0, 0.3]), np.array([5.0, 5.4]))
    assert str(err.value).startswith("stations: 'a' and 'b' are 0.50 m apart; expected")
    # a-d and b-c are close; the pairs are named in the order of their first station
    x = np.array([0.0, 10.0, 10.5, 0.5])
    with pytest.raises(ValidationError) as err:
        check_spacing(["a", "b", "c", "d"], x, np.zeros(4))
    assert str(err.value).startswith(
        "stations: 'a' and 'd' are 0.50 m apart; 'b' and 'c' are 0.50 m apart; expected")


def test_check_pads_counts_the_fourth_bad_station_as_one_more() -> None:
    with pytest.raises(ValidationError) as err:
        check_pads(["a", "b", "c", "d"], [-1, -2, -3, -4])
    assert str(err.value) == (
        "pads: station 'a' has -1, 'b' has -2, 'c' has -3 and 1 more, expected 0 to 1000 pads "
        "per station"
    )


def test_a_climb_through_a_zones_band_is_blocked() -> None:
    # rooftops at 10 m and 60 m either side of a zone closed from 30 m to 40 m: the straight
    # line between them climbs through it
    zones = [_zone_m("Band", 190, 210, -100, 100)]
    limits = [VerticalLimits(lower_m=30.0, upper_m=40.0)]
    net = _build([(0, 0), (400, 0)], alt=[10.0, 60.0], zones=zones, zone_limits=limits,
                 los_range_m=450.0, clearance_m=5.0)
    assert net.n_segments == 0
    flat = _build([(0, 0), (400, 0)], alt=[45.0, 60.0], zones=zones, zone_limits=limits,
                  los_range_m=450.0, clearance_m=5.0)
    assert flat.n_segments == 2


def test_integer_coordinates_and_altitudes_are_stored_as_floats() -> None:
    net = Network.build(name="i", ids=["A", "B"], names=["A", "B"], lon=[151, 152],
                        lat=[-33, -33], altitude_m=[0, 10], pads=[1, 1])
    assert net.lon.dtype == np.float64
    assert net.lat.dtype == np.float64
    assert net.altitude_m.dtype == np.float64
    assert net.altitude_m.tolist() == [0.0, 10.0]


def test_the_network_keeps_its_projection() -> None:
    net = _build([(0, 0), (300, 0)])
    assert net.projection is PROJ
    lon, lat = PROJ.inverse(np.array([0.0, 300.0]), np.array([0.0, 0.0]))
    own = Network.build(name="p", ids=["A", "B"], names=["A", "B"], lon=lon, lat=lat,
                        altitude_m=np.zeros(2), pads=np.ones(2, dtype=int))
    x, y = own.projection.forward(own.lon, own.lat)
    assert x.tolist() == own.x.tolist()
    assert y.tolist() == own.y.tolist()
