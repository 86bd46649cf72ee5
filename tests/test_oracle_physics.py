"""The energy equations written out (tests/oracle/physics.py) against the library's pricing.

Independent of :func:`skyroute.model.pricing.price_segments`: the oracle prices one leg at a
time from its own drone parameters (``tests/oracle/drones.toml``, each value with its source)
with scalar math and vector wind, and a few values are worked out by hand below. A change to
gravity, the Liu form, the wind triangle, the airspeed limit, the climb term, the take-off
cost or a catalogue value fails here. The oracle's own geometry, relative wind, charging
curves and pad rule are pinned by named cases at the end.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import line_network
from oracle.charging import Charging
from oracle.drones import drone_names, load_drone
from oracle.network import Network as OracleNetwork
from oracle.pads import Pads
from oracle.physics import GRAVITY, hover_power_w, liu_power_w, price_leg
from oracle.wind import Wind, relative_deg, velocity, wrap_deg
from oracle.world import world_from_context
from test_oracle_crosscheck import both_drones

import skyroute
from skyroute.io.geojson import load_network
from skyroute.model.drones import get_drone
from skyroute.model.evaluate import Context, evaluate
from skyroute.model.pricing import price_segments
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, relative_wind_deg

# ------------------------------------------------------------ worked by hand
# M100 (3.71 kg, c_h 2.0785, c4 0.02746, c5 0.014735; Choudhry et al. 2021):
#   hover: W = 3.71 * 9.81 = 36.3951 N, P = 2.0785 * 36.3951^1.5 = 456.367 W,
#   one take-off = 20 s of hover at the empty mass = 9127.3 J;
#   level cruise at 10 m/s, calm: T = sqrt((36.3951 - 1.4735)^2 + 2.746^2) = 35.0299 N,
#   P = 2.0785 * 35.0299^1.5 + 0.02746 * 1000 = 430.93 + 27.46 = 458.39 W, so 1 km takes
#   100 s and 45 839 J.
# M200 V2 (4.69 kg, 2 x 174.6 Wh, 38 min hover empty): hover 349.2 Wh / 2280 s = 551.37 W.
M100_HOVER_W = 456.367
M100_TAKEOFF_J = 9127.3
M100_KM_CALM_J = 45_839.0
M200_HOVER_W = 551.368


def test_hand_worked_values(m100, m200) -> None:
    assert float(m100.energy_model.hover_power_w(3.71)) == pytest.approx(M100_HOVER_W, rel=1e-5)
    assert m100.takeoff_j == pytest.approx(M100_TAKEOFF_J, rel=1e-5)
    assert m100.landing_j == pytest.approx(M100_TAKEOFF_J, rel=1e-5)
    assert float(m200.energy_model.hover_power_w(4.69)) == pytest.approx(M200_HOVER_W, rel=1e-5)
    p = price_segments(m100, [1000.0], [0.3], [0.0], 0.0, 0.0, 0.0)
    assert float(p.time_s[0]) == pytest.approx(100.0, rel=1e-12)
    assert float(p.energy_j[0]) == pytest.approx(M100_KM_CALM_J, rel=1e-4)
    # and the oracle's formulas agree with the hand values
    assert hover_power_w(2.0785, 3.71) == pytest.approx(M100_HOVER_W, rel=1e-5)
    assert liu_power_w(2.0785, 0.02746, 0.014735, 3.71, 10.0) * 100.0 == pytest.approx(
        M100_KM_CALM_J, rel=1e-4)
    # and the oracle's own drones (drones.toml) give them too
    mine, big = load_drone("m100"), load_drone("m200v2")
    assert mine.takeoff_j == pytest.approx(M100_TAKEOFF_J, rel=1e-5)
    assert big.hover_power_w(4.69) == pytest.approx(M200_HOVER_W, rel=1e-5)
    leg = price_leg(mine, 1000.0, 0.3, 0.0, 0.0, 0.0, 0.0)
    assert leg is not None
    assert leg[0] == pytest.approx(100.0, rel=1e-12)
    assert leg[1] == pytest.approx(M100_KM_CALM_J, rel=1e-4)


@pytest.mark.parametrize("name", ["m100", "m200v2", "testbed"])
def test_oracle_drone_file_matches_the_catalogue(name: str) -> None:
    """drones.toml (sources cited in it) against skyroute's catalogue, field by field."""
    assert set(drone_names()) == {"m100", "m200v2", "testbed"}
    lib, mine = get_drone(name), load_drone(name)
    for field in ("empty_mass_kg", "max_payload_kg", "battery_wh", "reserve_fraction",
                  "cruise_speed_mps", "climb_efficiency", "takeoff_j", "landing_j",
                  "capacity_j", "usable_j"):
        assert getattr(mine, field) == pytest.approx(getattr(lib, field), rel=1e-12), field
    assert mine.speed_policy == lib.speed_policy
    assert mine.max_airspeed_mps == lib.max_airspeed_mps
    model = lib.energy_model.to_dict()
    for coeff in ("c_h", "c4", "c5"):
        assert getattr(mine, coeff) == pytest.approx(model[coeff], rel=1e-12), coeff
    assert lib.charging.to_dict() == {"model": "linear",
                                      "full_charge_s": mine.charging.full_charge_s}


