"""Flight levels per heading sector (docs/model.md, "Flight levels").

Expected sectors, altitudes, climb energies and conflicts are worked out by hand from the
documented rules: sector ``k = floor(heading / (360 / N))`` of the compass track, level ``k``
at ``base + k * spacing`` (base: the cruise altitude, else the highest rooftop + 30 m), the
climb of the profile ``u -> level -> v`` priced ``m g dh / 0.6`` with ``g = 9.81``.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import shapely
from click.testing import CliRunner

from skyroute.errors import ValidationError
from skyroute.model.airspace import DEFAULT_HEADWAY_S, MemoryAirspaceCalendar, leg_conflicts
from skyroute.model.crossings import find_crossings
from skyroute.model.evaluate import Context
from skyroute.model.geo import LocalProjection
from skyroute.model.levels import (
    FlightLevels,
    Obstacles,
    compass_heading_deg,
    leg_cruise_altitude_m,
    leg_level,
    sector_of,
    with_levels,
)
from skyroute.model.network import Network
from skyroute.model.request import Request
from skyroute.model.vertical_limits import VerticalLimits
from skyroute.model.wind import ConstantWind
from skyroute.planners import get_planner
from skyroute.simulation.approaches import close_approaches
from skyroute.simulation.conflicts import fleet_conflicts, segment_conflicts
from skyroute.simulation.experiment import ExperimentConfig
from skyroute.simulation.simulator import simulate

H = DEFAULT_HEADWAY_S
PROJ = LocalProjection(151.2, -33.87)


def build(
    xy: list[tuple[float, float]],
    pairs: list[tuple[int, int]],
    altitudes: list[float] | None = None,
    cruise: float | None = None,
    zones: list[tuple[shapely.Polygon, VerticalLimits]] = (),  # type: ignore[assignment]
) -> Network:
    """Stations at local positions [m] with the listed segments."""
    x = np.array([p[0] for p in xy], dtype=float)
    y = np.array([p[1] for p in xy], dtype=float)
    lon, lat = PROJ.inverse(x, y)
    ids = [f"P{i}" for i in range(len(xy))]
    zones_lonlat = []
    for i, (poly, _) in enumerate(zones):
        ring = np.asarray(poly.exterior.coords)
        zlon, zlat = PROJ.inverse(ring[:, 0], ring[:, 1])
        zones_lonlat.append((f"Z{i}", shapely.Polygon(np.column_stack([zlon, zlat])), ""))
    return Network.build(
        projection=PROJ,
        name="t",
        ids=ids,
        names=ids,
        lon=lon,
        lat=lat,
        altitude_m=np.asarray(altitudes if altitudes is not None else [0.0] * len(xy)),
        pads=np.ones(len(xy), dtype=np.int64),
        zones_lonlat=zones_lonlat,
        zone_limits=[lim for _, lim in zones],
        los_range_m=10_000.0,
        clearance_m=5.0,
        explicit_pairs=np.array(pairs, dtype=np.int64),
        cruise_altitude_m=cruise,
    )


def x_network() -> Network:
    """W(0)-E(1) and S(2)-N(3), 2 km long, crossing at the origin."""
    return build([(-1000, 0), (1000, 0), (0, -1000), (0, 1000)], [(0, 1), (2, 3)])


def seg(net: Network, a: str, b: str) -> int:
    return net.segment_index(net.index(a), net.index(b))


# ------------------------------------------------------------------ sectors


@pytest.mark.parametrize(
    ("heading", "count", "sector"),
    [
        (0.0, 2, 0),
        (179.9, 2, 0),
        (180.0, 2, 1),  # the boundary starts the next sector
        (180.0 - 1e-12, 2, 1),  # rounding of atan2: on the boundary
        (359.9, 2, 1),
        (360.0, 2, 0),
        (89.9, 4, 0),
        (90.0, 4, 1),
        (270.0, 4, 3),
        (269.9, 4, 2),
        (119.9, 3, 0),
        (120.0, 3, 1),
        (240.0, 3, 2),
        (-90.0, 4, 3),  # = 270
        (45.0, 1, 0),
        (315.0, 1, 0),
    ],
)
def test_sector_of_a_heading_at_and_beside_the_boundaries(heading, count, sector) -> None:
    assert sector_of(heading, count) == sector


def test_compass_heading_of_the_four_axes() -> None:
    # beta = atan2(dy, dx): east 0, north pi/2, south -pi/2, west pi
    got = compass_heading_deg(np.array([0.0, math.pi / 2, -math.pi / 2, math.pi]))
    assert got == pytest.approx([90.0, 0.0, 180.0, 270.0], abs=1e-12)


def test_each_direction_of_the_cross_gets_its_sector() -> None:
    net = x_network()
    by_count = {
        # W->E 90 deg, E->W 270, S->N 0, N->S 180
        2: {("P0", "P1"): 0, ("P1", "P0"): 1, ("P2", "P3"): 0, ("P3", "P2"): 1},
        4: {("P0", "P1"): 1, ("P1", "P0"): 3, ("P2", "P3"): 0, ("P3", "P2"): 2},
    }
    for count, want in by_count.items():
        lv = with_levels(net, FlightLevels(count))
        for (a, b), level in want.items():
            assert leg_level(lv, a, b) == level, (count, a, b)


# ---------------------------------------------------------------- altitudes


def test_level_altitudes_on_a_cruise_network() -> None:
    net = build([(0, 0), (0, 500)], [(0, 1)], altitudes=[10, 40], cruise=100.0)
    lv = with_levels(net, FlightLevels(2, 25.0))
    assert leg_cruise_altitude_m(lv, seg(lv, "P0", "P1")) == 100.0  # north: level 0
    assert leg_cruise_altitude_m(lv, seg(lv, "P1", "P0")) == 125.0  # south: level 1
    assert leg_cruise_altitude_m(net, seg(net, "P1", "P0")) == 100.0  # no levels: the cruise


def test_without_a_cruise_altitude_level_zero_is_30_m_above_the_highest_roof() -> None:
    net = build([(0, 0), (0, 500), (400, 0)], [(0, 1), (0, 2)], altitudes=[10, 40, 25])
    lv = with_levels(net, FlightLevels(4))
    # highest roof 40 m: base 70 m; north (0 deg) level 0, east (90) 1, south 2, west 3
    assert leg_cruise_altitude_m(lv, seg(lv, "P0", "P1")) == 70.0
    assert leg_cruise_altitude_m(lv, seg(lv, "P0", "P2")) == 100.0
    assert leg_cruise_altitude_m(lv, seg(lv, "P1", "P0")) == 130.0
    assert leg_cruise_altitude_m(lv, seg(lv, "P2", "P0")) == 160.0
    assert leg_cruise_altitude_m(net, seg(net, "P0", "P1")) is None  # rooftop to rooftop


# ------------------------------------------------------------------- energy


def test_climb_energy_is_the_gain_to_the_level_priced_m_g_dh_over_efficiency(m200) -> None:
    net = build([(0, 0), (0, 500)], [(0, 1)], altitudes=[10, 40], cruise=100.0)
    lv = with_levels(net, FlightLevels(2, 30.0))
    calm = ConstantWind(0.0, 0.0)
    plain, levelled = Context(net, m200, calm), Context(lv, m200, calm)
    mass = 4.69 + 0.5
    for a, b, extra_m in (
        # north at level 0 (100 m): 90 m up from the 10 m roof; without levels the net 30 m
        ("P0", "P1", 90.0 - 30.0),
        # south at level 1 (130 m): 90 m up from the 40 m roof; without levels a free descent
        ("P1", "P0", 90.0 - 0.0),
    ):
        e_plain = plain.segment(0.5, 0.0, seg(net, a, b))[1]
        e_level = levelled.segment(0.5, 0.0, seg(lv, a, b))[1]
        assert e_level - e_plain == pytest.approx(mass * 9.81 * extra_m / 0.6, rel=1e-9)


def test_a_roof_above_the_level_is_climbed_to_after_it(m200) -> None:
    # roofs 10 m and 150 m, cruise 100 m: north (level 0, 100 m) climbs 90 m, then 50 m more
    # to the 150 m roof: 140 m, the same as the net climb; south (level 1, 130 m) descends 20 m
    # to its level and 120 m to the 10 m roof: no gain, as without levels
    net = build([(0, 0), (0, 500)], [(0, 1)], altitudes=[10, 150], cruise=100.0)
    lv = with_levels(net, FlightLevels(2, 30.0))
    assert lv.segments.climb_m[seg(lv, "P0", "P1")] == 140.0
    assert lv.segments.climb_m[seg(lv, "P1", "P0")] == 0.0
    calm = ConstantWind(0.0, 0.0)
    plain, levelled = Context(net, m200, calm), Context(lv, m200, calm)
    for a, b in (("P0", "P1"), ("P1", "P0")):
        e_plain = plain.segment(0.5, 0.0, seg(net, a, b))[1]
        assert levelled.segment(0.5, 0.0, seg(lv, a, b))[1] == pytest.approx(e_plain, rel=1e-12)


# ------------------------------------------------------- corridors, crossings


def head_on_calendar(count: int) -> tuple[Network, MemoryAirspaceCalendar, int]:
    net = with_levels(build([(0, 0), (0, 3000)], [(0, 1)], cruise=60.0), FlightLevels(count))
    air = MemoryAirspaceCalendar.for_network(net)
    air.book("north", [(seg(net, "P0", "P1"), 0.0, 200.0)])
    return net, air, seg(net, "P1", "P0")


def test_two_head_on_legs_meet_at_one_level_and_not_at_two() -> None:
    # P1->P0 departs at 60 s: both on the corridor over [60, 200]; the stations are passed
    # 60 s (P1: 200 vs 60) and 260 s (P0: 0 vs 260) apart, far more than the headway
    _, air1, back1 = head_on_calendar(1)
    (c,) = leg_conflicts(air1, back1, 60.0, 260.0)
    assert c.kind == "head-on"
    assert c.owner == "north"
    _, air2, back2 = head_on_calendar(2)
    assert leg_conflicts(air2, back2, 60.0, 260.0) == []


def head_on_fleet(count: int, drone) -> tuple[Network, list]:
    """Two drones on one 3 km corridor, P0->P1 at 0 s and P1->P0 at 60 s, unchecked in the
    air: on the corridor together over [60, 200] s, their stations passed >= 60 s apart."""
    plain = build([(0, 0), (0, 3000)], [(0, 1)], cruise=60.0)
    net = with_levels(plain, FlightLevels(count))
    reqs = [Request("a", "P0", "P1", 0.0, 0.5), Request("b", "P1", "P0", 60.0, 0.5)]
    dijkstra = {"dijkstra": get_planner("dijkstra")}
    plans = simulate(net, drone, ConstantWind(0.0, 0.0), reqs, dijkstra)["dijkstra"]
    assert all(p.delivered for p in plans)
    return net, plans


def test_fleet_counters_follow_the_levels(m200) -> None:
    counts = {}
    for count in (1, 2):
        net, plans = head_on_fleet(count, m200)
        counts[count] = (
            [c.kind for c in segment_conflicts(plans, H, network=net)],
            [c.kind for c in fleet_conflicts(plans, net, H)],
        )
    assert counts[1] == (["head-on"], ["head-on"])
    assert counts[2] == ([], [])


def test_crossing_points_per_level() -> None:
    net = x_network()
    assert find_crossings(net).n_points == 1
    two = find_crossings(with_levels(net, FlightLevels(2)))
    # level 0: W->E (90) and S->N (0); level 1: E->W (270) and N->S (180)
    assert two.n_points == 2
    assert sorted(two.level.tolist()) == [0, 1]
    # four levels: every direction alone on its level, no crossing at all
    assert find_crossings(with_levels(net, FlightLevels(4))).n_points == 0


def test_a_crossing_between_two_sectors_vanishes() -> None:
    # W->E and N->S, 2000 m each, both reach the centre at 100 s when flown in 200 s
    for count, met in ((1, ["crossing"]), (2, [])):
        net = with_levels(x_network(), FlightLevels(count))
        air = MemoryAirspaceCalendar.for_network(net)
        air.book("east", [(seg(net, "P0", "P1"), 0.0, 200.0)])
        got = leg_conflicts(air, seg(net, "P3", "P2"), 0.0, 200.0)
        assert [c.kind for c in got] == met, count
    # on one level (2 levels: W->E and S->N both level 0) the crossing stays
    net = with_levels(x_network(), FlightLevels(2))
    air = MemoryAirspaceCalendar.for_network(net)
    air.book("east", [(seg(net, "P0", "P1"), 0.0, 200.0)])
    (c,) = leg_conflicts(air, seg(net, "P2", "P3"), 0.0, 200.0)
    assert c.kind == "crossing"
    assert c.resource.endswith("at level 0")


def test_stations_are_shared_by_every_level() -> None:
    # P0->P1 north (level 0) lands at P1 at 200 s; P1->P2 west (level 1) leaves P1 at 202 s
    net = with_levels(
        build([(0, 0), (0, 2000), (-2000, 2000)], [(0, 1), (1, 2)], cruise=60.0),
        FlightLevels(2),
    )
    air = MemoryAirspaceCalendar.for_network(net)
    air.book("a", [(seg(net, "P0", "P1"), 0.0, 200.0)])
    (c,) = leg_conflicts(air, seg(net, "P1", "P2"), 202.0, 402.0)
    assert c.kind == "station"


# ------------------------------------------------------------ zones, buildings


def test_a_level_never_enters_a_zone_band() -> None:
    # a zone across the line P0-P1 closing 110 m and up; cruise 100 m, spacing 30 m:
    # northbound level 0 (100 m) flies under it, southbound level 1 (130 m) would enter it
    zone = (shapely.box(-100, 200, 100, 300), VerticalLimits(lower_m=110.0))
    net = build([(0, 0), (0, 500)], [(0, 1)], altitudes=[10, 10], cruise=100.0, zones=[zone])
    assert seg(net, "P1", "P0") >= 0
    lv = with_levels(net, FlightLevels(2, 30.0))
    assert seg(lv, "P0", "P1") >= 0
    assert seg(lv, "P1", "P0") == -1
    # its band: the southbound level at 130 m is in [110, inf); the northbound 100 m is not
    assert leg_cruise_altitude_m(lv, seg(lv, "P0", "P1")) == 100.0
    assert len(lv.levels.segment_level) == lv.n_segments == 1  # type: ignore[union-attr]


def test_buildings_are_cleared_at_the_level_altitude() -> None:
    # a bridge over the line from 120 to 140 m; clearance 5 m: level 0 at 100 m passes under
    # (100 < 115), level 1 at 130 m would fly through it
    net = build([(0, 0), (0, 500)], [(0, 1)], altitudes=[10, 10], cruise=100.0)
    bridge = Obstacles((shapely.box(-50, 200, 50, 260),), np.array([120.0]), np.array([140.0]))
    lv = with_levels(net, FlightLevels(2, 30.0), bridge)
    assert seg(lv, "P0", "P1") >= 0
    assert seg(lv, "P1", "P0") == -1


# ------------------------------------------------------------ close approaches


def test_close_approaches_see_the_levels(m200) -> None:
    # the head-on pair passes each other in the air (at 130 s, 1950 m from P0)
    found = {}
    for count in (1, 2):
        net, plans = head_on_fleet(count, m200)
        found[count] = close_approaches(plans, net)
    (one,) = found[1]
    assert one.where == "corridor"
    assert one.horizontal_m == pytest.approx(0.0, abs=1e-6)
    assert found[2] == []  # 30 m apart vertically


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize("count", [0, -1, 1.5, 10**9, 37, True, "2", None])
def test_bad_level_counts_are_named(count) -> None:
    with pytest.raises(ValidationError, match=r"levels: got .*expected a whole number .*1 to 36"):
        FlightLevels(count)


@pytest.mark.parametrize("spacing", [0.0, -5.0, math.nan, math.inf, 1e9, True])
def test_bad_level_spacings_are_named(spacing) -> None:
    with pytest.raises(ValidationError, match=r"level_spacing_m: got .*expected a number > 0"):
        FlightLevels(2, spacing)


@pytest.mark.parametrize("segment", [1.7, "1", True, -1, 10**6, None])
def test_bad_segment_of_a_leg_altitude_is_named(segment) -> None:
    lv = with_levels(x_network(), FlightLevels(2))
    with pytest.raises(ValidationError, match=r"segment: got .*expected an index in \[0, 4\)"):
        leg_cruise_altitude_m(lv, segment)


def test_levels_twice_are_refused() -> None:
    lv = with_levels(x_network(), FlightLevels(2))
    with pytest.raises(ValidationError, match="already flies flight levels"):
        with_levels(lv, FlightLevels(2))


def test_experiment_config_validates_and_applies_levels() -> None:
    with pytest.raises(ValidationError, match="levels: got 0"):
        ExperimentConfig(levels=0, requests=1).flown_network()
    net = ExperimentConfig(levels=4, level_spacing_m=20.0, requests=1).flown_network()
    assert net.levels is not None
    assert net.levels.levels == FlightLevels(4, 20.0)
    assert ExperimentConfig(requests=1).flown_network().levels is None


@pytest.mark.parametrize(
    ("value", "said"),
    [
        ("0", "0 is not in the range 1<=x<=36"),
        ("-1", "-1 is not in the range 1<=x<=36"),
        ("1.5", "'1.5' is not a valid integer"),
        ("1000000000", "1000000000 is not in the range 1<=x<=36"),
    ],
)
def test_cli_levels_bad_input(value, said) -> None:
    from skyroute.cli.main import main

    args = ["plan", "--source", "S01", "--destination", "S20", "--payload-kg", "0.5"]
    result = CliRunner().invoke(main, [*args, "--levels", value, "--planner", "dijkstra"])
    assert result.exit_code == 2
    assert "--levels" in result.output
    assert said in result.output


def test_plan_json_records_the_levels() -> None:
    from skyroute.cli.main import main

    args = ["plan", "--source", "S01", "--destination", "S20", "--payload-kg", "0.5"]
    result = CliRunner().invoke(
        main, [*args, "--levels", "2", "--level-spacing-m", "20", "--planner", "dijkstra", "--json"]
    )
    assert result.exit_code == 0, result.output
    (plan,) = json.loads(result.stdout)
    assert plan["context"]["levels"] == {"count": 2, "spacing_m": 20.0}
    plain = CliRunner().invoke(main, [*args, "--planner", "dijkstra", "--json"])
    assert "levels" not in json.loads(plain.stdout)[0]["context"]


def test_the_service_keys_each_direction_of_a_corridor_on_its_own_level() -> None:
    from skyroute.service.airspace import interval_rows
    from skyroute.service.planning import PlanningState
    from skyroute.service.settings import ServiceSettings

    with pytest.raises(ValidationError, match="levels: got 0"):
        ServiceSettings(levels=0)
    state = PlanningState.from_settings(ServiceSettings(levels=2))
    net = state.network
    assert net.levels is not None
    assert net.levels.levels.count == 2

    def corridor(a: str, b: str) -> str:
        rows = interval_rows(net, state.crossings, H, "x", seg(net, a, b), 0.0, 10.0)
        return next(r["resource"] for r in rows if r["kind"] == "corridor")

    # S01 -> S02 and back: two levels, two resources; without levels one
    assert corridor("S01", "S02") != corridor("S02", "S01")
    plain = PlanningState.from_settings(ServiceSettings())
    k, back = (seg(plain.network, "S01", "S02"), seg(plain.network, "S02", "S01"))
    rows = [
        next(r for r in interval_rows(plain.network, plain.crossings, H, "x", s, 0.0, 10.0))
        for s in (k, back)
    ]
    assert rows[0]["resource"] == rows[1]["resource"]


@pytest.mark.parametrize(
    ("option", "value", "said"),
    [
        ("--levels", "0", "0 is not in the range 1<=x<=36"),
        ("--level-spacing-m", "0", "got '0', expected a finite number in (0, 1000]"),
    ],
)
def test_experiment_cli_refuses_bad_levels_before_any_work(tmp_path, option, value, said) -> None:
    from skyroute.cli.main import main

    out = tmp_path / "res"
    result = CliRunner().invoke(
        main, ["experiment", "--preset", "deconflict", option, value, "--out", str(out)]
    )
    assert result.exit_code == 2
    assert f"Invalid value for '{option}'" in result.output
    assert said in result.output
    assert not out.exists()


def test_experiment_cli_refuses_a_level_spacing_without_levels(tmp_path) -> None:
    from skyroute.cli.main import main

    out = tmp_path / "res"
    args = ["experiment", "--preset", "deconflict", "--level-spacing-m", "20", "--out", str(out)]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2
    assert "Invalid value for '--level-spacing-m'" in result.output
    assert "got 20 without flight levels, expected --levels N with it" in result.output
    assert not out.exists()


def test_experiment_cli_flies_the_levels_and_reports_them(tmp_path) -> None:
    from skyroute.cli.main import main

    out = tmp_path / "res"
    args = ["experiment", "--preset", "deconflict", "--requests", "3", "--planners", "dijkstra"]
    result = CliRunner().invoke(main, [*args, "--levels", "2", "--out", str(out)])
    assert result.exit_code == 0, result.output
    report = (out / "report.md").read_text()
    # sydney-cbd has no cruise altitude: level 0 at its highest roof (230 m) + 30 m
    assert "- flight levels: 2 heading sectors, level 0 at 260 m, 30 m apart" in report


def test_the_station_gap_closes_on_two_levels(m200) -> None:
    # S (P0) at the origin; Y (P1) 3 km due north; X (P2) 3 km at bearing 10 deg. B flies
    # S->Y (track 0 deg) leaving S at 192 s; A flies X->S (track 190 deg) reaching S at 200 s:
    # S is passed 8 s apart, more than the headway, so the rules allow it. On one level they
    # are closest at 196 s, both 60 m from S with 10 deg between them: 2 x 60 sin 5 deg apart.
    bearing = math.radians(10.0)
    plain = build(
        [(0, 0), (0, 3000), (3000 * math.sin(bearing), 3000 * math.cos(bearing))],
        [(0, 1), (0, 2)],
        cruise=60.0,
    )
    reqs = [Request("A", "P2", "P0", 0.0, 0.5), Request("B", "P0", "P1", 192.0, 0.5)]
    found = {}
    for count in (1, 2):
        net = with_levels(plain, FlightLevels(count))
        dijkstra = {"dijkstra": get_planner("dijkstra")}
        plans = simulate(net, m200, ConstantWind(0.0, 0.0), reqs, dijkstra)["dijkstra"]
        assert [p.flights[0].depart_s for p in plans] == pytest.approx([0.0, 192.0])
        assert fleet_conflicts(plans, net, H) == []
        found[count] = close_approaches(plans, net)
    (gap,) = found[1]
    assert gap.where == "station"
    assert gap.time_s == pytest.approx(196.0, abs=1e-6)
    assert gap.horizontal_m == pytest.approx(120.0 * math.sin(math.radians(5.0)), rel=1e-6)
    assert found[2] == []


def test_deconfliction_needs_no_delay_for_head_on_legs_on_two_levels(m200) -> None:
    # the head-on pair of head_on_fleet, now deconflicted: on one level the second drone must
    # wait for the first to clear the corridor (200 s + headway), on two it leaves on time
    plain = build([(0, 0), (0, 3000)], [(0, 1)], cruise=60.0)
    reqs = [Request("a", "P0", "P1", 0.0, 0.5), Request("b", "P1", "P0", 60.0, 0.5)]
    depart = {}
    for count in (1, 2):
        net = with_levels(plain, FlightLevels(count))
        dijkstra = {"dijkstra": get_planner("dijkstra")}
        plans = simulate(net, m200, ConstantWind(0.0, 0.0), reqs, dijkstra, headway_s=H)
        depart[count] = plans["dijkstra"][1].flights[0].depart_s
    assert depart[1] == pytest.approx(200.0 + H, abs=1e-3)
    assert depart[2] == pytest.approx(60.0)


def test_recharge_aware_time_to_go_prices_the_climb_to_the_level(m200) -> None:
    # P0 -> P1 due north is one segment along the straight line: level 0 of 2 at the 100 m
    # cruise, a 90 m climb from the 10 m roofs (none without levels). Scaled so the segment
    # needs 1.5 batteries; the time to go charges what exceeds one: (need - usable) / C x F.
    from skyroute.model.charging import LinearCharging
    from skyroute.planners.los_recharge_aware import recharge_to_go_s

    drone = dataclasses.replace(m200, charging=LinearCharging(full_charge_s=3600.0))
    plain = build([(0, 0), (0, 1000)], [(0, 1)], altitudes=[10, 10], cruise=100.0)
    calm = ConstantWind(0.0, 0.0)
    per_km = Context(plain, drone, calm).segment(0.5, 0.0, 0)[1]
    net = with_levels(plain.scaled(1.5 * drone.usable_j / per_km), FlightLevels(2))
    assert net.segments.climb_m[seg(net, "P0", "P1")] == 90.0
    ctx = Context(net, drone, calm)
    need = ctx.segment(0.5, 0.0, seg(net, "P0", "P1"))[1] + drone.takeoff_j + drone.landing_j
    want = (need - drone.usable_j) / drone.capacity_j * 3600.0
    assert recharge_to_go_s(ctx, 0.5, 0, 1, 0.0) == pytest.approx(want, rel=1e-9)
