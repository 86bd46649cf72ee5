"""Every option of ``skyroute plan`` and ``skyroute experiment`` reaches the code it names.

For each option the command's JSON equals the library's answer with that setting, and differs
from the answer without it (so an option the command dropped on the floor fails the test).
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from skyroute.cli.main import main
from skyroute.io.geojson import load_network
from skyroute.model.drones import get_drone
from skyroute.model.evaluate import Context
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, WindSeries
from skyroute.planners import get_planner

# A request of the embedded network, at the paper's scale, on which every option below
# changes the plan (checked by each test's "differs" assertion).
BASE = ["--distance-scale", "50", "--source", "S05", "--destination", "S16",
        "--payload-kg", "1.0", "--json"]


def _cli(*args: str) -> list[dict]:
    result = CliRunner().invoke(main, ["plan", *args])
    assert result.exit_code == 0, result.output
    return json.loads(result.output)


def _strip(d: dict) -> dict:
    # the CLI also records the plan's context (tests/test_bluesky.py checks it)
    return {k: v for k, v in d.items() if k not in ("compute_ms", "context")}


def _lib(planner: str, *, scale: float = 50.0, drone: str = "m200v2", payload: float = 1.0,
         release: float = 0.0, wind=None, network=None, **options) -> dict:
    net = load_network(network).scaled(scale)
    spec = get_drone(drone)
    req = Request("cli", "S05", "S16", release, payload)
    ctx = Context(net, spec, wind or ConstantWind(0.0, 0.0))
    return _strip(get_planner(planner, **options).plan(ctx, req).to_dict())


def _one(planner: str, *args: str) -> dict:
    out = _cli(*BASE, "--planner", planner, *args)
    assert len(out) == 1
    return _strip(out[0])


def test_charging_option_reaches_the_optimal_planner() -> None:
    partial = _one("optimal", "--charging", "partial")
    assert partial == _lib("optimal", charging="partial")
    assert partial != _one("optimal")
    assert _one("optimal") == _lib("optimal", charging="full")


def test_k_option_reaches_the_exhaustive_planner() -> None:
    one = _one("exhaustive", "--k", "1")
    assert one == _lib("exhaustive", k=1)
    assert one != _one("exhaustive")
    assert _one("exhaustive") == _lib("exhaustive", k=100)


@pytest.mark.parametrize(("args", "lib"), [
    (["--payload-kg", "0.0"], {"payload": 0.0}),
    (["--release-s", "3600"], {"release": 3600.0}),
    (["--distance-scale", "40"], {"scale": 40.0}),
    (["--drone", "m100", "--payload-kg", "0.5"], {"drone": "m100", "payload": 0.5}),
    (["--wind-speed", "6", "--wind-from", "45"], {"wind": ConstantWind(6.0, 45.0)}),
    (["--wind-speed", "6", "--wind-from", "225"], {"wind": ConstantWind(6.0, 225.0)}),
])
def test_plan_options_reach_the_request_drone_and_wind(args, lib) -> None:
    mine = _one("dijkstra", *args)
    assert mine == _lib("dijkstra", **lib)
    default = _one("dijkstra")
    changed = {k: mine[k] for k in ("delivery_time_s", "energy_j", "legs")}
    assert changed != {k: default[k] for k in changed}


def test_wind_file_option_reaches_the_planners(tmp_path: Path) -> None:
    path = tmp_path / "wind.csv"
    path.write_text("time_s,speed_mps,from_deg\n0,2,90\n1200,9,270\n")
    mine = _one("los", "--wind-file", str(path))
    series = WindSeries((0.0, 1200.0), (2.0, 9.0), (90.0, 270.0))
    assert mine == _lib("los", wind=series)
    assert mine["energy_j"] != _one("los")["energy_j"]


def test_network_option_reaches_the_planners(tmp_path: Path) -> None:
    from skyroute.io.geojson import save_network

    net = load_network()
    pads = net.pads.copy()
    pads[net.index("S14")] = 0  # the default plan stops there
    import dataclasses

    path = tmp_path / "net.geojson"
    save_network(dataclasses.replace(net, pads=pads), path)
    mine = _cli(*BASE, "--planner", "dijkstra", "--network", str(path))
    assert _strip(mine[0]) == _lib("dijkstra", network=str(path))
    assert _strip(mine[0]) != _one("dijkstra")


def test_planner_option_selects_the_planner() -> None:
    assert [p["planner"] for p in _cli(*BASE, "--planner", "los")] == ["los"]
    from skyroute.planners import planner_names

    assert [p["planner"] for p in _cli(*BASE)] == planner_names()


def test_experiment_options_reach_the_configuration(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = CliRunner().invoke(main, [
        "experiment", "--requests", "6", "--seed", "7", "--planners", "los,dijkstra",
        "--wind-speed", "3.5", "--wind-from", "100", "--background", "0.35",
        "--requests-per-day", "40", "--out", str(out)])
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader(io.StringIO((out / "results.csv").read_text())))
    assert {r["planner"] for r in rows} == {"los", "dijkstra"}
    assert len(rows) == 12
    assert {(r["wind_speed_mps"], r["wind_from_deg"]) for r in rows} == {("3.5", "100")}
    # 40 a day over 10 working hours: 6 requests span hours, not minutes
    release = sorted(float(r["release_s"]) for r in rows)
    assert release[-1] - release[0] > 1800.0
    report = (out / "report.md").read_text()
    assert "- requests: 6 (seed 7)" in report
    assert "40 per day" in report
    assert "background pad utilisation: 35 %" in report
    sweep = tmp_path / "sweep"
    result = CliRunner().invoke(main, [
        "experiment", "--requests", "6", "--seed", "7", "--planners", "los", "--wind-sweep",
        "--wind-speed", "3.5", "--out", str(sweep)])
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader(io.StringIO((sweep / "results.csv").read_text())))
    assert len({r["wind_from_deg"] for r in rows}) > 1