def test_climb_costs_potential_energy_over_efficiency(m100) -> None:
    level = price_segments(m100, [500.0], [1.0], [0.0], 0.25, 3.0, 40.0)
    up = price_segments(m100, [500.0], [1.0], [30.0], 0.25, 3.0, 40.0)
    down = price_segments(m100, [500.0], [1.0], [-30.0], 0.25, 3.0, 40.0)
    mgh = (3.71 + 0.25) * GRAVITY * 30.0
    assert float(up.energy_j[0] - level.energy_j[0]) == pytest.approx(mgh / 0.6, rel=1e-9)
    assert float(down.energy_j[0]) == pytest.approx(float(level.energy_j[0]), rel=1e-12)
    assert float(up.time_s[0]) == float(level.time_s[0])


def _drones():
    """(library drone, oracle drone) pairs with the same settings."""
    return {
        "m100": both_drones("m100"),
        "m200v2": both_drones("m200v2"),
        "m100-air": both_drones("m100", air_speed=9.0),
        "m200v2-air-limited": both_drones("m200v2", air_speed=14.0, max_airspeed=14.5),
        "m200v2-ground-limited": both_drones("m200v2", max_airspeed=19.0),
    }


HEADINGS = (0.0, 0.7, math.pi / 2, 2.5, math.pi, -2.0, -math.pi / 2)
WINDS = ((0.0, 0.0), (4.0, 0.0), (7.5, 135.0), (11.0, 290.0), (16.0, 45.0))
CLIMBS = (-15.0, 0.0, 25.0)


@pytest.mark.parametrize("name", list(_drones()))
def test_price_segments_matches_the_written_out_equations(name: str) -> None:
    drone, mine = _drones()[name]
    grid = list(itertools.product(HEADINGS, CLIMBS))
    lengths = np.array([800.0 + 37.0 * i for i in range(len(grid))])
    heading = np.array([h for h, _ in grid])
    climb = np.array([c for _, c in grid])
    infeasible = 0
    for payload in (0.0, drone.max_payload_kg / 2, drone.max_payload_kg):
        for speed, frm in WINDS:
            p = price_segments(drone, lengths, heading, climb, payload, speed, frm)
            for i, (h, c) in enumerate(grid):
                ref = price_leg(mine, float(lengths[i]), h, c, payload, speed, frm)
                where = (name, payload, speed, frm, h, c)
                assert bool(p.feasible[i]) == (ref is not None), where
                if ref is None:
                    infeasible += 1
                    assert math.isinf(float(p.energy_j[i])), where
                    continue
                assert float(p.time_s[i]) == pytest.approx(ref[0], rel=1e-12), where
                assert float(p.energy_j[i]) == pytest.approx(ref[1], rel=1e-10), where
    if name.endswith("air") or name.endswith("limited"):
        assert infeasible > 0  # the grid reaches the wind limits of these drones


