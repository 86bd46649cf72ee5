"""Sweeps on dask.distributed: grids, cells equal to single experiments, resume, failures,
summaries with bootstrap intervals, and a real scheduler with two workers on loopback."""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from skyroute.cli.main import main
from skyroute.errors import ValidationError
from skyroute.simulation.experiment import CSV_COLUMNS
from skyroute.simulation.sweep import MARKER, local_client, run_sweep
from skyroute.simulation.sweep_grid import grid_from_dict, load_grid
from skyroute.simulation.sweep_summary import (
    bootstrap_ci,
    markdown,
    read_results,
    summarise_sweep,
    tally_claims,
)

PLANNERS = ["los", "dijkstra", "optimal"]
BIN = Path(sys.executable).parent


def small_grid(**grid: list[Any]) -> dict[str, Any]:
    return {
        "seeds": [3, 5],
        "fixed": {"requests": 20, "planners": PLANNERS},
        "grid": grid or {"background": [0.0, 0.3]},
    }


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    c = local_client(2)
    yield c
    cluster = c.cluster
    c.close()
    cluster.close()


# ---------------------------------------------------------------- grids


def test_grid_is_the_cartesian_product_times_seeds() -> None:
    g = grid_from_dict(
        {"seeds": 2, "grid": {"distance_scale": [10, 20, 50], "wind-speed": [0.0, 6.0]}}
    )
    cells = g.cells()
    assert len(cells) == 3 * 2 * 2
    assert len({c.cell_id for c in cells}) == len(cells)
    assert {c.seed for c in cells} == {0, 1}
    assert g.swept_names == ["distance_scale", "wind_speed_mps"]
    configs = {(c.config().distance_scale, c.config().wind_speed_mps) for c in cells}
    assert configs == {(d, w) for d in (10, 20, 50) for w in (0.0, 6.0)}
    # ids depend on the settings only: the same grid read twice gives the same ids
    again = grid_from_dict(
        {"seeds": 2, "grid": {"distance_scale": [10, 20, 50], "wind_speed_mps": [0.0, 6.0]}}
    )
    assert [c.cell_id for c in again.cells()] == [c.cell_id for c in cells]


def test_grid_units_and_lists() -> None:
    g = grid_from_dict(
        {"fixed": {"full-charge-min": 30, "payloads": [0.5, 1.0]}, "grid": {"drone": ["m200v2"]}}
    )
    cfg = g.cells()[0].config()
    assert cfg.full_charge_s == 1800.0
    assert cfg.payloads_kg == (0.5, 1.0)
    assert cfg.drone_spec().payload_levels_kg == (0.5, 1.0)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"grid": {"distance_scael": [10]}}, r"unknown option 'distance_scael'.*distance_scale"),
        ({"seeds": 0}, "seeds: got 0"),
        ({"seeds": "ten"}, "seeds: got 'ten'"),
        ({"seeds": [1, 1]}, "distinct"),
        ({"seeds": True}, "seeds: got True"),
        ({"grid": {"requests": []}}, "non-empty list"),
        ({"grid": {"requests": 5}}, "non-empty list"),
        ({"fixed": {"requests": 5}, "grid": {"requests": [1, 2]}}, "both fixed and swept"),
        ({"grid": {"distance_scale": [10, "far"]}}, "distance_scale='far'"),
        ({"grid": {"background": [0.2, 1.5]}}, "background_utilisation"),
        ({"grid": {"planners": [["los", "nope"]]}}, "unknown name 'nope'"),
        ({"fixed": {"planners": "los"}}, "planners must be a list"),
        ({"fixed": {"payloads": [9.0]}}, "payload_levels_kg"),
        ({"fixed": {"seed": 1}}, "'seed' is set by the top-level 'seeds'"),
        ({"grid": {"distance_scale": [1, 1]}}, "repeated values"),
        ({"cells": 3}, "unknown top-level key"),
        ({"seeds": 1000, "grid": {"seed_count": [1]}}, "unknown option"),
        ({"seeds": 100, "grid": {"requests": list(range(1, 1002))}}, "at most 100000"),
    ],
)
def test_grid_errors_name_the_field(data: dict[str, Any], match: str) -> None:
    with pytest.raises(ValidationError, match=match):
        grid_from_dict(data)


