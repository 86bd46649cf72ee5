"""``skyroute batch`` and the requests/plans CSV files: every request planned as the library
plans it alone, in the file's order; bad input named by file, line, column and value."""

from __future__ import annotations

import csv
import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from skyroute.cli.main import main
from skyroute.errors import ValidationError
from skyroute.io.requests_csv import PLAN_COLUMNS, read_requests
from skyroute.model.evaluate import Context
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
from skyroute.model.wind import ConstantWind
from skyroute.planners import get_planner

HEADER = "id,source,destination,release_s,payload_kg\n"


def _write_requests(path: Path, net, n: int, seed: int) -> list[tuple[str, str, str, float, float]]:
    rng = np.random.default_rng(seed)
    ok = np.flatnonzero(net.pads > 0)
    rows = []
    for i in range(n):
        a, b = (int(v) for v in rng.choice(ok, 2, replace=False))
        rows.append((f"q{i}", net.ids[a], net.ids[b], round(float(rng.uniform(0, 3600)), 1),
                     float(rng.choice([0.0, 0.5, 1.0]))))
    path.write_text(HEADER + "".join(",".join(str(v) for v in r) + "\n" for r in rows))
    return rows


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


@pytest.mark.parametrize("workers", ["1", "2"])
def test_batch_plans_every_request_as_the_library_does(tmp_path, sydney, m200, workers) -> None:
    req = tmp_path / "requests.csv"
    rows = _write_requests(req, sydney, 12, seed=4)
    out = tmp_path / "plans.csv"
    code, stdout, stderr = _run(
        "batch", "--requests", str(req), "--out", str(out), "--distance-scale", "50",
        "--wind-speed", "6", "--wind-from", "45", "--background", "0.3", "--seed", "9",
        "--workers", workers,
    )
    assert code == 0, stderr
    got = list(csv.DictReader(io.StringIO(out.read_text())))
    assert tuple(got[0]) == PLAN_COLUMNS
    assert [g["id"] for g in got] == [r[0] for r in rows]
    # the same requests planned one by one with the library, on the same pad state
    net = sydney.scaled(50)
    cal = MemoryPadCalendar.for_network(net.pads)
    releases = [r[3] for r in rows]
    add_background_traffic(cal, 9, 0.3, (min(releases), max(releases) + 24 * 3600.0))
    ctx = Context(net, m200, ConstantWind(6.0, 45.0), cal)
    planner = get_planner("optimal")
    delivered = 0
    for g, request in zip(got, read_requests(req), strict=True):
        alone = planner.plan(ctx, request)
        assert g["status"] == alone.status
        assert g["route"].split() == list(alone.route)
        assert g["proven_optimal"] == str(alone.proven_optimal).lower()
        if alone.delivered:
            delivered += 1
            assert float(g["delivery_time_s"]) == pytest.approx(alone.delivery_time_s, abs=1e-6)
            stops = [leg.station for leg in alone.legs if leg.kind == "stop"]
            assert g["stop_stations"].split() == stops
            assert int(g["stops"]) == len(stops)
        else:
            assert g["delivery_time_s"] == ""
    assert delivered >= 6
    assert f"{delivered}/12 delivered by optimal" in stdout


def test_batch_options_reach_the_planner(tmp_path, sydney) -> None:
    req = tmp_path / "requests.csv"
    _write_requests(req, sydney, 6, seed=2)
    outs = {}
    for name, extra in [("calm", []), ("windy", ["--wind-speed", "12", "--wind-from", "90"]),
                        ("dijkstra", ["--planner", "dijkstra"])]:
        out = tmp_path / f"{name}.csv"
        code, _, stderr = _run("batch", "--requests", str(req), "--out", str(out),
                               "--distance-scale", "30", "--workers", "1", *extra)
        assert code == 0, stderr
        outs[name] = list(csv.DictReader(io.StringIO(out.read_text())))
    assert {r["planner"] for r in outs["dijkstra"]} == {"dijkstra"}
    assert [r["delivery_time_s"] for r in outs["calm"]] != [
        r["delivery_time_s"] for r in outs["windy"]
    ]