@pytest.mark.parametrize("name", list(_drones()))
def test_evaluated_plan_totals_from_the_written_out_equations(name: str) -> None:
    drone, _ = _drones()[name]
    net = line_network(2500.0, n=3, altitudes=[10.0, 40.0, 25.0])
    wind = ConstantWind(5.0, 200.0)
    ctx = Context(net, drone, wind)
    world = world_from_context(ctx)
    mine = world.drone
    payload = drone.max_payload_kg / 2
    plan = evaluate(ctx, Request("r", "L0", "L2", 0.0, payload), [0, 1, 2], {1: 1.0})
    legs = []
    for u, v in ((0, 1), (1, 2)):
        link = world.network.link(u, v)
        assert link is not None
        leg = price_leg(mine, world.network.flown_m(link), link.heading_rad, link.climb_m,
                        payload, 5.0, 200.0)
        assert leg is not None
        legs.append(leg)
    stop_cost = mine.takeoff_j + mine.landing_j
    soc_at_stop = 1.0 - (legs[0][1] + stop_cost) / mine.capacity_j
    charge_s = (1.0 - soc_at_stop) * mine.charging.full_charge_s
    assert plan.delivered
    assert plan.energy_j == pytest.approx(legs[0][1] + legs[1][1] + 2 * stop_cost, rel=1e-10)
    assert plan.delivery_time_s == pytest.approx(legs[0][0] + legs[1][0] + charge_s, rel=1e-10)


# ------------------------------------------------- the oracle's own geometry and wind
def test_oracle_geometry_of_a_line_due_north() -> None:
    """Stations 2500 m due north of each other: length 2500 m, heading +90 deg, climb."""
    net = line_network(2500.0, n=3, altitudes=[10.0, 40.0, 25.0])
    world = world_from_context(Context(net, get_drone("m100")))
    up, down = world.network.link(0, 1), world.network.link(1, 0)
    assert up is not None
    assert down is not None
    assert up.length_m == pytest.approx(2500.0, abs=1e-6)
    assert math.degrees(up.heading_rad) == pytest.approx(90.0, abs=1e-6)
    assert math.degrees(down.heading_rad) == pytest.approx(-90.0, abs=1e-6)
    assert (up.climb_m, down.climb_m) == (30.0, -30.0)
    assert world.network.link(0, 2) is None  # 5000 m > the 3750 m range
    assert world.network.scaled(7.0).flown_m(up) == pytest.approx(7 * 2500.0, abs=1e-5)


def test_oracle_geometry_of_the_embedded_network_matches_the_library() -> None:
    """The Sydney file read by the oracle (json + pyproj + shapely) against the library."""
    path = Path(skyroute.__file__).parent / "data" / "sydney-cbd.geojson"
    mine, lib = OracleNetwork.from_geojson(path), load_network(path)
    links = mine.links()
    seg = lib.segments
    assert [(lk.u, lk.v) for lk in links] == list(zip(seg.src.tolist(), seg.dst.tolist(),
                                                         strict=True))
    # (the library rounds its projection centre to 1e-9 deg: differences of ~1e-11)
    assert np.allclose([lk.length_m for lk in links], seg.geometric_length_m, rtol=1e-9,
                       atol=0)
    assert np.allclose([lk.heading_rad for lk in links], seg.heading_rad, rtol=0, atol=1e-9)
    assert np.allclose([lk.climb_m for lk in links], seg.climb_m, rtol=0, atol=1e-12)
    # the zones remove segments: fewer than every pair within range
    within = sum(1 for u in range(mine.n) for v in range(mine.n) if u != v and math.hypot(
        mine.x[v] - mine.x[u], mine.y[v] - mine.y[u]) <= mine.los_range_m)
    assert len(links) < within


