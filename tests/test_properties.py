"""Property-based tests of every loader and every number the command line takes.

The property: an input gives either a valid object or the project's own validation error
(:class:`~skyroute.errors.SkyrouteError`), never any other exception and never a hang; on
the command line, exit code 0 or 2 (never the guard's 1) and at most one ``error:`` line.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from skyroute.errors import SkyrouteError

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "src" / "skyroute" / "data" / "sydney-cbd.geojson"
LOGS = ROOT / "tests" / "fixtures" / "flightlogs"

SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

# JSON values of every kind, including the ones that break naive code.
SPECIAL_NUMBERS = st.sampled_from([0, -1, 1, 10**12, 10**30, -(10**30), 1e308, -1e308, 1e-320,
                                   math.nan, math.inf, -math.inf, 0.5, -0.0, True, False])
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(), SPECIAL_NUMBERS,
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=20))
JSON = st.recursive(SCALARS, lambda kids: st.one_of(
    st.lists(kids, max_size=5), st.dictionaries(st.text(max_size=8), kids, max_size=5)),
    max_leaves=25)
CELL = st.one_of(st.sampled_from(["", "nan", "inf", "-inf", "1e400", "-1", "0", "abc", "1e-320",
                                  "99999999999999999999", " 3 ", "1,5", "\x00", "\u00e9"]),
                 st.floats(allow_nan=True).map(repr), st.text(max_size=12))


@contextlib.contextmanager
def scratch() -> Iterator[Path]:
    folder = Path(tempfile.mkdtemp(prefix="skyroute-prop-"))
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def sydney_doc() -> dict[str, Any]:
    return json.loads(DATA.read_text())  # type: ignore[no-any-return]


# ----------------------------------------------------------------- GeoJSON networks
@st.composite
def mutated_network(draw: st.DrawFn) -> Any:
    """The embedded network with some features, properties or coordinates replaced."""
    doc = sydney_doc()
    features = doc["features"]
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(features) - 1))
        feature = features[i]
        if not (isinstance(feature, dict) and isinstance(feature.get("properties"), dict)
                and isinstance(feature.get("geometry"), dict)):
            continue  # replaced by an earlier draw
        where = draw(st.sampled_from(["prop", "coords", "geometry", "feature", "type", "drop",
                                      "collection", "duplicate"]))
        if where == "prop":
            key = draw(st.sampled_from(["id", "name", "pads", "altitude_m", "from", "to",
                                        "reason"]))
            feature["properties"][key] = draw(JSON)
        elif where == "coords":
            feature["geometry"]["coordinates"] = draw(JSON)
        elif where == "geometry":
            feature["geometry"] = draw(JSON)
        elif where == "feature":
            features[i] = draw(JSON)
        elif where == "type":
            feature["geometry"]["type"] = draw(st.sampled_from(
                ["Point", "Polygon", "LineString", "MultiPolygon", "GeometryCollection", ""]))
        elif where == "drop":
            del features[i]
            if not features:
                break
        elif where == "collection":
            doc[draw(st.sampled_from(["type", "features", "properties"]))] = draw(JSON)
            break
        else:
            features.append(json.loads(json.dumps(feature)))
    return doc


@SETTINGS
@given(mutated_network())
def test_geojson_loader_mutated_files(doc: Any) -> None:
    from skyroute.io.geojson import network_from_geojson
    from skyroute.model.network import Network

    try:
        net = network_from_geojson(doc, "prop.geojson")
    except SkyrouteError:
        return
    assert isinstance(net, Network)


@SETTINGS
@given(JSON)
def test_geojson_loader_any_json(doc: Any) -> None:
    from skyroute.io.geojson import network_from_geojson

    with contextlib.suppress(SkyrouteError):
        network_from_geojson(doc, "prop.geojson")


@SETTINGS
@given(st.one_of(st.binary(max_size=400),
                 st.builds(lambda d, cut: json.dumps(d).encode()[:cut], mutated_network(),
                           st.integers(0, 20_000))))
def test_geojson_loader_raw_bytes(data: bytes) -> None:
    from skyroute.io.geojson import load_network

    with scratch() as folder:
        path = folder / "net.geojson"
        path.write_bytes(data)
        with contextlib.suppress(SkyrouteError):
            load_network(path)


# ----------------------------------------------------------------- wind series CSV
@SETTINGS
@given(st.sampled_from(["time_s,speed_mps,from_deg", "time,speed_mps,from_deg",
                        "speed_mps,from_deg", "time_s,speed_mps", "time_s;speed_mps;from_deg",
                        ""]),
       st.lists(st.lists(CELL, min_size=0, max_size=4), max_size=8),
       st.binary(max_size=30))
def test_wind_csv_loader(header: str, rows: list[list[str]], tail: bytes) -> None:
    from skyroute.model.wind import WindSeries

    text = "\n".join([header, *(",".join(r) for r in rows)]).encode() + tail
    with scratch() as folder:
        path = folder / "wind.csv"
        path.write_bytes(text)
        try:
            series = WindSeries.from_csv(path)
        except SkyrouteError:
            return
        assert all(math.isfinite(t) for t in series.times_s)
        assert all(s >= 0 for s in series.speeds_mps)


# ----------------------------------------------------------------- flight logs, three formats
def _mutate_csv(text: str, draw: st.DrawFn) -> str:
    lines = text.splitlines()
    lines = lines[: draw(st.integers(1, min(len(lines), 60)))]
    for _ in range(draw(st.integers(1, 5))):
        r = draw(st.integers(0, len(lines) - 1))
        cells = lines[r].split(",")
        action = draw(st.sampled_from(["cell", "drop", "add", "line"]))
        if action == "cell":
            cells[draw(st.integers(0, len(cells) - 1))] = draw(CELL)
        elif action == "drop" and len(cells) > 1:
            del cells[draw(st.integers(0, len(cells) - 1))]
        elif action == "add":
            cells.append(draw(CELL))
        else:
            cells = [draw(CELL)]
        lines[r] = ",".join(cells)
    return "\n".join(lines) + "\n"


@st.composite
def mutated_logs(draw: st.DrawFn) -> tuple[str, dict[str, str]]:
    kind = draw(st.sampled_from(["cmu_full", "cmu_phases", "generic"]))
    files = {p.name: p.read_text() for p in sorted((LOGS / kind).glob("*.csv"))}
    name = draw(st.sampled_from(sorted(files)))
    files[name] = _mutate_csv(files[name], draw)
    return kind, files


@SETTINGS
@given(mutated_logs(), st.sampled_from([None, "cmu-phases", "cmu-full", "generic"]))
def test_flight_log_loaders(logs: tuple[str, dict[str, str]], fmt: Any) -> None:
    from skyroute.flightdata.readers import read_flight_logs

    _, files = logs
    with scratch() as folder:
        for name, text in files.items():
            (folder / name).write_text(text)
        try:
            flights = read_flight_logs([folder], fmt)
        except SkyrouteError:
            return
        assert isinstance(flights, list)


@SETTINGS
@given(st.binary(max_size=300))
def test_flight_log_loader_binary(data: bytes) -> None:
    from skyroute.flightdata.readers import read_flight_logs

    with scratch() as folder:
        (folder / "flight.csv").write_bytes(data)
        with contextlib.suppress(SkyrouteError):
            read_flight_logs([folder / "flight.csv"])


# ----------------------------------------------------------------- energy models and tables
@st.composite
def energy_model_doc(draw: st.DrawFn) -> Any:
    from skyroute.flightdata.fitted_model import default_fitted_model

    base = draw(st.sampled_from([
        {"model": "liu", "c_h": 2.0785, "c4": 0.02746, "c5": 0.014735, "empty_mass_kg": 3.71},
        default_fitted_model().to_dict(),
    ]))
    doc = json.loads(json.dumps(base))
    for _ in range(draw(st.integers(0, 3))):
        key = draw(st.sampled_from([*doc, "model", "extra"]))
        doc[key] = draw(JSON)
    return doc


@SETTINGS
@given(st.one_of(energy_model_doc(), JSON))
def test_energy_model_json_loader(doc: Any) -> None:
    from skyroute.model.energy import EnergyModel, load_energy_model

    with scratch() as folder:
        path = folder / "model.json"
        path.write_text(json.dumps(doc))
        try:
            model = load_energy_model(path)
        except SkyrouteError:
            return
        assert isinstance(model, EnergyModel)


@pytest.fixture(scope="module")
def table_csv() -> str:
    from skyroute.flightdata.table_build import sample_model
    from skyroute.model.drones import get_drone

    drone = get_drone("m100")
    table = sample_model(drone.energy_model, drone.empty_mass_kg, [0.0, 0.5],
                         [-90.0, 0.0, 90.0, 180.0], [0.0, 4.0], [10.0])
    return table.to_csv()


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.data())
def test_energy_table_loader(table_csv: str, data: st.DataObject) -> None:
    from skyroute.model.energy import EnergyModel, load_energy_model

    text = _mutate_csv(table_csv, data.draw)
    with scratch() as folder:
        path = folder / "table.csv"
        path.write_text(text)
        try:
            model = load_energy_model(path)
        except SkyrouteError:
            return
        assert isinstance(model, EnergyModel)


# ----------------------------------------------------------------- request arguments
@SETTINGS
@given(st.one_of(st.sampled_from(["S01", "S20", "S36"]), st.text(max_size=5), st.integers()),
       st.one_of(st.sampled_from(["S02", "S01"]), st.none(), st.text(max_size=5)),
       st.one_of(SPECIAL_NUMBERS, st.floats(), st.text(max_size=3)),
       st.one_of(SPECIAL_NUMBERS, st.floats(), st.none()))
def test_request_validation(source: Any, destination: Any, release: Any, payload: Any) -> None:
    from skyroute.io.geojson import load_network
    from skyroute.model.drones import get_drone
    from skyroute.model.request import Request, validate_request

    net, drone = load_network(), get_drone("m200v2")
    try:
        validate_request(Request("r", source, destination, release, payload), net, drone)
    except SkyrouteError:
        return
    assert 0 <= release <= 1e10
    assert 0 <= payload <= drone.max_payload_kg


# ----------------------------------------------------------------- every number of the CLI
NUMBER_TEXT = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "1e20", "1e400", "-1", "0", "1e-320", "abc", "",
                     str(10**12), str(2**64), "-0", "0x10", "1_000"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10**15), max_value=10**15).map(str),
)


class Stop(Exception):
    """Raised in place of the expensive work once every input was validated."""


def cli(args: list[str]) -> tuple[int, str]:
    from skyroute.cli import main
    from skyroute.cli._errors import run

    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            run(main, args)
        except SystemExit as exc:
            return (exc.code if isinstance(exc.code, int) else 1), err.getvalue()
    return 0, err.getvalue()  # pragma: no cover - run always exits


def clean_exit(code: int, err: str) -> None:
    assert code in (0, 2), err
    assert "Traceback" not in err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(errors) <= 1, err
    assert code == 0 or errors, err


PLAN = ["plan", "--source", "S01", "--destination", "S20", "--planner", "dijkstra"]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(["--payload-kg", "--release-s", "--wind-speed", "--wind-from",
                        "--distance-scale", "--k"]), NUMBER_TEXT)
def test_plan_numbers(option: str, value: str) -> None:
    base = {"--payload-kg": "0.5"}
    base[option] = value
    args = [*PLAN, *(x for kv in base.items() for x in kv), "--json"]
    clean_exit(*cli(args))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(["--payload-kg", "--wind-speed", "--wind-from", "--distance-scale"]),
       NUMBER_TEXT)
def test_segments_numbers(option: str, value: str) -> None:
    base = {"--payload-kg": "0.5"}
    base[option] = value
    args = ["network", "segments", "--json", *(x for kv in base.items() for x in kv)]
    clean_exit(*cli(args))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(["--requests", "--seed", "--wind-speed", "--wind-from", "--background",
                        "--requests-per-day"]), NUMBER_TEXT)
def test_experiment_numbers(option: str, value: str) -> None:
    import skyroute.simulation.experiment as experiment

    def stop(*_a: Any, **_k: Any) -> None:
        raise Stop

    with scratch() as folder, pytest.MonkeyPatch.context() as mp:
        mp.setattr(experiment, "run_experiment", stop)
        code, err = cli(["experiment", option, value, "--out", str(folder / "res")])
        if code == 1 and "Stop" in err:  # every setting was accepted
            return
        clean_exit(code, err)
        assert code == 2


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(["--stations", "--seed", "--los-range-m"]), NUMBER_TEXT)
def test_generate_numbers(option: str, value: str) -> None:
    base = {"--stations": "20", "--seed": "1"}
    base[option] = value
    with scratch() as folder:
        try:
            stations = int(base["--stations"])
        except ValueError:
            stations = 0
        assume(stations <= 3000)  # larger valid counts are fine, only slow to generate
        args = ["network", "generate", *(x for kv in base.items() for x in kv), "--out",
                str(folder / "g.geojson")]
        code, err = cli(args)
        clean_exit(code, err)
        if code == 0:
            doc = json.loads((folder / "g.geojson").read_text())
            assert sum(f["geometry"]["type"] == "Point" for f in doc["features"]) == stations


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(["--empty-mass-kg", "--margin"]), NUMBER_TEXT)
def test_energy_fit_numbers(option: str, value: str) -> None:
    import skyroute.cli.energy as energy_cli

    def stop(*_a: Any, **_k: Any) -> None:
        raise Stop

    with scratch() as folder, pytest.MonkeyPatch.context() as mp:
        for name in ("fit_energy_model", "fit_with_uncertainty"):
            if hasattr(energy_cli, name):
                mp.setattr(energy_cli, name, stop)
        code, err = cli(["energy", "fit", str(ROOT / "data" / "flights" / "cmu_m100"), "--out",
                         str(folder / "m.json"), option, value])
        if code == 1 and "Stop" in err:
            return
        clean_exit(code, err)
        assert code == 2
        assert option in err or "Invalid value" not in err


def test_the_geojson_fuzz_target_runs() -> None:
    """The atheris target ``.ci/run`` fuzzes for 60 s, here for a few hundred inputs."""
    import subprocess
    import sys

    from needs import require_module

    require_module("atheris", "pip install -e '.[dev]' on Linux x86_64 (.ci/run does)")
    proc = subprocess.run([sys.executable, str(ROOT / "fuzz" / "fuzz_geojson.py"), "-runs=300",
                           "-seed=1"], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Done 300 runs" in proc.stderr
