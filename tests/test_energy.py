"""Known-value tests of the Liu model with the CMU-fitted parameters (SPEC section 3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skyroute.errors import ValidationError
from skyroute.model.energy import CMU_M100_LIU, LiuModel, load_energy_model
from skyroute.model.pricing import price_segments, wind_triangle

WH = 3600.0
NORTH = math.pi / 2


def test_hover_power_empty_and_loaded() -> None:
    assert float(CMU_M100_LIU.hover_power_w(3.71)) == pytest.approx(456.4, abs=0.05)
    assert float(CMU_M100_LIU.hover_power_w(4.21)) == pytest.approx(551.7, abs=0.05)


@pytest.mark.parametrize(
    ("policy", "from_deg", "wh"),
    [
        ("ground", 0.0, 16.36),
        ("ground", 90.0, 15.46),
        ("ground", 180.0, 15.22),
        ("air", 0.0, 30.65),
        ("air", 90.0, 17.70),
        ("air", 180.0, 10.22),
    ],
)
def test_one_km_northbound_segment(m100, policy, from_deg, wh) -> None:
    drone = m100.with_speed(policy, 10.0)
    p = price_segments(drone, [1000.0], [NORTH], [0.0], 0.5, 5.0, from_deg)
    assert float(p.energy_j[0]) / WH == pytest.approx(wh, abs=0.005)


def test_pricing_is_vectorised_and_matches_scalars(m100) -> None:
    headings = np.linspace(-math.pi, math.pi, 17)
    lengths = np.linspace(100.0, 2000.0, 17)
    vec = price_segments(m100, lengths, headings, np.zeros(17), 0.25, 6.0, 30.0)
    for i in range(17):
        one = price_segments(m100, [lengths[i]], [headings[i]], [0.0], 0.25, 6.0, 30.0)
        assert vec.energy_j[i] == pytest.approx(one.energy_j[0], rel=1e-12)
        assert vec.time_s[i] == pytest.approx(one.time_s[0], rel=1e-12)


def test_ground_policy_time_ignores_wind(m100) -> None:
    p = price_segments(m100, [1500.0, 1500.0], [0.0, NORTH], [0.0, 0.0], 0.0, 8.0, 45.0)
    assert np.allclose(p.time_s, 150.0)


def test_air_policy_infeasible_in_strong_crosswind(m100) -> None:
    drone = m100.with_speed("air", 10.0)
    p = price_segments(drone, [1000.0], [NORTH], [0.0], 0.0, 12.0, 90.0)
    assert not p.feasible[0]
    assert math.isinf(p.energy_j[0])
    assert math.isinf(p.time_s[0])


def test_wind_triangle_closes() -> None:
    # Air velocity = ground velocity - wind; check |Vg u - w| = Va for the air policy.
    alpha = np.radians(np.array([0.0, 30.0, 90.0, 150.0, 180.0]))
    _va, vg, ok = wind_triangle("air", 12.0, 5.0, alpha)
    assert ok.all()
    wx, wy = 5.0 * np.cos(alpha), 5.0 * np.sin(alpha)  # heading along x
    assert np.allclose(np.hypot(vg - wx, -wy), 12.0)


def test_climb_costs_potential_energy_descent_is_free(m100) -> None:
    level = price_segments(m100, [1000.0], [0.0], [0.0], 0.5, 0.0, 0.0).energy_j[0]
    up = price_segments(m100, [1000.0], [0.0], [50.0], 0.5, 0.0, 0.0).energy_j[0]
    down = price_segments(m100, [1000.0], [0.0], [-50.0], 0.5, 0.0, 0.0).energy_j[0]
    assert up - level == pytest.approx(4.21 * 9.81 * 50.0 / m100.climb_efficiency)
    assert down == pytest.approx(level)


def test_model_json_round_trip(tmp_path) -> None:
    f = tmp_path / "m.json"
    import json

    f.write_text(json.dumps(CMU_M100_LIU.to_dict()))
    assert load_energy_model(f) == CMU_M100_LIU


def test_bad_model_file_names_the_field(tmp_path) -> None:
    f = tmp_path / "m.json"
    f.write_text('{"model": "nope"}')
    with pytest.raises(ValidationError, match="'model'"):
        load_energy_model(f)
    with pytest.raises(ValidationError, match="c4"):
        LiuModel(1.0, -1.0, 0.0)


def test_exponential_charging_never_negative() -> None:
    from skyroute.model.charging import ExponentialCharging

    ch = ExponentialCharging(tau_s=1000.0, full_soc=0.98)
    assert ch.charge_time_s(0.99, 1.0) == 0.0
    assert ch.charge_time_s(0.5, 0.9) == pytest.approx(-1000.0 * math.log(0.1 / 0.5))
    assert ch.charge_time_s(0.5, 1.0) == pytest.approx(-1000.0 * math.log(0.02 / 0.5))


# --- the energy-model registry and the pricing details that mutation testing found unpinned ---


def test_liu_coefficients_may_be_zero_but_not_negative() -> None:
    assert LiuModel(0.0, 0.0, 0.0).c_h == 0.0
    with pytest.raises(ValidationError) as err:
        LiuModel(1.0, 0.0, -0.5)
    assert str(err.value) == "liu model c5: got -0.5, expected a finite number >= 0"


def test_liu_names() -> None:
    assert LiuModel.from_dict({"c_h": 1.0, "c4": 0.0, "c5": 0.0}).name == "liu"
    model = LiuModel.from_hover(4.0, 400.0, 0.01, 0.02, name="spec")
    assert model.name == "spec"
    assert model.c_h == pytest.approx(400.0 / (4.0 * 9.81) ** 1.5)


def test_registry_lists_and_loads_every_kind(tmp_path) -> None:
    import json

    from skyroute.model.energy import energy_model_from_dict, energy_model_kinds
    from skyroute.model.uncertainty import ScaledEnergyModel

    assert energy_model_kinds() == ["liu", "liu-fitted", "scaled", "table"]
    scaled = ScaledEnergyModel(CMU_M100_LIU, 1.25)
    assert energy_model_from_dict(scaled.to_dict()) == scaled
    f = tmp_path / "s.json"
    f.write_text(json.dumps(scaled.to_dict()))
    assert load_energy_model(f) == scaled
    with pytest.raises(ValidationError) as err:
        energy_model_from_dict({"model": "liu", "c4": 1.0})
    assert str(err.value) == "energy model 'liu': bad or missing field ('c_h')"
    with pytest.raises(ValidationError) as err:
        energy_model_from_dict({"model": 3})
    assert str(err.value) == (
        "energy model: field 'model' is 3, expected one of ['liu', 'liu-fitted', 'scaled', "
        "'table']")


def test_model_files_name_the_path(tmp_path) -> None:
    f = tmp_path / "list.json"
    f.write_text("[1, 2]")
    with pytest.raises(ValidationError) as err:
        load_energy_model(f)
    assert str(err.value) == f"energy model file {f}: expected a JSON object"
    broken = tmp_path / "broken.json"
    broken.write_text("{")
    with pytest.raises(ValidationError, match=f"energy model file {broken}"):
        load_energy_model(broken)
    missing = tmp_path / "missing.csv"
    with pytest.raises(ValidationError) as err:
        load_energy_model(missing)
    assert str(err.value) == f"energy table {missing}: cannot read (No such file or directory)"
    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValidationError, match=rf"energy table {binary}: not a text file \(.+\)"):
        load_energy_model(binary)


def test_a_csv_suffix_in_capitals_is_a_table(tmp_path) -> None:
    from test_energy_table import BASE, _rows

    from skyroute.flightdata.table import TableEnergyModel

    path = tmp_path / "T.CSV"
    path.write_text(BASE)
    model = load_energy_model(path)
    assert isinstance(model, TableEnergyModel)
    assert model.name == "T"
    bad = tmp_path / "B.CSV"
    bad.write_text(_rows(BASE, {2: "0,-90,0,20,0"}))
    with pytest.raises(ValidationError) as err:
        load_energy_model(bad)
    assert str(err.value).startswith(f"{bad}: row 2 (line 3), column power_w")


class _Recording:
    """A climb-aware model that records what it is asked."""

    name = "recording"

    def __init__(self) -> None:
        self.seen: list[object] = []

    def cruise_power_w(self, conditions):
        self.seen.append(conditions)
        return np.full(np.shape(conditions.airspeed_mps), 100.0)

    def hover_power_w(self, total_mass_kg):
        return np.asarray(50.0)

    def climb_energy_j(self, total_mass_kg, climb_m, climb_efficiency):
        self.seen.append((total_mass_kg, np.asarray(climb_m).tolist(), climb_efficiency))
        return np.asarray(climb_m) * 1000.0

    def to_dict(self):
        return {"model": "recording"}


def test_pricing_passes_the_cruise_conditions_and_asks_a_climb_model(m100) -> None:
    import dataclasses

    model = _Recording()
    drone = dataclasses.replace(m100, energy_model=model).with_speed("air", 10.0)
    # wind 6 m/s from the north; headings east (crosswind) and north (headwind); then a
    # 12 m/s wind from the south: a crosswind the airspeed cannot hold, and a tailwind
    p = price_segments(drone, [1000.0, 2000.0], [0.0, math.pi / 2], [5.0, -3.0], 0.5, 6.0, 0.0)
    cond = model.seen[0]
    np.testing.assert_allclose(cond.airspeed_mps, [10.0, 10.0])
    np.testing.assert_allclose(cond.ground_speed_mps, [8.0, 4.0])
    np.testing.assert_allclose(cond.wind_speed_mps, [6.0, 6.0])
    np.testing.assert_allclose(np.degrees(cond.relative_wind_rad), [-90.0, 180.0])
    np.testing.assert_allclose(cond.total_mass_kg, [m100.empty_mass_kg + 0.5] * 2)
    np.testing.assert_allclose(cond.payload_kg, [0.5, 0.5])
    assert model.seen[1] == (m100.empty_mass_kg + 0.5, [5.0, 0.0], m100.climb_efficiency)
    np.testing.assert_allclose(p.energy_j, [100.0 * 1000.0 / 8.0 + 5000.0, 100.0 * 2000.0 / 4.0])
    np.testing.assert_allclose(p.airspeed_mps, [10.0, 10.0])
    np.testing.assert_allclose(p.ground_speed_mps, [8.0, 4.0])
    model.seen.clear()
    q = price_segments(drone, [1000.0, 1000.0], [0.0, math.pi / 2], [0.0, 0.0], 0.0, 12.0, 180.0)
    assert q.feasible.tolist() == [False, True]  # only the feasible one is priced
    np.testing.assert_allclose(model.seen[0].ground_speed_mps, [22.0])  # a 12 m/s tailwind
    np.testing.assert_allclose(model.seen[0].wind_speed_mps, [12.0])


def test_wind_triangle_limits() -> None:
    from skyroute.model.pricing import wind_triangle

    right = np.radians([90.0])
    # airspeed policy: a crosswind equal to the airspeed cannot be held; slightly less can
    _, vg, ok = wind_triangle("air", 8.0, 8.0, right)
    assert not ok[0]
    w = math.sqrt(63.5)
    _, vg, ok = wind_triangle("air", 8.0, w, right)
    assert ok[0]
    assert vg[0] == pytest.approx(math.sqrt(0.5))
    # a headwind equal to the airspeed gives no ground speed; 0.5 m/s less gives 0.5 m/s
    head = np.radians([180.0])
    assert not wind_triangle("air", 8.0, 8.0, head)[2][0]
    _, vg, ok = wind_triangle("air", 8.0, 7.5, head)
    assert ok[0]
    assert vg[0] == pytest.approx(0.5)
    # ground policy: a tailwind equal to the ground speed needs no airspeed
    va, _, ok = wind_triangle("ground", 10.0, 10.0, np.radians([0.0]))
    assert ok[0]
    assert va[0] == pytest.approx(0.0, abs=1e-6)
    with pytest.raises(ValidationError) as err:
        wind_triangle("sideways", 8.0, 0.0, head)  # type: ignore[arg-type]
    assert str(err.value) == "speed_policy: got 'sideways', expected 'ground' or 'air'"
