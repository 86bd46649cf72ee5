"""The experiment on several processes computes what the sequential experiment computed.

``tests/data/experiment_reference.json.gz`` was written by the experiment as it was before
its planners were spread over processes (see ``tests/experiment_reference.py``); every short
case must give the same ``results.csv`` (compute times left out) and the same
scale-sensitivity outcomes, on two workers and on one.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from experiment_reference import CASES, case_config

from skyroute.cli import main
from skyroute.cli._errors import run
from skyroute.simulation import experiment, jobs
from skyroute.simulation.experiment import run_experiment
from skyroute.simulation.snapshot import differences, read_snapshots, snapshot

REFERENCE = Path(__file__).parent / "data" / "experiment_reference.json.gz"


@pytest.fixture(scope="module")
def reference():
    return read_snapshots(REFERENCE)


@pytest.mark.parametrize(("case", "workers"), [*((c, 2) for c in CASES), ("seed1", 1)])
def test_results_equal_the_sequential_reference(reference, case, workers) -> None:
    got = snapshot(run_experiment(case_config(case), workers=workers))
    assert differences(reference[case], got) == []
    assert len(got["rows"]) == 50 * 8
    assert [o["scale"] for o in got["sensitivity"]] == [30.0, 50.0]


def test_progress_covers_every_run_and_names_the_stage(monkeypatch) -> None:
    seen = []
    monkeypatch.setattr(jobs, "TICK_EVERY", 5)
    config = case_config("seed0")
    config = type(config)(**{**config.as_dict(), "requests": 10, "sensitivity_requests": 5,
                             "planners": ("los", "optimal")})
    run_experiment(config, progress=lambda d, t, s: seen.append((d, t, s)), workers=2)
    regimes = 2 if config.recharging else 1  # x10 and the recharging regime
    total = regimes * 10 * 2 + 2 * 5 * 2
    assert {t for _, t, _ in seen} == {total}
    assert seen[-1][0] == total
    assert [d for d, _, _ in seen] == sorted(d for d, _, _ in seen)
    stages = " ".join(s for _, _, s in seen)
    for label in ("los", "optimal", "los at x30 (sensitivity)", "optimal at x50 (sensitivity)"):
        assert label in stages


def test_a_failing_task_is_raised_in_the_caller(monkeypatch) -> None:
    def broken(*_a, **_k):
        raise ZeroDivisionError("planner broke")

    monkeypatch.setattr(jobs, "plan_task", broken)
    config = type(case_config("seed0"))(requests=4, planners=("los", "dijkstra"))
    with pytest.raises(RuntimeError, match="planner broke"):
        run_experiment(config, workers=2)


def _captured(capsys, monkeypatch, *args):
    seen = {}

    def fake(config, progress=None, log=None, workers=1):
        seen["config"], seen["workers"] = config, workers
        raise SystemExit(0)

    monkeypatch.setattr(experiment, "run_experiment", fake)
    with pytest.raises(SystemExit):
        run(main, ["experiment", *args])
    capsys.readouterr()
    return seen


def test_quick_is_200_requests_without_sensitivity(tmp_path, capsys, monkeypatch) -> None:
    seen = _captured(capsys, monkeypatch, "--quick", "--out", str(tmp_path / "q"))
    assert seen["config"].requests == 200
    assert seen["config"].sensitivity_scales == ()
    full = _captured(capsys, monkeypatch, "--out", str(tmp_path / "f"))
    assert full["config"].requests == 2000
    assert full["config"].sensitivity_scales != ()
    both = _captured(capsys, monkeypatch, "--quick", "--requests", "30",
                     "--sensitivity-scales", "20", "--out", str(tmp_path / "b"))
    assert both["config"].requests == 30
    assert both["config"].sensitivity_scales == (20.0,)


def test_workers_option_reaches_the_run(tmp_path, capsys, monkeypatch) -> None:
    assert _captured(capsys, monkeypatch, "--workers", "1", "--out", str(tmp_path / "a"))[
        "workers"] == 1
    assert _captured(capsys, monkeypatch, "--workers", "3", "--out", str(tmp_path / "b"))[
        "workers"] == 3


def test_sensitivity_outcomes_agree_to_the_last_bits_only() -> None:
    base = {"columns": ["request", "planner"], "rows": [["q1", "los"]],
            "sensitivity": [{"scale": 30.0, "requests": 25, "time_h": {"los": 2.4571484044312224},
                             "energy_pct": {"los": float("nan")}}]}

    def with_time(t: float) -> dict:
        s = {**base["sensitivity"][0], "time_h": {"los": t}}
        return {**base, "sensitivity": [s]}

    # a reordered NumPy sum on another CPU: two ulps apart
    assert differences(base, with_time(2.4571484044312215)) == []
    # a real change, a millionth of a second per delivery more
    assert differences(base, with_time(2.4571484044312224 + 1e-9))
    assert differences(base, {**base, "sensitivity": [{**base["sensitivity"][0], "requests": 24}]})
    assert differences(base, {**base, "rows": [["q1", "optimal"]]})
