"""Nothing a user had is lost: every writing command under existing files and folders,
``--overwrite``, Ctrl-C and a failure in the middle of a run (the program as a user runs it)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from skyroute.cli import main
from skyroute.cli._errors import run
from skyroute.io.outputs import MARKER

FLIGHTS = Path(__file__).resolve().parents[1] / "data" / "flights" / "cmu_m100"
EXPERIMENT = ["experiment", "--requests", "6", "--planners", "dijkstra", "--seed", "3"]


def program(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """Run ``skyroute ARGS`` in-process through the program's own entry (the top-level guard)."""
    with pytest.raises(SystemExit) as exc:
        run(main, list(args))
    out, err = capsys.readouterr()
    code = exc.value.code
    return (code if isinstance(code, int) else 1), out, err


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (hidden ones included) with its bytes."""
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def one_error_line(err: str) -> str:
    """The one ``error:`` line, last on stderr (progress lines may come before it)."""
    lines = err.strip().splitlines()
    errors = [line for line in lines if line.startswith("error:")]
    assert len(errors) == 1, err
    assert lines[-1] == errors[0]
    assert "Traceback" not in err
    return errors[0]


# ----------------------------------------------------------------- experiment --out
def test_experiment_refuses_an_existing_file(tmp_path, capsys) -> None:
    target = tmp_path / "results"
    target.write_text("my notes")
    code, _, err = program(capsys, *EXPERIMENT, "--out", str(target))
    assert code == 2
    assert "not a folder" in one_error_line(err)
    assert target.read_text() == "my notes"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]  # no hidden renames
    code, _, err = program(capsys, *EXPERIMENT, "--out", str(target), "--overwrite")
    assert code == 2
    assert target.read_text() == "my notes"


def test_experiment_refuses_a_foreign_folder_even_with_overwrite(tmp_path, capsys) -> None:
    target = tmp_path / "thesis"
    (target / "chapters").mkdir(parents=True)
    (target / "main.tex").write_text("\\documentclass{book}")
    (target / "chapters" / "one.tex").write_text("Once")
    before = snapshot(target)
    for extra in ([], ["--overwrite"]):
        code, _, err = program(capsys, *EXPERIMENT, "--out", str(target), *extra)
        assert code == 2
        line = one_error_line(err)
        assert "not a skyroute result" in line
        assert "main.tex" in line
        assert snapshot(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]


def test_experiment_result_is_marked_and_replaced_only_with_overwrite(tmp_path, capsys) -> None:
    target = tmp_path / "res"
    code, out, _ = program(capsys, *EXPERIMENT, "--out", str(target))
    assert code == 0, out
    marker = json.loads((target / MARKER).read_text())
    assert marker["generator"] == "skyroute"
    assert sorted(marker["files"]) == sorted(p for p in snapshot(target) if p != MARKER)
    first = snapshot(target)

    code, _, err = program(capsys, *EXPERIMENT, "--out", str(target))
    assert code == 2
    assert "--overwrite" in one_error_line(err)
    assert snapshot(target) == first

    (target / "results.csv").write_text("stale")
    code, _, _ = program(capsys, *EXPERIMENT, "--out", str(target), "--overwrite")
    assert code == 0
    csv_text = (target / "results.csv").read_text()
    assert csv_text.startswith("request,")
    assert csv_text.count("\n") == 7
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]  # no staging or old folder


def test_overwrite_keeps_a_result_holding_the_users_own_files(tmp_path, capsys) -> None:
    target = tmp_path / "res"
    assert program(capsys, *EXPERIMENT, "--out", str(target))[0] == 0
    (target / "my-analysis.ipynb").write_text("{}")
    before = snapshot(target)
    code, _, err = program(capsys, *EXPERIMENT, "--out", str(target), "--overwrite")
    assert code == 2
    assert "my-analysis.ipynb" in one_error_line(err)
    assert snapshot(target) == before


def test_an_empty_folder_is_used(tmp_path, capsys) -> None:
    target = tmp_path / "empty"
    target.mkdir()
    assert program(capsys, *EXPERIMENT, "--out", str(target))[0] == 0
    assert (target / "report.md").exists()


@pytest.mark.parametrize("out", ["", "."])
def test_bad_out_is_refused_before_any_work(tmp_path, capsys, monkeypatch, out) -> None:
    import skyroute.simulation.experiment as experiment

    def no_run(*_a: object, **_k: object) -> None:
        raise AssertionError("the experiment ran before its output folder was checked")

    monkeypatch.setattr(experiment, "run_experiment", no_run)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.txt").write_text("keep")
    code, _, err = program(capsys, *EXPERIMENT, "--out", out)
    assert code == 2
    assert "--out" in one_error_line(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.txt"]


def test_parent_of_the_current_folder_is_refused(tmp_path, capsys, monkeypatch) -> None:
    inner = tmp_path / "a" / "b"
    inner.mkdir(parents=True)
    monkeypatch.chdir(inner)
    code, _, err = program(capsys, *EXPERIMENT, "--out", str(tmp_path / "a"))
    assert code == 2
    assert "current folder" in one_error_line(err)


def _previous_result(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    target = tmp_path / "res"
    assert program(capsys, *EXPERIMENT, "--out", str(target))[0] == 0
    return target


def test_ctrl_c_while_writing_leaves_the_previous_result(tmp_path, capsys, monkeypatch) -> None:
    import skyroute.simulation.outputs as outputs

    target = _previous_result(tmp_path, capsys)
    before = snapshot(target)
    real = outputs.write_report

    def interrupted(result, folder):  # type: ignore[no-untyped-def]
        real(result, folder)  # every figure is written into the hidden folder, then Ctrl-C
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs, "write_report", interrupted)
    code, _, err = program(capsys, *EXPERIMENT, "--out", str(target), "--overwrite")
    assert code == 130
    assert "interrupted" in err
    assert "Traceback" not in err
    assert snapshot(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]


def test_failure_mid_run_leaves_the_previous_result(tmp_path, capsys, monkeypatch) -> None:
    import skyroute.simulation.outputs as outputs

    target = _previous_result(tmp_path, capsys)
    before = snapshot(target)

    def broken(result, folder):  # type: ignore[no-untyped-def]
        (folder / "fig_a_delivery_time_vs_nodes.png").write_bytes(b"half")
        raise RuntimeError("figure backend crashed")

    monkeypatch.setattr(outputs, "write_report", broken)
    code, _, err = program(capsys, *EXPERIMENT, "--out", str(target), "--overwrite")
    assert code == 1
    line = one_error_line(err)
    assert "skyroute experiment" in line
    assert "report" in line
    assert snapshot(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]


def test_ctrl_c_of_the_real_program_keeps_user_files(tmp_path) -> None:
    """SIGINT to a running ``skyroute experiment``: exit 130, nothing changed or left over."""
    target = tmp_path / "res"
    target.mkdir()
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    first = subprocess.run([sys.executable, "-m", "skyroute.cli", *EXPERIMENT, "--out",
                            str(target)], capture_output=True, text=True, check=False, env=env)
    assert first.returncode == 0, first.stderr
    before = snapshot(target)
    proc = subprocess.Popen(
        [sys.executable, "-m", "skyroute.cli", "experiment", "--requests", "3000", "--seed", "1",
         "--out", str(target), "--overwrite"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    assert proc.stderr is not None
    seen = []  # wait until the run has started (its first line): into it (minutes long)
    while not any(text.startswith("running ") for text in seen):
        text = proc.stderr.readline()
        assert text, f"the run ended before it started: {''.join(seen)}"
        seen.append(text)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert snapshot(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]


# ----------------------------------------------------------------- single-file outputs
NETWORK = Path(__file__).resolve().parents[1] / "src" / "skyroute" / "data" / "sydney-cbd.geojson"
PLAN = ["plan", "--source", "S01", "--destination", "S20", "--payload-kg", "0.5",
        "--planner", "dijkstra"]


def _file_writers(tmp: Path) -> list[tuple[list[str], Path]]:
    return [
        (["network", "map", "--out", str(tmp / "map.png")], tmp / "map.png"),
        (["network", "generate", "--stations", "30", "--seed", "1", "--out",
          str(tmp / "g.geojson")], tmp / "g.geojson"),
        (["network", "segments", "--payload-kg", "0.5", "--csv", "--out", str(tmp / "s.csv")],
         tmp / "s.csv"),
        ([*PLAN, "--map", str(tmp / "plan.png")], tmp / "plan.png"),
        (["energy", "fit", str(FLIGHTS), "--out", str(tmp / "m.json")], tmp / "m.json"),
        (["energy", "validate", str(FLIGHTS), "--model", "default", "--plots", str(tmp)],
         tmp / "energy-per-flight.png"),
        (["energy", "table", "--model", "default", "--drone", "m100", "--winds", "0,4",
          "--speeds", "10", "--payloads", "0,0.5", "--relative-winds", "0,90,180",
          "--out", str(tmp / "t.csv")], tmp / "t.csv"),
    ]


@pytest.mark.parametrize("case", range(7))
def test_every_file_writer_refuses_then_overwrites(tmp_path, capsys, case) -> None:
    args, target = _file_writers(tmp_path)[case]
    target.write_bytes(b"the user's own file")
    code, _, err = program(capsys, *args)
    assert code == 2, err
    line = one_error_line(err)
    assert str(target) in line
    assert "--overwrite" in line
    assert target.read_bytes() == b"the user's own file"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    code, _, err = program(capsys, *args, "--overwrite")
    assert code == 0, err
    assert target.read_bytes() != b"the user's own file"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("case", range(7))
def test_every_file_writer_refuses_a_folder_in_place_of_its_file(tmp_path, capsys, case) -> None:
    args, target = _file_writers(tmp_path)[case]
    if target.name == "energy-per-flight.png":
        pytest.skip("--plots names a folder")
    target.mkdir()
    (target / "keep.txt").write_text("mine")
    code, _, err = program(capsys, *args, "--overwrite")
    assert code == 2
    line = one_error_line(err)
    assert str(target) in line
    assert ".tmp" not in line  # the user's path, never an internal temporary name
    assert (target / "keep.txt").read_text() == "mine"


def test_a_pipe_is_never_replaced(tmp_path, capsys) -> None:
    fifo = tmp_path / "map.png"
    os.mkfifo(fifo)
    code, _, err = program(capsys, "network", "map", "--out", str(fifo), "--overwrite")
    assert code == 2
    assert "not a regular file" in one_error_line(err)
    assert fifo.is_fifo()


def test_an_image_is_never_written_to_a_text_name(tmp_path, capsys) -> None:
    for args in (["network", "map", "--out", str(tmp_path / "map.txt")],
                 [*PLAN, "--map", str(tmp_path / "plan.txt")]):
        code, _, err = program(capsys, *args)
        assert code == 2
        assert ".png" in one_error_line(err)
    assert list(tmp_path.iterdir()) == []


def test_output_is_checked_before_the_work(tmp_path, capsys, monkeypatch) -> None:
    import skyroute.model.synthetic as synthetic

    def no_work(*_a: object, **_k: object) -> None:
        raise AssertionError("generated before the output was checked")

    monkeypatch.setattr(synthetic, "synthetic_network", no_work)
    (tmp_path / "g.geojson").write_text("{}")
    code, _, _ = program(capsys, "network", "generate", "--stations", "30", "--seed", "1",
                         "--out", str(tmp_path / "g.geojson"))
    assert code == 2


def test_exclusive_write_never_replaces_a_file_that_appeared(tmp_path) -> None:
    from skyroute.io.files import atomic_write_text

    target = tmp_path / "x.json"
    target.write_text("appeared meanwhile")
    with pytest.raises(OSError, match="already exists") as exc:
        atomic_write_text(target, "new", exclusive=True)
    assert exc.value.filename == str(target)
    assert target.read_text() == "appeared meanwhile"
    assert list(tmp_path.iterdir()) == [target]