def test_grid_file_errors(tmp_path: Path) -> None:
    bad = tmp_path / "g.toml"
    bad.write_text("seeds = [\n")
    with pytest.raises(ValidationError, match=r"g.toml: not valid TOML"):
        load_grid(bad)
    bad.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValidationError, match="not UTF-8"):
        load_grid(bad)
    with pytest.raises(ValidationError, match="cannot read"):
        load_grid(tmp_path / "missing.toml")


# ---------------------------------------------------------------- running cells


def _csv_rows(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        del r["compute_ms"]
    return rows


def _fmt(v: Any) -> str:
    """The CSV's number format: 6 decimals, trailing zeros cut, empty for missing."""
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6f}".rstrip("0").rstrip(".")
    return str(v)


def _parquet_rows(out: Path, cell_id: str) -> list[dict[str, str]]:
    import pyarrow.parquet as pq

    table = pq.read_table(out / "results" / f"cell={cell_id}" / "part-0.parquet")
    cols = table.to_pydict()
    n = table.num_rows
    keep = [c for c in CSV_COLUMNS if c != "compute_ms"]
    return [{c: _fmt(cols[c][i]) for c in keep} for i in range(n)]


def test_cell_equals_skyroute_experiment(client: Any, tmp_path: Path) -> None:
    grid = grid_from_dict(small_grid())
    out = tmp_path / "sweep"
    outcome = run_sweep(grid, out, client)
    assert len(outcome.ran) == 4
    assert not outcome.failed
    assert not outcome.skipped
    runner = CliRunner()
    for cell in grid.cells():
        cfg = cell.config()
        exp = tmp_path / f"exp-{cell.cell_id}"
        res = runner.invoke(
            main,
            [
                "experiment",
                "--requests",
                "20",
                "--seed",
                str(cell.seed),
                "--background",
                str(cfg.background_utilisation),
                "--planners",
                ",".join(PLANNERS),
                "--out",
                str(exp),
            ],
        )
        assert res.exit_code == 0, res.output
        expected = _csv_rows(exp / "results.csv")
        got = _parquet_rows(out, cell.cell_id)
        assert len(got) == 20 * len(PLANNERS)
        assert got == expected
    # every row carries its cell's settings
    table = read_results(out)
    cols = table.select(["cell", "setting_seed", "setting_background_utilisation"]).to_pydict()
    by_cell = {c.cell_id: c for c in grid.cells()}
    for cid, seed, bg in zip(*cols.values(), strict=True):
        assert by_cell[cid].seed == seed
        assert by_cell[cid].config().background_utilisation == bg


def test_results_do_not_depend_on_the_number_of_workers(client: Any, tmp_path: Path) -> None:
    grid = grid_from_dict(small_grid(distance_scale=[10, 50]))
    run_sweep(grid, tmp_path / "two", client)
    one = local_client(1)
    try:
        run_sweep(grid, tmp_path / "one", one)
    finally:
        cluster = one.cluster
        one.close()
        cluster.close()
    for cell in grid.cells():
        assert _parquet_rows(tmp_path / "one", cell.cell_id) == _parquet_rows(
            tmp_path / "two", cell.cell_id
        )


def test_resume_skips_complete_cells_and_reruns_missing_ones(
    client: Any, tmp_path: Path
) -> None:
    grid = grid_from_dict(small_grid())
    out = tmp_path / "s"
    first = run_sweep(grid, out, client)
    assert len(first.ran) == 4
    again = run_sweep(grid, out, None)  # nothing to do: no client needed
    assert again.ran == ()
    assert len(again.skipped) == 4
    victim = grid.cells()[1].cell_id
    (out / "cells" / f"{victim}.json").unlink()
    third = run_sweep(grid, out, client)
    assert third.ran == (victim,)
    assert len(third.skipped) == 3


def test_a_failed_cell_is_reported_and_the_others_complete(client: Any, tmp_path: Path) -> None:
    missing = tmp_path / "no-such-network.geojson"
    grid = grid_from_dict(small_grid(network=["sydney-cbd", str(missing)]))
    out = tmp_path / "s"
    outcome = run_sweep(grid, out, client)
    assert len(outcome.ran) == 2
    assert len(outcome.failed) == 2
    for err in outcome.failed.values():
        assert "no-such-network.geojson" in err
    failures = json.loads((out / "failures.json").read_text())
    assert {f["cell_id"] for f in failures} == set(outcome.failed)
    assert all(f["setting"]["network"] == str(missing) for f in failures)