def test_batch_never_replaces_an_existing_file(tmp_path, sydney) -> None:
    req = tmp_path / "requests.csv"
    _write_requests(req, sydney, 3, seed=1)
    out = tmp_path / "plans.csv"
    out.write_text("mine\n")
    code, _, stderr = _run("batch", "--requests", str(req), "--out", str(out))
    assert code == 2
    assert "--overwrite" in stderr
    assert out.read_text() == "mine\n"
    code, _, stderr = _run("batch", "--requests", str(req), "--out", str(out), "--overwrite")
    assert code == 0, stderr
    assert out.read_text().startswith("id,source,")


def test_a_bad_request_names_itself_and_writes_nothing(tmp_path) -> None:
    req = tmp_path / "requests.csv"
    req.write_text(HEADER + "a,S17,S19,0,0.5\nb,S17,NOPE,0,0.5\n")
    out = tmp_path / "plans.csv"
    proc = subprocess.run(
        [sys.executable, "-m", "skyroute.cli", "batch", "--requests", str(req), "--out",
         str(out)], capture_output=True, text=True, check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "request 'b'" in proc.stderr
    assert "NOPE" in proc.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("source,destination\nS1,S2\n", "missing column 'payload_kg'"),
        (HEADER, "no requests"),
        (HEADER + "a,S1,S2,0,heavy\n", "line 2 column payload_kg: got 'heavy', expected a number"),
        (HEADER + "a,S1,S2,0,-1\n", "line 2 column payload_kg: got '-1'"),
        (HEADER + "a,S1,S2,nan,1\n", "line 2 column release_s: got 'nan'"),
        (HEADER + "a,S1,S2,0,1\na,S3,S4,0,1\n", "line 3 column id: 'a' repeats line 2"),
        (HEADER + "a,,S2,0,1\n", "line 2 column source: got '', expected a station id"),
    ],
)
def test_bad_requests_files(tmp_path, text: str, expected: str) -> None:
    path = tmp_path / "r.csv"
    path.write_text(text)
    with pytest.raises(ValidationError, match=f"requests file {path}") as info:
        read_requests(path)
    assert expected in str(info.value)


def test_requests_file_defaults(tmp_path) -> None:
    path = tmp_path / "r.csv"
    path.write_text("source,destination,payload_kg\nS1,S2,0.5\nS3,S4,1\n")
    got = read_requests(path)
    assert [(r.id, r.source, r.destination, r.release_s, r.payload_kg) for r in got] == [
        ("r2", "S1", "S2", 0.0, 0.5),
        ("r3", "S3", "S4", 0.0, 1.0),
    ]
    binary = tmp_path / "b.csv"
    binary.write_bytes(b"\x89PNG\r\n")
    with pytest.raises(ValidationError, match="PNG image"):
        read_requests(binary)


def test_a_wind_series_must_cover_the_earliest_release(tmp_path) -> None:
    req = tmp_path / "requests.csv"
    req.write_text(HEADER + "a,S17,S19,2000,0.5\nb,S17,S20,500,0.5\n")
    wind = tmp_path / "wind.csv"
    wind.write_text("time_s,speed_mps,from_deg\n1000,5,90\n")
    out = tmp_path / "plans.csv"
    code, _, stderr = _run("batch", "--requests", str(req), "--out", str(out), "--wind-file",
                           str(wind))
    assert code == 2
    assert f"--requests {req}: earliest release_s: got 500 s" in stderr
    assert not out.exists()
    wind.write_text("time_s,speed_mps,from_deg\n0,5,90\n1500,9,180\n")
    code, _, stderr = _run("batch", "--requests", str(req), "--out", str(out), "--wind-file",
                           str(wind), "--workers", "1")
    assert code == 0, stderr
    assert len(list(csv.DictReader(io.StringIO(out.read_text())))) == 2
