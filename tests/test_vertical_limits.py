"""Vertical limits of no-fly zones: which segments and stations a zone's altitude band closes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import shapely

from skyroute.errors import NetworkFileError, ValidationError
from skyroute.io.geojson import network_from_geojson, network_to_geojson
from skyroute.model.geo import LocalProjection
from skyroute.model.network import Network
from skyroute.model.vertical_limits import VerticalLimits

PROJ = LocalProjection(24.94, 60.17)


def _square_lonlat(cx: float, cy: float, half: float) -> shapely.Polygon:
    xs = np.array([cx - half, cx + half, cx + half, cx - half])
    ys = np.array([cy - half, cy - half, cy + half, cy + half])
    lon, lat = PROJ.inverse(xs, ys)
    return shapely.Polygon(np.column_stack([lon, lat]))


def _two_stations(
    limits: VerticalLimits,
    alt: tuple[float, float] = (30.0, 30.0),
    *,
    cruise: float | None = None,
    ground: float | None = None,
) -> Network:
    """Stations 600 m apart east-west with a 100 m square zone on the line between them."""
    lon, lat = PROJ.inverse(np.array([-300.0, 300.0]), np.array([0.0, 0.0]))
    return Network.build(
        name="two",
        ids=["A", "B"],
        names=["A", "B"],
        lon=lon,
        lat=lat,
        altitude_m=np.array(alt),
        pads=np.array([1, 1]),
        zones_lonlat=[("Z", _square_lonlat(0.0, 0.0, 50.0), "test")],
        zone_limits=[limits],
        los_range_m=1000.0,
        clearance_m=10.0,
        projection=PROJ,
        cruise_altitude_m=cruise,
        ground_elevation_m=ground,
    )


def test_segment_under_the_floor_passes() -> None:
    net = _two_stations(VerticalLimits(60.0, "AGL", 120.0, "AGL"))
    assert net.n_segments == 2


def test_segment_inside_the_band_is_blocked() -> None:
    net = _two_stations(VerticalLimits(20.0, "AGL", 40.0, "AGL"))
    assert net.n_segments == 0


def test_segment_above_the_ceiling_passes() -> None:
    net = _two_stations(VerticalLimits(None, "AGL", 25.0, "AGL"))
    assert net.n_segments == 2


def test_zone_without_limits_blocks_at_any_altitude() -> None:
    assert _two_stations(VerticalLimits(), alt=(300.0, 500.0)).n_segments == 0


def test_band_edges_are_closed() -> None:
    # A segment exactly at the floor touches the band: blocked.
    assert _two_stations(VerticalLimits(30.0, "AGL", 90.0, "AGL")).n_segments == 0
    assert _two_stations(VerticalLimits(30.5, "AGL", 90.0, "AGL")).n_segments == 2


def test_climbing_segment_meets_the_band_it_crosses() -> None:
    # From 10 m to 80 m: its band [10, 80] meets a zone from 60 m.
    assert _two_stations(VerticalLimits(60.0, "AGL", None, "AGL"), alt=(10.0, 80.0)).n_segments == 0


def test_cruise_altitude_lifts_the_segment_into_the_zone() -> None:
    limits = VerticalLimits(60.0, "AGL", 120.0, "AGL")
    assert _two_stations(limits, cruise=None).n_segments == 2
    assert _two_stations(limits, cruise=90.0).n_segments == 0
    assert _two_stations(limits, cruise=150.0).n_segments == 0  # climbs through it
    assert _two_stations(limits, cruise=45.0).n_segments == 2


def test_amsl_limits_use_the_ground_elevation() -> None:
    limits = VerticalLimits(70.0, "AMSL", 200.0, "AMSL")
    # Ground 20 m AMSL: the floor is 50 m above ground, the 30 m segment passes.
    assert _two_stations(limits, ground=20.0).n_segments == 2
    # Ground 50 m AMSL: the floor is 20 m above ground, the segment is inside.
    assert _two_stations(limits, ground=50.0).n_segments == 0


def test_amsl_limits_without_ground_elevation_are_refused() -> None:
    with pytest.raises(ValidationError, match="ground_elevation_m"):
        _two_stations(VerticalLimits(70.0, "AMSL", 200.0, "AMSL"))


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((120.0, "AGL", 60.0, "AGL"), "lower 120.0 m is above upper 60.0 m"),
        ((10.0, "MSL", None, "AGL"), "expected one of AGL, AMSL"),
        ((math.nan, "AGL", None, "AGL"), "expected a finite number"),
    ],
)
def test_bad_limits_are_refused(args: tuple, match: str) -> None:
    with pytest.raises(ValidationError, match=match):
        VerticalLimits(*args)


def _doc(zone_props: dict, alt: float = 30.0, coll: dict | None = None) -> dict:
    lon, lat = PROJ.inverse(np.array([-300.0, 300.0]), np.array([0.0, 0.0]))
    ring = [list(p) for p in _square_lonlat(0.0, 0.0, 50.0).exterior.coords]
    station = [
        {
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [float(lon[k]), float(lat[k])]},
            "properties": {"id": sid, "altitude_m": alt, "pads": 1},
        }
        for k, sid in enumerate("AB")
    ]
    zone = {
        "type": "Feature",
        "geometry": {"type": "Polygon", "coordinates": [ring]},
        "properties": {"name": "Z", **zone_props},
    }
    props = {"los_range_m": 1000, "clearance_m": 10, **(coll or {})}
    return {"type": "FeatureCollection", "properties": props, "features": [*station, zone]}


def test_network_file_reads_the_limits() -> None:
    under = network_from_geojson(_doc({"lower_limit_m": 60, "upper_limit_m": 120}))
    inside = network_from_geojson(_doc({"lower_limit_m": 20, "upper_limit_m": 40}))
    plain = network_from_geojson(_doc({}))
    assert (under.n_segments, inside.n_segments, plain.n_segments) == (2, 0, 0)
    assert under.zones[0].limits == VerticalLimits(60.0, "AGL", 120.0, "AGL")


def test_network_file_round_trips_limits_windows_cruise_and_ground() -> None:
    window = [{"permanent": "NO", "schedule": [{"day": ["MON"], "startTime": "08:00:00.00Z"}]}]
    doc = _doc(
        {
            "lower_limit_m": 60.5,
            "lower_reference": "AMSL",
            "upper_limit_m": None,
            "applicability": window,
        },
        coll={"cruise_altitude_m": 45.0, "ground_elevation_m": 12.0},
    )
    net = network_from_geojson(doc)
    again = network_from_geojson(json.loads(json.dumps(network_to_geojson(net))))
    zone = again.zones[0]
    assert zone.limits == VerticalLimits(60.5, "AMSL", None, "AGL")
    assert json.loads(zone.applicability) == window
    assert (again.cruise_altitude_m, again.ground_elevation_m) == (45.0, 12.0)
    assert again.n_segments == net.n_segments == 2  # 30 m and 45 m cruise: under 48.5 m AGL
    props = network_to_geojson(again)["features"][2]["properties"]
    assert props["lower_limit_m"] == 60.5
    assert props["lower_reference"] == "AMSL"
    assert props["upper_limit_m"] is None


def test_unlimited_zone_writes_no_limit_properties() -> None:
    props = network_to_geojson(network_from_geojson(_doc({})))["features"][2]["properties"]
    assert "lower_limit_m" not in props
    assert "applicability" not in props


@pytest.mark.parametrize(
    ("zone_props", "coll", "match"),
    [
        ({"lower_limit_m": "high"}, None, "'lower_limit_m' is 'high', expected a finite number"),
        ({"upper_reference": "QNH"}, None, "'upper_reference' is 'QNH', expected one of AGL"),
        ({"lower_limit_m": 90, "upper_limit_m": 30}, None, "lower 90.0 m is above upper 30.0 m"),
        ({"lower_limit_m": 90, "lower_reference": "AMSL"}, None, "no 'ground_elevation_m'"),
        ({}, {"cruise_altitude_m": -5}, "'cruise_altitude_m' is -5, expected a finite number"),
    ],
)
def test_bad_limits_in_a_network_file_name_the_field(
    zone_props: dict, coll: dict | None, match: str
) -> None:
    with pytest.raises(NetworkFileError, match=match) as info:
        network_from_geojson(_doc(zone_props, coll=coll))
    assert "\n" not in str(info.value)


def test_station_under_a_zone_floor_is_allowed_inside_its_band_is_not() -> None:
    doc = _doc({"lower_limit_m": 60, "upper_limit_m": 120})
    # Put station A inside the zone's outline.
    zlon, zlat = PROJ.inverse(np.array([0.0]), np.array([0.0]))
    doc["features"][0]["geometry"]["coordinates"] = [float(zlon[0]), float(zlat[0])]
    assert network_from_geojson(doc).n_stations == 2
    doc["features"][0]["properties"]["altitude_m"] = 80.0
    with pytest.raises(NetworkFileError, match="station 'A': lies inside no-fly zone 'Z'"):
        network_from_geojson(doc)


def _brute_force_segments(
    x: np.ndarray,
    y: np.ndarray,
    alt: np.ndarray,
    zones_m: list[shapely.Polygon],
    bands: list[tuple[float, float]],
    clearance: float,
    los: float,
    cruise: float | None,
) -> set[tuple[int, int]]:
    """Every ordered pair checked one by one: range, then each zone's outline and band."""
    out = set()
    for i in range(len(x)):
        for j in range(len(x)):
            if i == j or math.hypot(x[i] - x[j], y[i] - y[j]) > los:
                continue
            heights = [alt[i], alt[j]] + ([cruise] if cruise is not None else [])
            lo, hi = min(heights), max(heights)
            line = shapely.LineString([(x[i], y[i]), (x[j], y[j])])
            blocked = False
            for zone, (zlo, zhi) in zip(zones_m, bands, strict=True):
                if not line.intersects(zone.buffer(clearance)):
                    continue
                if lo <= zhi and hi >= zlo:
                    blocked = True
            if not blocked:
                out.add((i, j))
    return out


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_segments_match_a_brute_force_band_check(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 25
    x, y = rng.uniform(-1500, 1500, n), rng.uniform(-1500, 1500, n)
    alt = rng.uniform(5.0, 90.0, n)
    lon, lat = PROJ.inverse(x, y)
    zones, limits, bands = [], [], []
    for k in range(6):
        cx, cy = rng.uniform(-1200, 1200, 2)
        zones.append((f"z{k}", _square_lonlat(cx, cy, rng.uniform(40, 200)), ""))
        lo = None if rng.random() < 0.3 else float(rng.uniform(0, 80))
        hi = None if rng.random() < 0.3 else float((lo or 0.0) + rng.uniform(5, 80))
        limits.append(VerticalLimits(lo, "AGL", hi, "AGL"))
        bands.append((-math.inf if lo is None else lo, math.inf if hi is None else hi))
    cruise = None if seed % 2 == 0 else 60.0
    net = Network.build(
        name="r",
        ids=[f"s{i}" for i in range(n)],
        names=[f"s{i}" for i in range(n)],
        lon=lon,
        lat=lat,
        altitude_m=alt,
        pads=np.ones(n, dtype=np.int64),
        zones_lonlat=zones,
        zone_limits=limits,
        los_range_m=900.0,
        clearance_m=15.0,
        projection=PROJ,
        cruise_altitude_m=cruise,
    )
    expected = _brute_force_segments(
        net.x, net.y, alt, [z.polygon_m for z in net.zones], bands, 15.0, 900.0, cruise
    )
    got = set(zip(net.segments.src.tolist(), net.segments.dst.tolist(), strict=True))
    assert got == expected
    # The bands matter on these instances: ignoring them would remove segments.
    unbanded = _brute_force_segments(
        net.x,
        net.y,
        alt,
        [z.polygon_m for z in net.zones],
        [(-math.inf, math.inf)] * 6,
        15.0,
        900.0,
        cruise,
    )
    assert unbanded < expected
