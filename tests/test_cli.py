"""The CLI as a user runs it: a real subprocess for the error path, CliRunner elsewhere."""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys

import pytest
from click.testing import CliRunner

from skyroute.cli.main import main


def run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_network_info_json_default() -> None:
    code, out, _ = run("network", "info", "--json")
    assert code == 0
    info = json.loads(out)
    assert info["stations"] == 36
    assert info["no_fly_zones"] == 7
    assert set(info) >= {"stations", "pads", "no_fly_zones", "segments", "components",
                         "mean_out_degree"}


def test_segments_csv_and_json_agree() -> None:
    args = ["network", "segments", "--payload-kg", "0.5", "--wind-speed", "5", "--wind-from",
            "90", "--drone", "m100"]
    code, out, _ = run(*args, "--csv")
    assert code == 0
    rows = list(csv.DictReader(io.StringIO(out)))
    code, out_json, _ = run(*args, "--json")
    data = json.loads(out_json)
    assert len(rows) == len(data) == 482
    assert list(rows[0]) == ["from", "to", "length_m", "heading_deg", "relative_wind_deg",
                             "time_s", "energy_j"]
    assert float(rows[10]["energy_j"]) == pytest.approx(data[10]["energy_j"], rel=1e-5)
    # ground speed 10 m/s: time = length / 10
    assert data[0]["time_s"] == pytest.approx(data[0]["length_m"] / 10.0, rel=1e-6)


def test_segments_distance_scale() -> None:
    base = json.loads(run("network", "segments", "--payload-kg", "0", "--json")[1])
    big = json.loads(run("network", "segments", "--payload-kg", "0", "--json",
                         "--distance-scale", "50")[1])
    assert big[3]["length_m"] == pytest.approx(50 * base[3]["length_m"], rel=1e-6)


def test_map_writes_png(tmp_path) -> None:
    out = tmp_path / "map.png"
    code, _, _ = run("network", "map", "--out", str(out))
    assert code == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_generate_then_info(tmp_path) -> None:
    out = tmp_path / "g.geojson"
    code, text, _ = run("network", "generate", "--stations", "200", "--seed", "4", "--out",
                        str(out))
    assert code == 0
    assert "wrote" in text
    code, info, _ = run("network", "info", "--network", str(out), "--json")
    assert code == 0
    assert 190 <= json.loads(info)["stations"] <= 200


