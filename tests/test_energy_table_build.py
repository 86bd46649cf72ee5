"""Building energy tables: sampling a model (the Liu round trip) and binning flight logs
(the packaged CMU flights), through the library and the ``energy table`` command."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from skyroute.cli.main import main
from skyroute.errors import ValidationError
from skyroute.flightdata.log import CRUISE, FlightLog
from skyroute.flightdata.readers import read_flight_logs
from skyroute.flightdata.table import TableEnergyModel
from skyroute.flightdata.table_build import sample_model, table_from_logs
from skyroute.model.drones import get_drone, load_drone
from skyroute.model.energy import load_energy_model
from skyroute.model.pricing import price_segments

ROOT = Path(__file__).resolve().parents[1]
PACKAGED = ROOT / "data" / "flights" / "cmu_m100"


def _random_segments(seed: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(50, 3000, n), rng.uniform(-math.pi, math.pi, n), rng.uniform(-20, 20, n)


@pytest.fixture(scope="module")
def liu_table_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("table") / "m100-liu.csv"
    result = CliRunner().invoke(
        main, ["energy", "table", "--model", "default", "--drone", "m100", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_table_sampled_from_liu_reproduces_liu(liu_table_path: Path, seed: int) -> None:
    liu = get_drone("m100")
    table = load_drone("m100", str(liu_table_path))
    assert isinstance(table.energy_model, TableEnergyModel)
    rng = np.random.default_rng(100 + seed)
    length, heading, climb = _random_segments(seed, 400)
    worst = 0.0
    for _ in range(20):
        payload = float(rng.uniform(0.0, liu.max_payload_kg))
        wind = float(rng.uniform(0.0, 15.0))
        wind_from = float(rng.uniform(0.0, 360.0))
        a = price_segments(liu, length, heading, climb, payload, wind, wind_from)
        b = price_segments(table, length, heading, climb, payload, wind, wind_from)
        assert np.array_equal(a.feasible, b.feasible)
        assert np.allclose(a.time_s, b.time_s)
        worst = max(worst, float(np.max(np.abs(b.energy_j / a.energy_j - 1.0))))
    assert worst < 0.005


def test_sampled_table_off_the_commanded_speed_and_in_air_policy(liu_table_path: Path) -> None:
    # commanded airspeed 8 m/s: ground speeds vary with the wind and fall between grid values
    liu = get_drone("m100").with_speed("air", 8.0)
    table = load_drone("m100", str(liu_table_path)).with_speed("air", 8.0)
    length, heading, climb = _random_segments(7, 500)
    for wind, payload in ((3.0, 0.1), (6.5, 0.45), (11.0, 0.3)):
        a = price_segments(liu, length, heading, climb, payload, wind, 200.0)
        b = price_segments(table, length, heading, climb, payload, wind, 200.0)
        ok = a.feasible
        assert np.array_equal(ok, b.feasible)
        assert np.max(np.abs(b.energy_j[ok] / a.energy_j[ok] - 1.0)) < 0.005


def test_sampled_grid_points_equal_the_model_exactly() -> None:
    drone = get_drone("m200v2")
    table = sample_model(drone.energy_model, drone.empty_mass_kg, [0.0, 1.0], [-90, 0, 90, 180],
                         [0.0, 6.0], [15.0])
    # at a grid point: Liu at the airspeed of the wind triangle, by hand
    va = math.sqrt(15.0**2 + 6.0**2)  # crosswind: Va^2 = Vg^2 + w^2
    from skyroute.model.energy import CruiseConditions

    conditions = CruiseConditions(*(np.array([x]) for x in (va, 15.0, 6.0, math.pi / 2, 5.69, 1.0)))
    expected = float(drone.energy_model.cruise_power_w(conditions)[0])
    assert float(table.power_at(1.0, 90.0, 6.0, 15.0)) == pytest.approx(expected, rel=1e-12)
    assert table.hover_w is not None
    assert table.hover_w[1] == pytest.approx(float(drone.energy_model.hover_power_w(5.69)))


def test_table_command_errors_are_one_line(tmp_path: Path) -> None:
    runner = CliRunner()
    out = tmp_path / "t.csv"
    for args, message in (
        (["--model", "default", "--winds", "1:0:1"], "--winds: got '1:0:1'"),
        (["--model", "default", "--winds", "0:100:0.1", "--speeds", "0:100:0.1"],
         "energy table grid: 6 x 36 x 1001 x 1001 = 216432216 points, expected at most"),
        (["--model", "default", "--payloads", "-1,0"], "payloads: got -1, expected values >= 0"),
        (["--model", "nope.json"], "--model nope.json: cannot read"),
        ([], "give exactly one of --model and --from-logs"),
        (["--model", "default", "--from-logs", str(PACKAGED)], "exactly one of"),
    ):
        result = runner.invoke(main, ["energy", "table", "--out", str(out), *args])
        assert result.exit_code == 2, result.output
        assert message in result.output
        assert not out.exists()


@pytest.mark.parametrize(
    ("drone", "payloads", "top"), [("m100", "0,0.25,0.6", "0.6"), ("m200v2", "0:3:0.5", "3")]
)
def test_table_payloads_above_the_drone_maximum_are_refused(
    tmp_path: Path, drone: str, payloads: str, top: str
) -> None:
    maximum = get_drone(drone).max_payload_kg  # the catalogue's value, not the check's
    out = tmp_path / "t.csv"
    grid = ["--relative-winds", "0,180", "--winds", "0,4", "--speeds", "10"]
    result = CliRunner().invoke(main, ["energy", "table", "--model", "default", "--drone", drone,
                                       "--payloads", payloads, *grid, "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert f"--payloads: got {top} kg, above the maximum payload of --drone {drone} " \
        f"({maximum:g} kg)" in result.output
    assert "Traceback" not in result.output
    assert not out.exists()
    # the maximum itself is a payload the drone carries
    result = CliRunner().invoke(main, ["energy", "table", "--model", "default", "--drone", drone,
                                       "--payloads", f"0,{maximum:g}", *grid, "--out", str(out)])
    assert result.exit_code == 0, result.output


def test_table_fill_refuses_logged_payloads_above_the_drone_maximum(tmp_path: Path) -> None:
    # the CMU M100 flights carry up to 0.5 kg; the testbed drone carries less
    maximum = get_drone("testbed").max_payload_kg
    assert maximum < 0.5
    out = tmp_path / "t.csv"
    result = CliRunner().invoke(main, [
        "energy", "table", "--from-logs", str(PACKAGED), "--out", str(out), "--relative-winds",
        "-90,0,90,180", "--winds", "2,4,6", "--speeds", "4,6,10", "--fill-from", "default",
        "--drone", "testbed"])
    assert result.exit_code == 2, result.output
    assert "--payloads: the logs carry 0.5 kg, above the maximum payload of --drone testbed" \
        in result.output
    assert not out.exists()


# ---------------------------------------------------------------------------------------------
# From logs: the packaged CMU flights


@pytest.fixture(scope="module")
def flights() -> list[FlightLog]:
    return read_flight_logs(PACKAGED)


GRID = ([0.0, 0.5], [-90.0, 0.0, 90.0, 180.0], [2.0, 4.0, 6.0], [4.0, 6.0, 10.0])


def _by_hand(flights: list[FlightLog]) -> tuple[dict, dict]:
    """Samples and time-weighted mean power per cell, with plain loops."""
    counts: dict[tuple, int] = {}
    sums: dict[tuple, list[float]] = {}
    for log in flights:
        t = log.time_s
        for k in range(log.n_samples):
            if log.phase[k] != CRUISE or log.ground_speed_mps[k] <= 1.0:
                continue
            if abs(log.ground_up_mps[k]) >= 0.5:
                continue
            cell = []
            for value, axis in (
                (log.payload_kg, GRID[0]),
                (float(log.wind_speed_mps[k]), GRID[2]),
                (float(log.ground_speed_mps[k]), GRID[3]),
            ):
                step_lo = axis[1] - axis[0]
                step_hi = axis[-1] - axis[-2]
                if not axis[0] - step_lo / 2 <= value < axis[-1] + step_hi / 2:
                    cell.append(None)
                    continue
                cell.append(min(axis, key=lambda g, v=value: (abs(g - v), -g)))
            if None in cell:
                continue
            alpha = float(log.relative_wind_deg[k])
            angle = min(GRID[1], key=lambda g: abs((alpha - g + 180.0) % 360.0 - 180.0))
            key = (cell[0], angle, cell[1], cell[2])
            before = (t[k] - t[k - 1]) if k > 0 else 0.0
            after = (t[k + 1] - t[k]) if k + 1 < t.size else 0.0
            w = (before + after) / 2.0
            counts[key] = counts.get(key, 0) + 1
            acc = sums.setdefault(key, [0.0, 0.0])
            acc[0] += w * float(log.power_w[k])
            acc[1] += w
    return counts, {k: v[0] / v[1] for k, v in sums.items() if v[1] > 0}


def test_logs_to_table_on_the_cmu_flights(flights: list[FlightLog]) -> None:
    coverage = table_from_logs(flights, *GRID, min_samples=10)
    counts, power = _by_hand(flights)
    assert coverage.samples.sum() == sum(counts.values()) > 1000
    for idx in np.ndindex(coverage.samples.shape):
        key = tuple(coverage.axes[d][i] for d, i in enumerate(idx))
        assert coverage.samples[idx] == counts.get(key, 0)
        if key in power:
            assert coverage.power_w[idx] == pytest.approx(power[key], rel=1e-9)
    full = {c for c, n in counts.items() if n >= 10}
    listed = set(coverage.empty_cells())
    assert listed.isdisjoint(full)
    assert len(listed) == coverage.samples.size - len(full)
    assert 0 < len(listed) < coverage.samples.size
    # a table with empty cells is refused, naming how many
    with pytest.raises(ValidationError, match=rf"{len(listed)} of 72 cells have fewer than 10"):
        coverage.table("cmu")
    # measured M100 cruise power: a few hundred watts (hover about 456-552 W)
    covered = coverage.power_w[coverage.covered]
    assert covered.min() > 350
    assert covered.max() < 650


def test_table_command_from_logs_reports_empty_cells_and_fills(
    tmp_path: Path, flights: list[FlightLog]
) -> None:
    runner = CliRunner()
    grid = ["--payloads", "0,0.5", "--relative-winds", "-90,0,90,180", "--winds", "2,4,6",
            "--speeds", "4,6,10"]
    out = tmp_path / "cmu.csv"
    result = runner.invoke(main, ["energy", "table", "--from-logs", str(PACKAGED), "--out",
                                  str(out), *grid])
    assert result.exit_code == 0, result.output
    coverage = table_from_logs(flights, *GRID)
    n_empty = int((~coverage.covered).sum())
    assert f"{72 - n_empty} of 72 cells covered" in result.output
    assert f"{n_empty} empty cells" in result.output
    assert "cannot price segments until" in result.output
    # the partial table is written, and refused on load with the row of the first empty cell
    first = coverage.empty_cells()[0]
    rows = out.read_text().splitlines()
    with pytest.raises(ValidationError, match=r"column power_w: empty"):
        load_energy_model(out)
    assert any(r.startswith(",".join(f"{v:g}" for v in first) + ",,") for r in rows)
    # filled from the fitted model it loads and prices
    filled = tmp_path / "filled.csv"
    result = runner.invoke(main, ["energy", "table", "--from-logs", str(PACKAGED), "--out",
                                  str(filled), *grid, "--fill-from", "fitted", "--drone", "m100"])
    assert result.exit_code == 0, result.output
    model = load_energy_model(filled)
    assert isinstance(model, TableEnergyModel)
    assert model.samples is not None
    assert np.array_equal(model.samples, np.where(coverage.covered, coverage.samples, 0))
    idx = np.argwhere(coverage.covered)[0]
    assert model.power_w[tuple(idx)] == pytest.approx(coverage.power_w[tuple(idx)])


def test_every_planner_answers_with_a_table(liu_table_path: Path) -> None:
    # the compiled optimal engine inlines only the Liu model; with a table it must price the
    # network through the model and agree with the reference engine
    from skyroute.io.geojson import load_network
    from skyroute.model.evaluate import Context
    from skyroute.model.request import Request
    from skyroute.model.wind import ConstantWind
    from skyroute.planners import get_planner, planner_names

    net = load_network(None).scaled(4.0)
    drone = load_drone("m100", str(liu_table_path))
    ctx = Context(net, drone, ConstantWind(6.0, 120.0))
    req = Request("r", "S01", "S36", 0.0, 0.25)
    plans = {name: get_planner(name).plan(ctx, req) for name in planner_names()}
    # Algorithm 1 as printed may cycle here (its guard stops it); every other planner delivers
    literal = plans.pop("los_literal")
    assert literal.delivered or literal.reason.startswith("cycle:"), literal.reason
    assert all(p.delivered for p in plans.values()), {n: p.reason for n, p in plans.items()}
    best = plans["optimal"].delivery_time_s
    assert all(best <= p.delivery_time_s + 1e-6 for p in plans.values())
    for engine in ("numba", "python"):
        other = get_planner("optimal", engine=engine).plan(ctx, req)
        assert other.delivery_time_s == pytest.approx(best, abs=1e-6)