def test_refuses_a_folder_that_is_not_a_sweep(client: Any, tmp_path: Path) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    with pytest.raises(ValidationError, match="not a skyroute sweep"):
        run_sweep(grid_from_dict(small_grid()), out, client)
    assert (out / "thesis.tex").read_text() == "precious"
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex"]


# ---------------------------------------------------------------- summaries


def test_bootstrap_interval() -> None:
    assert bootstrap_ci([2.0, 2.0, 2.0]) == (2.0, 2.0, 2.0)
    mean, lo, hi = bootstrap_ci([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0])
    assert mean == 5.5
    # the normal-theory interval is 5.5 +- 1.96 * 3.03 / sqrt(10) = [3.62, 7.38]; the
    # percentile bootstrap of a mean is close to it for 10 values
    assert 3.3 < lo < 4.0
    assert 7.0 < hi < 7.7
    assert bootstrap_ci([1.0, 5.0]) == bootstrap_ci([1.0, 5.0])  # seeded
    m, lo1, hi1 = bootstrap_ci([4.0])
    assert m == 4.0
    assert np.isnan(lo1)
    assert np.isnan(hi1)
    m, lo2, _ = bootstrap_ci([np.nan, 3.0, 5.0])
    assert m == 4.0
    assert lo2 >= 3.0
    assert all(np.isnan(x) for x in bootstrap_ci([]))


def test_summary_is_the_mean_over_seeds_of_each_cells_statistics(
    client: Any, tmp_path: Path
) -> None:
    grid = grid_from_dict(small_grid())
    out = tmp_path / "s"
    run_sweep(grid, out, client)
    summaries = summarise_sweep(grid, out)
    assert len(summaries) == 2 * len(PLANNERS)
    for s in summaries:
        per_seed = []
        for cell in grid.cells():
            if cell.setting_id != s.setting_id:
                continue
            rows = [r for r in _parquet_rows(out, cell.cell_id) if r["planner"] == s.planner]
            ok = [r for r in rows if r["status"] == "delivered"]
            per_seed.append(
                (
                    100.0 * len(ok) / len(rows),
                    np.mean([float(r["delivery_time_s"]) for r in ok]) / 3600.0,
                )
            )
        assert s.seeds == 2
        assert s.stats["success_pct"][0] == pytest.approx(np.mean([p[0] for p in per_seed]))
        assert s.stats["delivery_h"][0] == pytest.approx(
            np.mean([p[1] for p in per_seed]), rel=1e-6
        )
        lo, hi = s.stats["delivery_h"][1:]
        assert min(p[1] for p in per_seed) - 1e-6 <= lo <= hi <= max(p[1] for p in per_seed) + 1e-6


def test_claim_tally_counts_seeds(tmp_path: Path) -> None:
    grid = grid_from_dict({"seeds": 3, "grid": {"background": [0.0]}})
    (tmp_path / "cells").mkdir()
    verdicts = [(v, "not checked") for v in ("confirmed", "contradicted", "confirmed")]
    for cell, (v, w) in zip(grid.cells(), verdicts, strict=True):
        record = {
            "claims": [
                {"key": "a", "text": "A beats B", "verdict": v, "evidence": ""},
                {"key": "c", "text": "C beats D", "verdict": w, "evidence": ""},
            ]
        }
        (tmp_path / "cells" / f"{cell.cell_id}.json").write_text(json.dumps(record))
    first, second = tally_claims(grid, tmp_path)
    assert (first.key, first.claim, first.confirmed, first.seeds) == ("a", "A beats B", 2, 3)
    # a claim no seed could check counts no seeds (shown as n/a), not as contradicted
    assert (second.key, second.confirmed, second.seeds) == ("c", 0, 0)
    text = markdown(grid, [], [first, second], 0)
    assert "| 2/3 | n/a |" in text


