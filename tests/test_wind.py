from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from conftest import line_network

from skyroute.errors import ValidationError
from skyroute.model.evaluate import Context, evaluate
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, WindSeries, relative_wind_deg, wind_vector

NORTH = math.pi / 2
SOUTH = -math.pi / 2
EAST = 0.0


def test_north_wind_on_southbound_segment_is_tailwind() -> None:
    assert relative_wind_deg(0.0, SOUTH) == pytest.approx(0.0)


def test_north_wind_on_northbound_segment_is_headwind() -> None:
    assert abs(float(relative_wind_deg(0.0, NORTH))) == pytest.approx(180.0)


def test_east_wind_on_northbound_segment_is_crosswind() -> None:
    assert abs(float(relative_wind_deg(90.0, NORTH))) == pytest.approx(90.0)


def test_270_deg_means_the_air_moves_east() -> None:
    east, north = wind_vector(4.0, 270.0)
    assert float(east) == pytest.approx(4.0)
    assert float(north) == pytest.approx(0.0, abs=1e-12)
    assert relative_wind_deg(270.0, EAST) == pytest.approx(0.0)


def test_relative_wind_is_wrapped_to_half_open_interval() -> None:
    angles = relative_wind_deg(np.arange(0, 360, 15.0), np.linspace(-3, 3, 24))
    assert np.all(angles > -180.0)
    assert np.all(angles <= 180.0)
    # headwind is reported as +180, never -180
    assert float(relative_wind_deg(180.0, SOUTH)) == pytest.approx(180.0)


def test_constant_wind_rejects_negative_speed() -> None:
    with pytest.raises(ValidationError, match="speed_mps"):
        ConstantWind(-1.0, 0.0)


def test_wind_series_piecewise_constant(tmp_path) -> None:
    f = tmp_path / "wind.csv"
    f.write_text("time_s,speed_mps,from_deg\n0,2,90\n3600,5,180\n7200,0,0\n")
    w = WindSeries.from_csv(f)
    assert w.at(-10) == (2.0, 90.0)
    assert w.at(0) == (2.0, 90.0)
    assert w.at(3599.9) == (2.0, 90.0)
    assert w.at(3600) == (5.0, 180.0)
    assert w.at(1e9) == (0.0, 0.0)
    assert w.state_at(4000) == 1


def test_wind_series_iso_times_are_seconds_since_midnight(tmp_path) -> None:
    f = tmp_path / "wind.csv"
    f.write_text(
        "time,speed_mps,from_deg\n2026-03-01T08:00:00+11:00,3,45\n2026-03-01T09:30:00+11:00,6,200\n"
    )
    w = WindSeries.from_csv(f)
    assert w.times_s == (8 * 3600.0, 9.5 * 3600.0)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("time_s,speed_mps\n0,1\n", "from_deg"),
        ("time_s,speed_mps,from_deg\n0,abc,10\n", "line 2 column speed_mps"),
        ("time_s,speed_mps,from_deg\n0,1,10\n0,2,10\n", "row 2 time_s"),
        ("time_s,speed_mps,from_deg\n0,-1,10\n", "speed_mps"),
    ],
)
def test_wind_series_errors_name_the_problem(tmp_path, text: str, needle: str) -> None:
    f = tmp_path / "wind.csv"
    f.write_text(text)
    with pytest.raises(ValidationError, match=needle):
        WindSeries.from_csv(f)


@dataclass(frozen=True)
class _AsymmetricModel:
    """Cruise power ``300 + 100 cos(alpha) + 40 sin(alpha)`` [W] of the relative wind alpha.

    Made-up numbers that tell every relative wind apart: a tailwind (0) costs 400 W, a
    headwind (180) 200 W, a crosswind at +90 deg 340 W and at -90 deg 260 W. The Liu model
    depends on the wind only through the airspeed, which is the same for alpha and -alpha, so
    it cannot see a sign error in alpha; this model can.
    """

    name: str = "asymmetric"

    def cruise_power_w(self, conditions):
        a = np.asarray(conditions.relative_wind_rad, dtype=np.float64)
        return 300.0 + 100.0 * np.cos(a) + 40.0 * np.sin(a)

    def hover_power_w(self, total_mass_kg):
        return np.full(np.shape(total_mass_kg), 300.0)

    def to_dict(self):
        return {"model": "asymmetric"}


@pytest.mark.parametrize(
    ("source", "destination", "from_deg", "alpha_deg", "power_w"),
    [
        ("L1", "L0", 0.0, 0.0, 400.0),  # a north wind on a southbound leg: tailwind
        ("L0", "L1", 0.0, 180.0, 200.0),  # ... on a northbound leg: headwind
        ("L0", "L1", 90.0, 90.0, 340.0),  # from the east, northbound: theta 180 - beta 90
        ("L0", "L1", 270.0, -90.0, 260.0),  # from the west, northbound: theta 0 - beta 90
        ("L1", "L0", 90.0, -90.0, 260.0),  # from the east, southbound: 180 - (-90) = 270
        # from the north-west, southbound: theta -45 - beta (-90) = 45
        ("L1", "L0", 315.0, 45.0, 300.0 + 140.0 * math.sqrt(0.5)),
    ],
)
def test_relative_wind_sign_reaches_the_energy_model(
    m100, source, destination, from_deg, alpha_deg, power_w
) -> None:
    # SPEC section 1: alpha = theta - beta, theta = 270 - from (the air moves toward theta),
    # beta the segment's heading from its geometry (L1 is 2 km due north of L0). At a
    # commanded ground speed of 10 m/s the 2 km leg takes 200 s whatever the wind, so the leg's
    # energy is power x 200 s plus take-off and landing.
    drone = m100.with_energy_model(_AsymmetricModel())
    ctx = Context(line_network(2000.0, n=2), drone, ConstantWind(5.0, from_deg))
    route = [0, 1] if source == "L0" else [1, 0]
    plan = evaluate(ctx, Request("r", source, destination, 0.0, 0.0), route)
    (flight,) = plan.flights
    assert flight.relative_wind_deg == pytest.approx(alpha_deg, abs=1e-6)
    assert flight.energy_j == pytest.approx(
        power_w * 200.0 + drone.takeoff_j + drone.landing_j, rel=1e-9)
