"""Experiment options, presets, the regime columns and sections of the main job."""

from __future__ import annotations

import csv
import io

import numpy as np
import pytest
from click.testing import CliRunner

from skyroute.cli.main import main
from skyroute.io.geojson import load_network
from skyroute.simulation.experiment import (
    SENSITIVITY_SCALES,
    ExperimentConfig,
    paper_distance_scale,
    preset_config,
    run_experiment,
)


def _rows(out):
    return list(csv.DictReader(io.StringIO((out / "results.csv").read_text())))


def test_every_option_reaches_the_run_and_the_report(tmp_path) -> None:
    out = tmp_path / "res"
    r = CliRunner().invoke(main, [
        "experiment", "--requests", "12", "--seed", "1", "--planners", "dijkstra,optimal",
        "--distance-scale", "12", "--drone", "m100", "--speed-mps", "8",
        "--full-charge-min", "30", "--reserve-pct", "5", "--pads-per-station", "2",
        "--sensitivity-scales", "none", "--out", str(out)])
    assert r.exit_code == 0, r.output
    report = (out / "report.md").read_text()
    assert "distance scale 12 " in report
    assert "- pads: 2 per station (override)" in report
    assert "drone: m100" in report
    assert "reserve 5 % (set)" in report
    assert "ground speed 8 m/s" in report
    assert "full charge in 30 min" in report
    assert "## Scale sensitivity" not in report
    rows = [x for x in _rows(out) if x["status"] == "delivered"]
    assert rows
    for x in rows:
        assert float(x["payload_kg"]) <= 0.5  # the m100's payloads
        # ground speed 8 m/s: flight time is flown length / 8
        assert float(x["flight_s"]) == pytest.approx(float(x["flown_m"]) / 8.0, rel=1e-5)
        # a stop charges at 1/30 min of the battery per second at most
        assert float(x["charge_s"]) <= float(x["stops"]) * 1800.0 + 1e-6


def test_the_options_change_the_simulation() -> None:
    base = ExperimentConfig(requests=30, seed=2, planners=("dijkstra",))
    net = base.flown_network()
    assert net.distance_scale == 10.0
    two = ExperimentConfig(requests=30, seed=2, planners=("dijkstra",), pads_per_station=2)
    pads = two.flown_network().pads
    assert set(pads.tolist()) == {2}
    assert base.drone_spec().reserve_fraction == 0.0
    assert ExperimentConfig(reserve_pct=None).drone_spec().reserve_fraction == 0.2
    assert ExperimentConfig(reserve_pct=12.5).drone_spec().reserve_fraction == 0.125
    slow = ExperimentConfig(full_charge_s=4800.0).drone_spec()
    assert slow.charging.charge_time_s(0.5, 1.0) == pytest.approx(2400.0)
    a = run_experiment(base).plans["dijkstra"]
    b = run_experiment(ExperimentConfig(requests=30, seed=2, planners=("dijkstra",),
                                        distance_scale=30.0)).plans["dijkstra"]
    same = [(p, q) for p, q in zip(a, b, strict=True)
            if p.delivered and q.delivered and p.route == q.route]
    assert len(same) >= 10
    for p, q in same:  # the same route flown three times as far
        assert q.flown_m == pytest.approx(3 * p.flown_m, rel=1e-9)
        assert q.flight_s == pytest.approx(3 * p.flight_s, rel=1e-9)


def test_presets() -> None:
    paper = preset_config("paper")
    assert paper.distance_scale == 10.0
    assert paper.reserve_pct == 0.0
    assert paper.requests == 2000
    assert paper.sensitivity_scales == SENSITIVITY_SCALES == (10.0, 15.0, 20.0, 30.0, 50.0)
    x50 = preset_config("paper-x50")
    assert x50.distance_scale == 50.0
    assert x50.reserve_pct == 0.0  # the scale alone: a reserve is its own option
    assert x50.drone_spec().reserve_fraction == 0.0
    assert x50.sensitivity_scales == ()
    with pytest.raises(ValueError, match="preset: got 'x'"):
        preset_config("x")


def test_paper_scale_criterion() -> None:
    net = load_network()
    scale = paper_distance_scale(net)
    assert scale == 10.0
    dx = net.x[:, None] - net.x[None, :]
    dy = net.y[:, None] - net.y[None, :]
    far_km = float(np.sqrt(dx * dx + dy * dy).max()) / 1000.0
    assert 28.0 < far_km * scale <= 30.0 < far_km * (scale + 1)


def test_regime_columns_are_consistent_with_the_legs() -> None:
    result = run_experiment(ExperimentConfig(requests=60, seed=0,
                                             planners=("los", "dijkstra", "optimal")))
    rows = {(r["planner"], r["request"]): r for r in result.rows()}
    through = 0
    for name, plans in result.plans.items():
        for p in plans:
            row = rows[(name, p.request.id)]
            if not p.delivered:
                assert np.isnan(row["flown_through"])
                continue
            # every intermediate route node is either a stop or flown through
            assert row["flown_through"] == len(p.route) - 2 - p.n_stops
            # delivery time is flight + charge + wait
            assert row["flight_s"] + row["charge_s"] + row["wait_s"] == pytest.approx(
                p.delivery_time_s, abs=1e-6)
            through += row["flown_through"]
    assert through > 0  # at the paper preset's scale, nodes are flown through
    assert all(p.flown_through == 0 for p in result.plans["dijkstra"] if p.delivered)


def test_report_sections_and_progress_lines(tmp_path) -> None:
    out = tmp_path / "res"
    r = CliRunner().invoke(main, [
        "experiment", "--requests", "20", "--planners", "los,dijkstra,exhaustive,optimal",
        "--sensitivity-scales", "10,50", "--sensitivity-requests", "8", "--out", str(out)])
    assert r.exit_code == 0, r.output
    for name in ("los", "dijkstra", "exhaustive", "optimal"):
        assert f"planned 20 requests with {name} in " in r.stderr
    assert "scale x50: 8 requests, 4 planners" in r.stderr
    report = (out / "report.md").read_text()
    assert "## Regime" in report
    assert "flown-through nodes" in report
    assert "Segments one full battery flies" in report
    assert "| planner | flight h | charge h | wait h | total h |" in report
    assert "## Scale sensitivity" in report
    assert "| planner | x10 h / % batt. | x50 h / % batt. |" in report
    assert "8 requests each" in report
    for key in ("time.exhaustive_fastest", "time.los_faster", "time.flagships_identical",
                "time.energy_bf_low_counts", "energy.flagships_below_los",
                "energy.energy_bf_below_flagships", "energy.exhaustive_lowest",
                "wind.crosswind_costliest", "beyond.optimal_fastest", "los.near_optimal",
                "wind.pair", "time.flagships_shorter_routes"):
        assert f"`{key}`" in report


@pytest.mark.parametrize(("args", "needle"), [
    (["--reserve-pct", "100"], "--reserve-pct"),
    (["--pads-per-station", "0"], "--pads-per-station"),
    (["--drone", "zeppelin"], "zeppelin"),
    (["--distance-scale", "0"], "--distance-scale"),
    (["--full-charge-min", "-1"], "--full-charge-min"),
    (["--sensitivity-scales", "10,x"], "--sensitivity-scales"),
    (["--sensitivity-requests", "0"], "sensitivity"),
    (["--preset", "paper-x20"], "paper-x20"),
])
def test_bad_option_values(tmp_path, args, needle) -> None:
    r = CliRunner().invoke(main, ["experiment", "--out", str(tmp_path / "x"), *args])
    assert r.exit_code == 2
    assert needle in r.stderr
    assert not (tmp_path / "x").exists()