def test_bad_input_is_one_line_without_traceback(tmp_path) -> None:
    bad = tmp_path / "bad.geojson"
    bad.write_text('{"type": "FeatureCollection", "features": [{"type": "Feature", '
                   '"geometry": {"type": "Point", "coordinates": [151.2, -33.8]}, '
                   '"properties": {"id": "A", "name": "a", "altitude_m": 1, "pads": -2}}]}')
    proc = subprocess.run([sys.executable, "-m", "skyroute.cli", "network", "info", "--network",
                           str(bad)], capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "'pads' is -2" in lines[0]
    assert "bad.geojson" in lines[0]


@pytest.mark.parametrize(("args", "needle"), [
    (["plan", "--source", "S01", "--destination", "ZZ", "--payload-kg", "0.5"],
     "destination: unknown station 'ZZ'"),
    (["plan", "--source", "S01", "--destination", "S02", "--payload-kg", "9"], "--payload-kg"),
    (["plan", "--source", "S01", "--destination", "S02", "--payload-kg", "0", "--planner",
      "fastest"], "unknown name 'fastest'"),
    (["network", "info", "--network", "/nonexistent.geojson"], "cannot read"),
    (["network", "segments", "--payload-kg", "0", "--csv", "--drone", "x9"], "unknown name 'x9'"),
])
def test_cli_errors(args, needle) -> None:
    code, _, err = run(*args)
    assert code == 2
    assert needle in err


def test_no_partial_output_on_error(tmp_path) -> None:
    out = tmp_path / "seg.csv"
    code, _, _ = run("network", "segments", "--payload-kg", "5", "--csv", "--out", str(out))
    assert code == 2
    assert not out.exists()


def test_plan_json_shape() -> None:
    code, out, _ = run("plan", "--source", "S01", "--destination", "S20", "--payload-kg", "0.5",
                       "--distance-scale", "50", "--wind-speed", "5", "--wind-from", "180",
                       "--json")
    assert code == 0
    plans = json.loads(out)
    from skyroute.planners import planner_names

    assert [p["planner"] for p in plans] == planner_names()
    for p in plans:
        assert set(p) >= {"planner", "status", "reason", "delivery_time_s", "energy_j", "stops",
                          "legs", "compute_ms"}
        assert p["status"] in ("delivered", "unsuccessful")
        if p["status"] == "delivered":
            flights = [leg for leg in p["legs"] if leg["kind"] == "flight"]
            stops = [leg for leg in p["legs"] if leg["kind"] == "stop"]
            assert flights[0]["from"] == "S01"
            assert flights[-1]["to"] == "S20"
            assert len(stops) == p["stops"]
            assert {"depart_s", "arrive_s", "energy_j", "soc_after"} <= set(flights[0])
            for s in stops:
                assert {"station", "wait_s", "charge_s"} <= set(s)
            assert p["delivery_time_s"] == pytest.approx(flights[-1]["arrive_s"])


def test_plan_table_and_map(tmp_path) -> None:
    out = tmp_path / "plan.png"
    code, text, _ = run("plan", "--source", "S05", "--destination", "S20", "--payload-kg", "0",
                        "--planner", "optimal", "--charging", "partial", "--map", str(out))
    assert code == 0
    assert "optimal" in text
    assert "delivered" in text
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plan_with_a_fitted_energy_model(tmp_path) -> None:
    from importlib import resources

    model = resources.files("skyroute").joinpath("data/m100-fitted.json")
    args = ["plan", "--source", "S01", "--destination", "S09", "--payload-kg", "0.25",
            "--drone", "m100", "--planner", "dijkstra", "--json"]
    base = json.loads(run(*args)[1])[0]
    fitted = json.loads(run(*args, "--energy-model", str(model))[1])[0]
    assert base["status"] == fitted["status"] == "delivered"
    assert fitted["energy_j"] != pytest.approx(base["energy_j"], rel=1e-3)


@pytest.mark.parametrize("args", [
    ["plan", "--source", "S01", "--destination", "S02", "--payload-kg", "abc"],
    ["network", "segments", "--payload-kg", "0", "--json", "--out", "/proc/nope/x.json"],
    ["experiment", "--requests", "many"],
])
def test_program_errors_are_one_line(args) -> None:
    proc = subprocess.run([sys.executable, "-m", "skyroute.cli", *args], capture_output=True,
                          text=True, check=False)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("error: ")
    assert "Traceback" not in proc.stderr


def test_atomic_write_leaves_nothing_on_failure(tmp_path) -> None:
    from skyroute.io.files import atomic_write_bytes

    target = tmp_path / "out.bin"
    target.write_bytes(b"old")
    with pytest.raises(TypeError):
        atomic_write_bytes(target, "not bytes")  # type: ignore[arg-type]
    assert target.read_bytes() == b"old"
    assert list(tmp_path.iterdir()) == [target]


# ----------------------------------------------------------------- compiled kernels and timing
COMPILE_S = 3600.0
"""Stand-in for the one-off kernel compilation in the test below [s]: the planners' clock
jumps by this much, far more than any real search takes, however loaded the machine."""


def test_kernel_compilation_is_not_counted_in_compute_time(monkeypatch) -> None:
    """The first compiled search of a process pays for compilation unless it was done before."""
    import time

    import skyroute.planners
    from skyroute.planners import _optimal_numba, base

    compiled: list[str] = []
    real_search = _optimal_numba.search
    real_clock = time.perf_counter
    offset = [0.0]

    def compile_once() -> None:
        if not compiled:
            offset[0] += COMPILE_S  # the compilation, as the planners' clock sees it
            compiled.append("warm-up")

    def search(*args, **kwargs):  # type: ignore[no-untyped-def]
        compile_once()  # what numba does on a kernel's first call
        return real_search(*args, **kwargs)

    monkeypatch.setattr(base.time, "perf_counter", lambda: real_clock() + offset[0])
    monkeypatch.setattr(skyroute.planners, "warm_up", compile_once)
    monkeypatch.setattr(_optimal_numba, "search", search)
    code, out, _ = run("plan", "--source", "S01", "--destination", "S20", "--payload-kg", "0.5",
                       "--distance-scale", "50", "--planner", "optimal", "--json")
    assert code == 0
    assert compiled == ["warm-up"]
    (plan,) = json.loads(out)
    assert plan["status"] == "delivered"
    assert plan["compute_ms"] < 1000.0 * COMPILE_S


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize(("terminal", "slow", "noted"),
                         [(True, True, True), (True, False, False), (False, True, False)])
def test_a_note_on_a_terminal_says_the_kernels_are_being_compiled(
    monkeypatch, terminal, slow, noted
) -> None:
    import threading

    import skyroute.planners
    from skyroute.cli.plan import prepare_kernels

    def note_timers_done() -> None:
        """Wait for every pending timer: a live one prints its note first."""
        for thread in threading.enumerate():
            if isinstance(thread, threading.Timer):
                thread.join()

    # A slow warm-up outlasts the note's delay (it ends once the note's timer has fired); a
    # fast one returns at once, a whole second before the note would be due.
    monkeypatch.setattr(skyroute.planners, "warm_up", note_timers_done if slow else lambda: None)
    err = _Terminal() if terminal else io.StringIO()
    prepare_kernels(err, note_after_s=1.0)
    note_timers_done()  # a note cancelled too late would appear by now
    text = err.getvalue()
    assert ("note: compiling the planners' numba kernels" in text) == noted
    if noted:
        assert "not counted in compute [ms]" in text