@pytest.mark.parametrize(("from_deg", "heading_deg", "alpha"), [
    (0.0, -90.0, 0.0),      # a north wind on a southbound segment: tailwind
    (0.0, 90.0, 180.0),     # ... on a northbound one: headwind (+180, not -180)
    (270.0, 0.0, 0.0),      # a west wind on an eastbound segment: tailwind
    (90.0, 0.0, 180.0),     # an east wind on an eastbound segment: headwind
    (90.0, 180.0, 0.0),     # ... on a westbound one: tailwind
    (0.0, 0.0, -90.0),      # a north wind on an eastbound segment: crosswind from the left
    (180.0, 0.0, 90.0),     # a south wind on an eastbound segment: crosswind from the right
])
def test_oracle_relative_wind_named_cases(from_deg: float, heading_deg: float,
                                          alpha: float) -> None:
    got = relative_deg(from_deg, math.radians(heading_deg))
    assert got == pytest.approx(alpha, abs=1e-9)
    assert float(relative_wind_deg(from_deg, math.radians(heading_deg))) == pytest.approx(
        alpha, abs=1e-9)


def test_oracle_wind_vector_and_series() -> None:
    we, wn = velocity(5.0, 0.0)  # from the north: the air moves south
    assert (we, wn) == (pytest.approx(0.0, abs=1e-12), pytest.approx(-5.0))
    we, wn = velocity(5.0, 270.0)  # from the west: the air moves east
    assert (we, wn) == (pytest.approx(5.0), pytest.approx(0.0, abs=1e-12))
    assert wrap_deg(-180.0) == 180.0
    assert wrap_deg(540.0) == 180.0
    assert wrap_deg(-190.0) == pytest.approx(170.0)
    series = Wind.series([0.0, 100.0], [1.0, 2.0], [10.0, 20.0])
    assert series.at(0.0) == (1.0, 10.0)
    assert series.at(99.999) == (1.0, 10.0)
    assert series.at(100.0) == (2.0, 20.0)  # a row holds from its own time on
    with pytest.raises(ValueError, match="before the first row"):
        series.at(-1.0)


def test_oracle_charging_curves() -> None:
    lin = Charging.linear(2400.0)
    assert lin.time_s(0.25, 1.0) == pytest.approx(1800.0)
    assert lin.time_s(0.6, 0.5) == 0.0
    assert lin.time_s(0.5, 1.2) == pytest.approx(1200.0)  # capped at full
    expo = Charging.exponential(900.0, 0.9)
    assert expo.time_s(0.5, 0.9) == pytest.approx(-900.0 * math.log(0.1 / 0.5))
    assert expo.time_s(0.5, 0.95) == expo.time_s(0.5, 0.9)  # capped at full_soc
    assert expo.time_s(0.5, 0.7) < expo.time_s(0.5, 0.9)  # partial charging
    for curve in (lin, expo):
        for a, b in itertools.combinations((0.0, 0.2, 0.5, 0.8, 0.89), 2):
            assert curve.time_s(a, b) >= curve.seconds_per_soc_bound() * (b - a) - 1e-9


def test_oracle_pad_rule() -> None:
    pads = Pads([2])
    pads.reserve(0, 0, 0.0, 100.0)
    pads.reserve(0, 0, 150.0, 400.0)
    pads.reserve(0, 1, 0.0, 120.0)
    assert pads.earliest_start(0, 10.0, 50.0) == (100.0, 0)  # the exact-fit gap [100, 150)
    assert pads.earliest_start(0, 10.0, 50.001) == (120.0, 1)  # too long for it: pad 1
    assert pads.earliest_start(0, 130.0, 10.0) == (130.0, 0)  # fits before 150 on pad 0
    assert pads.earliest_start(0, 130.0, 25.0) == (130.0, 1)  # does not: pad 1
    assert pads.earliest_start(0, 500.0, 10.0) == (500.0, 0)  # ties: lowest pad
    assert Pads([0]).earliest_start(0, 0.0, 1.0) == (math.inf, -1)
