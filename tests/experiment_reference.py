"""Reference snapshots of experiment runs, written by a chosen version of skyroute.

``tests/data/experiment_reference.json.gz`` holds the short runs of :data:`CASES` as computed
by the sequential experiment (one worker). It was first written by the code before the main
job was parallelised (commit 89ea55b), which the parallel runs matched cell by cell; it was
rewritten since when results were meant to change: background traffic starting in steady
state (every run's pads), and the presets of the verdict on the seed (the wind from the
north, the recharging regime). ``tests/test_experiment_parallel.py`` checks that today's runs, on
one worker or several, still compute exactly these results. Rewrite it only when results are
meant to change::

    python tests/experiment_reference.py tests/data/experiment_reference.json.gz

``--main-job SEED ...`` snapshots the whole main job (preset ``paper``) instead, for
``bench/bench_experiment.py --reference``. The script uses only ``run_experiment`` and
:mod:`skyroute.simulation.snapshot`, so it runs on older versions too.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

PLANNERS = (
    "los",
    "dijkstra",
    "floyd_warshall",
    "bellman_ford",
    "energy_bellman_ford",
    "exhaustive",
    "optimal",
    "los_recharge_aware",
)
"""The planners of the reference (fixed, so that planners added later do not change it)."""

CASES: dict[str, dict[str, Any]] = {
    "seed0": {"seed": 0},
    "seed1": {"seed": 1},
    "seed0-sweep-x30": {"seed": 0, "wind_sweep": True, "distance_scale": 30.0},
}
"""Short runs: 50 requests at the ``paper`` settings, sensitivity runs at x30 and x50 with 25
requests each (the third case: every request one of eight winds, at scale 30)."""

SHORT = {
    "requests": 50,
    "planners": PLANNERS,
    "sensitivity_scales": (30.0, 50.0),
    "sensitivity_requests": 25,
    "k_check": (),
    "wind_check_model": None,
}


def case_config(name: str) -> Any:
    """The settings of a short case."""
    from skyroute.simulation.experiment import preset_config

    return dataclasses.replace(preset_config("paper"), **SHORT, **CASES[name])


def main_job_config(seed: int) -> Any:
    """The main job's settings (preset ``paper``) with the reference planners and a seed."""
    from skyroute.simulation.experiment import preset_config

    return dataclasses.replace(preset_config("paper"), planners=PLANNERS, seed=seed)


def main() -> None:
    """Write the snapshots named on the command line."""
    from skyroute.simulation.experiment import run_experiment
    from skyroute.simulation.snapshot import snapshot, write_snapshots

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--main-job", type=int, nargs="+", metavar="SEED")
    args = parser.parse_args()
    if args.main_job:
        configs = {f"main-seed{s}": main_job_config(s) for s in args.main_job}
    else:
        configs = {name: case_config(name) for name in CASES}
    snaps = {}
    for name, config in configs.items():
        snaps[name] = snapshot(run_experiment(config))
        print(f"{name}: {len(snaps[name]['rows'])} rows", flush=True)
    write_snapshots(args.out, snaps)


if __name__ == "__main__":
    main()