def test_cli_sweep_writes_summaries_and_figures(tmp_path: Path) -> None:
    grid = tmp_path / "g.toml"
    grid.write_text(
        'seeds = 2\n[fixed]\nrequests = 10\nplanners = ["los", "dijkstra"]\n'
        "[grid]\ndistance_scale = [10, 50]\n"
    )
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["sweep", str(grid), "--out", str(out), "--workers", "2"])
    assert res.exit_code == 0, res.output
    assert "4 cells: 4 run, 0 already complete, 0 failed" in res.output
    for name in ("summary.csv", "claims.csv", "report.md", "fig_distance_scale.png", MARKER):
        assert (out / name).exists(), name
    with (out / "summary.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * 2
    assert {r["distance_scale"] for r in rows} == {"10", "50"}
    assert all(r["seeds"] == "2" for r in rows)
    # resuming a complete sweep starts no cluster (a fresh process: no client exists)
    again = subprocess.run(
        [str(BIN / "skyroute"), "sweep", str(grid), "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert again.returncode == 0, again.stderr
    assert "0 run, 4 already complete" in again.stdout


def test_cli_sweep_errors(tmp_path: Path) -> None:
    grid = tmp_path / "g.toml"
    grid.write_text("[grid]\nwind = [1]\n")
    res = CliRunner().invoke(main, ["sweep", str(grid), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "unknown option 'wind'" in res.output
    assert not (tmp_path / "o").exists()  # nothing created before the grid is valid
    grid.write_text("[grid]\nrequests = [5]\n")
    res = CliRunner().invoke(
        main, ["sweep", str(grid), "--out", str(tmp_path / "o"), "--scheduler", "udp://x"]
    )
    assert res.exit_code == 2
    assert "--scheduler" in res.output


# ---------------------------------------------------------------- a real cluster


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start(args: list[str], log: Path) -> subprocess.Popen[bytes]:
    with log.open("wb") as fh:  # the child keeps its own copy of the descriptor
        return subprocess.Popen(args, stdout=fh, stderr=subprocess.STDOUT, start_new_session=True)


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def _wait_for_line(proc: subprocess.Popen[bytes], log: Path, line: str) -> None:
    """Wait until the process has written ``line`` to its log (its readiness signal)."""
    while line not in log.read_text(errors="replace"):
        assert proc.poll() is None, log.read_text(errors="replace")
        time.sleep(0.1)


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = str(BIN / "dask")
    procs = [
        _start(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            tmp_path / "scheduler.log",
        )
    ]
    try:
        _wait_for_line(procs[0], tmp_path / "scheduler.log", "Scheduler at:")
        for k in range(2):
            procs.append(
                _start(
                    [dask, "worker", address, "--nthreads", "1", "--nworkers", "1",
                     "--no-dashboard", "--name", f"w{k}", "--host", "127.0.0.1"],
                    tmp_path / f"worker{k}.log",
                )
            )
        for k in range(2):  # both workers have joined before the sweep asks for them
            _wait_for_line(procs[1 + k], tmp_path / f"worker{k}.log", "Registered to:")
        yield address, procs
    finally:
        for p in reversed(procs):
            _stop(p)


def test_sweep_on_a_running_cluster_survives_a_killed_worker(
    cluster: tuple[str, list[subprocess.Popen[bytes]]], tmp_path: Path
) -> None:
    address, procs = cluster
    grid = tmp_path / "g.toml"
    grid.write_text(
        'seeds = 4\n[fixed]\nrequests = 60\nplanners = ["los", "dijkstra", "optimal"]\n'
        "[grid]\nbackground = [0.0, 0.3]\n"
    )
    out = tmp_path / "out"
    sweep = subprocess.Popen(
        [str(BIN / "skyroute"), "sweep", str(grid), "--out", str(out), "--scheduler", address,
         "--workers", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    while not list((out / "cells").glob("*.json")) if (out / "cells").exists() else True:
        assert sweep.poll() is None, sweep.communicate()[0].decode()
        time.sleep(0.2)  # poll for the first finished cell
    killed_while_running = sweep.poll() is None
    _stop(procs[1])  # kill -9 one worker (and its nanny): its cells must run elsewhere
    output, _ = sweep.communicate()
    text = output.decode()
    assert sweep.returncode == 0, text
    assert killed_while_running
    assert "8 cells: 8 run, 0 already complete, 0 failed" in text
    assert len(list((out / "cells").glob("*.json"))) == 8
    table = read_results(out)
    assert table.num_rows == 8 * 60 * 3
