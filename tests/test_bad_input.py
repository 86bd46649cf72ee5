"""Every command under bad input: one line naming the option or file, exit 2, no traceback;
no silent wrong answer; no hang without a word; unexpected errors caught by the guard."""

from __future__ import annotations

import copy
import json
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from skyroute.cli import main
from skyroute.cli._errors import MESSAGE_LIMIT, clean, run
from skyroute.errors import ValidationError
from skyroute.io.geojson import load_network
from skyroute.model.bounds import MAX_PADS_PER_STATION, MAX_TIME_S, MIN_STATION_SPACING_M

DATA = Path(__file__).resolve().parents[1] / "src" / "skyroute" / "data" / "sydney-cbd.geojson"
FLIGHTS = Path(__file__).resolve().parents[1] / "data" / "flights" / "cmu_m100"
PLAN = ["plan", "--source", "S01", "--destination", "S20", "--payload-kg", "0.5"]


def program(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        run(main, list(args))
    out, err = capsys.readouterr()
    code = exc.value.code
    return (code if isinstance(code, int) else 1), out, err


def refused(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    """Run; expect exit 2 and exactly one short ``error:`` line; return it."""
    code, _, err = program(capsys, *args)
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    assert len(lines[0]) <= MESSAGE_LIMIT + len("error: ") + len(" (see --help)")
    assert "Traceback" not in err
    assert "np.float64" not in err
    return lines[0]


def sydney_doc() -> dict:  # type: ignore[type-arg]
    return json.loads(DATA.read_text())


def write(tmp_path: Path, doc: object, name: str = "net.geojson") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


# ----------------------------------------------------------------- network files
def test_deeply_nested_network_file(tmp_path, capsys) -> None:
    path = tmp_path / "deep.geojson"
    path.write_text("[" * 100_000 + "]" * 100_000)
    assert "nested too deeply" in refused(capsys, "network", "info", "--network", str(path))


def test_binary_network_file(tmp_path, capsys) -> None:
    path = tmp_path / "bin.geojson"
    path.write_bytes(bytes(range(256)) * 8)
    line = refused(capsys, "network", "info", "--network", str(path))
    assert str(path) in line
    assert "UTF-8" in line


def test_compressed_network_file_says_so(tmp_path, capsys) -> None:
    import gzip

    path = tmp_path / "net.geojson"
    path.write_bytes(gzip.compress(DATA.read_bytes()))
    assert "gzip" in refused(capsys, "network", "info", "--network", str(path))


def test_huge_integer_literal(tmp_path, capsys) -> None:
    path = tmp_path / "n.geojson"
    path.write_text('{"type": "FeatureCollection", "features": [' + "9" * 5000 + "]}")
    assert "not valid JSON" in refused(capsys, "network", "info", "--network", str(path))


def test_station_with_a_trillion_pads_is_refused_at_load(tmp_path, capsys) -> None:
    doc = sydney_doc()
    doc["features"][0]["properties"]["pads"] = 10**12
    path = write(tmp_path, doc)
    line = refused(capsys, *PLAN, "--network", str(path), "--distance-scale", "50")
    assert "'pads'" in line
    assert str(MAX_PADS_PER_STATION) in line


def test_pads_bound_in_the_model(sydney) -> None:
    from skyroute.model.network import Network

    pads = sydney.pads.copy()
    pads[3] = MAX_PADS_PER_STATION + 1
    with pytest.raises(ValidationError, match="pads"):
        Network.build(name="x", ids=sydney.ids, names=sydney.names, lon=sydney.lon,
                      lat=sydney.lat, altitude_m=sydney.altitude_m, pads=pads)


def test_coinciding_stations_are_refused(tmp_path, capsys) -> None:
    doc = sydney_doc()
    points = [f for f in doc["features"] if f["geometry"]["type"] == "Point"]
    points[1]["geometry"]["coordinates"] = list(points[0]["geometry"]["coordinates"])
    line = refused(capsys, *PLAN, "--network", str(write(tmp_path, doc)))
    assert "'S01' and 'S02'" in line
    assert "at least 1 m" in line


def test_stations_just_closer_than_the_minimum_are_refused(sydney) -> None:
    from skyroute.model.network import Network

    # Move S02 to 0.9 m east of S01 (and then 1.1 m: accepted).
    for gap, ok in ((0.9 * MIN_STATION_SPACING_M, False), (1.1 * MIN_STATION_SPACING_M, True)):
        lon, lat = sydney.lon.copy(), sydney.lat.copy()
        x, y = sydney.projection.forward(lon[:1], lat[:1])
        lon[1:2], lat[1:2] = sydney.projection.inverse(x + gap, y)
        kwargs = dict(name="x", ids=sydney.ids, names=sydney.names, lon=lon, lat=lat,
                      altitude_m=sydney.altitude_m, pads=sydney.pads,
                      projection=sydney.projection)
        if ok:
            Network.build(**kwargs)
        else:
            with pytest.raises(ValidationError, match="apart"):
                Network.build(**kwargs)


def test_many_problems_are_summarised(tmp_path, capsys) -> None:
    doc = sydney_doc()
    for f in doc["features"]:
        if f["geometry"]["type"] == "Point":
            f["properties"]["pads"] = -1
    path = write(tmp_path, doc)
    line = refused(capsys, "network", "info", "--network", str(path))
    assert "36 problems" in line
    assert re.search(r"and 3[345] more$", line)
    code, _, err = program(capsys, "--debug", "network", "info", "--network", str(path))
    assert code == 2
    assert err.count("property 'pads' is -1") == 36


def test_unknown_embedded_name_lists_the_embedded_ones(capsys) -> None:
    line = refused(capsys, "network", "info", "--network", "sydney")
    assert "--network" in line
    assert "sydney-cbd" in line


# ----------------------------------------------------------------- files named by an option
NETWORK_EXPECTED = "expected a GeoJSON network file or an embedded name (sydney-cbd)"
WIND_EXPECTED = "expected a CSV wind series (columns time_s or time, speed_mps, from_deg)"
MODEL_EXPECTED = "expected an energy model JSON or an energy table .csv"


def _file_option_cases(tmp: Path) -> list[tuple[list[str], str, str]]:
    """(command line with the missing file MISSING, option named, what it expects)."""
    out = str(tmp / "out")
    return [
        ([*PLAN, "--network", "MISSING"], "--network", NETWORK_EXPECTED),
        ([*PLAN, "--wind-file", "MISSING"], "--wind-file", WIND_EXPECTED),
        ([*PLAN, "--energy-model", "MISSING"], "--energy-model", MODEL_EXPECTED),
        (["network", "info", "--network", "MISSING"], "--network", NETWORK_EXPECTED),
        (["network", "segments", "--payload-kg", "0", "--energy-model", "MISSING"],
         "--energy-model", MODEL_EXPECTED),
        (["experiment", "--requests", "2", "--network", "MISSING", "--out", out], "--network",
         NETWORK_EXPECTED),
        (["experiment", "--requests", "2", "--energy-model", "MISSING", "--out", out],
         "--energy-model", MODEL_EXPECTED),
        (["serve", "--db", f"sqlite:///{tmp / 's.db'}", "--network", "MISSING"], "--network",
         NETWORK_EXPECTED),
        (["serve", "--db", f"sqlite:///{tmp / 's.db'}", "--wind-file", "MISSING"],
         "--wind-file", WIND_EXPECTED),
        (["serve", "--db", f"sqlite:///{tmp / 's.db'}", "--energy-model", "MISSING"],
         "--energy-model", MODEL_EXPECTED),
        (["energy", "validate", str(FLIGHTS), "--model", "MISSING"], "--model", MODEL_EXPECTED),
        (["energy", "table", "--model", "MISSING", "--out", f"{out}.csv"], "--model",
         MODEL_EXPECTED),
        (["energy", "table", "--from-logs", str(FLIGHTS), "--fill-from", "MISSING", "--out",
          f"{out}.csv", "--payloads", "0,0.5", "--relative-winds", "0,180", "--winds", "2,4",
          "--speeds", "4,10"], "--fill-from", MODEL_EXPECTED),
        (["export", "bluesky", "MISSING", "--out", f"{out}.scn"], "PLAN.json",
         "expected a plan file written by 'skyroute plan --json'"),
        (["sweep", "MISSING", "--out", out], "GRID.toml", "expected a TOML sweep grid"),
        (["network", "build", "--osm", "MISSING", "--out", f"{out}.geojson"], "--osm",
         "expected an OpenStreetMap file (.osm.pbf or .osm)"),
    ]


@pytest.mark.parametrize("case", range(16))
def test_a_missing_file_names_its_option_value_and_expectation(tmp_path, capsys, case) -> None:
    args, option, expected = _file_option_cases(tmp_path)[case]
    missing = str(tmp_path / "no-such-file.json")
    line = refused(capsys, *[missing if a == "MISSING" else a for a in args])
    assert line.startswith(f"error: {option} {missing}"), line
    assert any(m in line for m in ("No such file or directory", "does not exist", "not found"))
    assert expected in line
    assert not (tmp_path / "out").exists()


def test_every_missing_file_case_is_run(tmp_path) -> None:
    assert len(_file_option_cases(tmp_path)) == 16


@pytest.mark.parametrize(
    ("option", "content", "problem"),
    [
        ("--network", "not json", "not valid JSON"),
        ("--wind-file", "a,b\n1,2\n", "missing column 'speed_mps'"),
        ("--energy-model", "[1, 2]", "expected a JSON object"),
    ],
)
def test_a_bad_file_names_its_option_and_value(tmp_path, capsys, option, content, problem):
    path = tmp_path / "given.txt"
    path.write_text(content)
    line = refused(capsys, *PLAN, option, str(path))
    assert line.startswith(f"error: {option} {path}: "), line
    assert problem in line


# ----------------------------------------------------------------- numbers on the command line
@pytest.mark.parametrize(("option", "args"), [
    ("--seed", ["experiment", "--seed", "-1", "--out", "x"]),
    ("--seed", ["network", "generate", "--stations", "20", "--seed", "-1", "--out", "g.geojson"]),
    ("--requests", ["experiment", "--requests", str(10**12), "--out", "x"]),
    ("--los-range-m", ["network", "generate", "--stations", "20", "--seed", "1",
                       "--los-range-m", "nan", "--out", "g.geojson"]),
    ("--los-range-m", ["network", "generate", "--stations", "20", "--seed", "1",
                       "--los-range-m", "inf", "--out", "g.geojson"]),
    ("--stations", ["network", "generate", "--stations", str(10**9), "--seed", "1", "--out",
                    "g.geojson"]),
    ("--release-s", [*PLAN, "--release-s", "1e20"]),
    ("--release-s", [*PLAN, "--release-s", "nan"]),
    ("--payload-kg", ["plan", "--source", "S01", "--destination", "S20", "--payload-kg", "nan"]),
    ("--distance-scale", [*PLAN, "--distance-scale", "0"]),
    ("--distance-scale", [*PLAN, "--distance-scale", "inf"]),
    ("--wind-speed", [*PLAN, "--wind-speed", "-1"]),
    ("--wind-from", [*PLAN, "--wind-from", "nan"]),
    ("--k", [*PLAN, "--k", str(10**11), "--planner", "exhaustive"]),
    ("--empty-mass-kg", ["energy", "fit", str(FLIGHTS), "--out", "m.json", "--empty-mass-kg",
                         "nan"]),
    ("--empty-mass-kg", ["energy", "fit", str(FLIGHTS), "--out", "m.json", "--empty-mass-kg",
                         "-1"]),
    ("--margin", ["energy", "fit", str(FLIGHTS), "--out", "m.json", "--margin", "nan"]),
    ("--background", ["experiment", "--background", "nan", "--out", "x"]),
    ("--requests-per-day", ["experiment", "--requests-per-day", "0", "--out", "x"]),
])
def test_bad_numbers_name_their_option(tmp_path, capsys, monkeypatch, option, args) -> None:
    monkeypatch.chdir(tmp_path)
    assert option in refused(capsys, *args)
    assert list(tmp_path.iterdir()) == []


def test_library_field_names_become_option_names(capsys) -> None:
    assert refused(capsys, *PLAN[:-1], "9").startswith("error: --payload-kg: got 9.0")


def test_tiny_request_rate_beyond_the_time_bound(sydney, m200) -> None:
    from skyroute.simulation.workload import generate_requests

    with pytest.raises(ValidationError, match="requests_per_day"):
        generate_requests(sydney, m200, 10, 1, requests_per_day=1e-9)


def test_request_bounds_in_the_library(sydney, m200) -> None:
    from skyroute.model.request import Request, validate_request
    from skyroute.simulation.experiment import ExperimentConfig

    with pytest.raises(ValidationError, match="release_s"):
        validate_request(Request("r", "S01", "S02", 1e20, 0.5), sydney, m200)
    validate_request(Request("r", "S01", "S02", MAX_TIME_S, 0.5), sydney, m200)
    with pytest.raises(ValidationError, match="requests"):
        ExperimentConfig(requests=10**12)
    with pytest.raises(ValidationError, match="seed"):
        ExperimentConfig(seed=-1)


# ----------------------------------------------------------------- silent wrong answers
def test_generate_writes_exactly_n_stations(tmp_path, capsys) -> None:
    out = tmp_path / "g.geojson"
    code, text, err = program(capsys, "network", "generate", "--stations", "500", "--seed", "3",
                              "--out", str(out))
    assert code == 0, err
    assert "500 stations" in text
    points = [f for f in json.loads(out.read_text())["features"]
              if f["geometry"]["type"] == "Point"]
    assert len(points) == 500


@pytest.mark.parametrize(("n", "seed"), [(2, 0), (3, 7), (40, 2), (500, 3), (2000, 3)])
def test_synthetic_network_has_exactly_n_stations_outside_the_zones(n, seed) -> None:
    import shapely

    from skyroute.model.synthetic import synthetic_network

    net = synthetic_network(n, seed)
    assert net.n_stations == n
    points = shapely.points(np.column_stack([net.x, net.y]))
    for zone in net.zones:
        assert not shapely.dwithin(points, zone.polygon_m, net.clearance_m).any()


def test_wind_series_starting_after_the_release_is_refused(tmp_path, capsys) -> None:
    wind = tmp_path / "wind.csv"
    wind.write_text("time_s,speed_mps,from_deg\n1000,5,90\n2000,3,180\n")
    line = refused(capsys, *PLAN, "--wind-file", str(wind), "--release-s", "0")
    assert "--release-s" in line
    assert "1000" in line
    code, _, err = program(capsys, *PLAN, "--wind-file", str(wind), "--release-s", "1000",
                           "--planner", "dijkstra")
    assert code == 0, err


def test_wind_speed_and_wind_file_exclude_each_other(tmp_path, capsys) -> None:
    wind = tmp_path / "wind.csv"
    wind.write_text("time_s,speed_mps,from_deg\n0,5,90\n")
    line = refused(capsys, *PLAN, "--wind-file", str(wind), "--wind-speed", "10")
    assert "--wind-speed" in line
    assert "--wind-file" in line


def test_csv_and_json_together_are_refused(capsys) -> None:
    line = refused(capsys, "network", "segments", "--payload-kg", "0.5", "--csv", "--json")
    assert "--csv" in line
    assert "--json" in line


def test_plots_without_lofo_is_refused_before_fitting(tmp_path, capsys) -> None:
    line = refused(capsys, "energy", "fit", str(FLIGHTS), "--out", str(tmp_path / "m.json"),
                   "--plots", str(tmp_path / "plots"))
    assert "--leave-one-flight-out" in line
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------- no hang without a word
def test_all_pairs_planner_is_skipped_on_large_networks(capsys, monkeypatch) -> None:
    import skyroute.cli.plan as plan_cli

    monkeypatch.setattr(plan_cli, "MAX_ALL_PAIRS_STATIONS", 30)  # sydney has 36
    code, out, err = program(capsys, *PLAN, "--planner", "all")
    assert code == 0, err
    assert "note: floyd_warshall skipped" in err
    assert "36 stations" in err
    assert "skipped" in out
    code, out, err = program(capsys, *PLAN, "--planner", "all", "--json")
    assert code == 0
    assert "floyd_warshall" not in {p["planner"] for p in json.loads(out)}
    assert "floyd_warshall skipped" in err
    code, out, err = program(capsys, *PLAN, "--planner", "floyd_warshall", "--json")
    assert code == 0
    assert [p["planner"] for p in json.loads(out)] == ["floyd_warshall"]
    assert "may take minutes" in err


def test_the_documented_all_pairs_limit() -> None:
    from skyroute.model.bounds import MAX_ALL_PAIRS_STATIONS

    docs = (Path(__file__).resolve().parents[1] / "docs" / "model.md").read_text()
    assert f"more than {MAX_ALL_PAIRS_STATIONS} stations" in docs


# ----------------------------------------------------------------- the top-level guard
def test_unexpected_errors_are_one_line_and_exit_1(capsys, monkeypatch) -> None:
    import skyroute.cli.network as network_cli

    def bug(*_a: object, **_k: object) -> None:
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(network_cli, "_load", bug)
    code, _, err = program(capsys, "network", "info")
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert "skyroute network info" in lines[0]
    assert "ZeroDivisionError" in lines[0]
    assert "report" in lines[0]
    assert "--debug" in lines[0]
    code, _, err = program(capsys, "network", "info", "--debug")
    assert code == 1
    assert "Traceback" in err
    assert "float division by zero" in err


def test_no_warning_is_printed_before_an_error(capsys, monkeypatch) -> None:
    import skyroute.cli.network as network_cli

    def warns_then_fails(*_a: object, **_k: object) -> None:
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
        raise ValidationError("network: something is wrong")

    monkeypatch.setattr(network_cli, "_load", warns_then_fails)
    line = refused(capsys, "network", "info")
    assert line == "error: --network: something is wrong"


def test_warnings_of_a_successful_run_come_after_it_in_one_line(capsys, monkeypatch) -> None:
    import skyroute.cli.network as network_cli

    real = network_cli._load

    def warns(*a: object, **k: object):  # type: ignore[no-untyped-def]
        warnings.warn("something odd\nover two lines", UserWarning, stacklevel=1)
        return real(*a, **k)

    monkeypatch.setattr(network_cli, "_load", warns)
    code, out, err = program(capsys, "network", "info", "--json")
    assert code == 0
    assert json.loads(out)["stations"] == 36
    assert err.strip() == "warning: UserWarning: something odd over two lines"


def test_messages_are_cleaned() -> None:
    assert clean("speed: got np.float64(1.5) and np.int64(3)") == "speed: got 1.5 and 3"
    long = clean("x" * 1000)
    assert len(long) <= MESSAGE_LIMIT
    assert long.endswith("(--debug shows all)")


def test_broken_pipe_is_quiet(tmp_path) -> None:
    proc = subprocess.run(
        f"{sys.executable} -m skyroute.cli network segments --payload-kg 0.5 --csv "
        "--distance-scale 2 | head -c 10 > /dev/null; exit ${PIPESTATUS[0]}",
        shell=True, executable="/bin/bash", capture_output=True, text=True, check=False)
    assert "Traceback" not in proc.stderr
    assert "error" not in proc.stderr


def test_real_program_prints_no_traceback_for_the_found_cases(tmp_path) -> None:
    deep = tmp_path / "deep.geojson"
    deep.write_text("[" * 50_000)
    doc = copy.deepcopy(sydney_doc())
    doc["features"][0]["properties"]["pads"] = 10**12
    pads = write(tmp_path, doc, "pads.geojson")
    for args in (["network", "info", "--network", str(deep)],
                 [*PLAN, "--network", str(pads)],
                 ["network", "generate", "--stations", "20", "--seed", "-1", "--out", "g"]):
        proc = subprocess.run([sys.executable, "-m", "skyroute.cli", *args], cwd=tmp_path,
                              capture_output=True, text=True, check=False)
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.startswith("error: ")
        assert proc.stderr.count("\n") == 1
    assert load_network().n_stations == 36
