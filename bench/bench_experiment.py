"""The main job's wall time on several workers, and its results against a reference.

``python bench_experiment.py [--repeat N] [--workers 2 1] [--seeds 0 1] [--distance-scale X]
[--reference FILE]`` runs the whole main job (``skyroute experiment``: preset ``paper`` with
its sensitivity runs, figures and report) in this process, after the one-off compilation of
the kernels, and prints the median wall time per number of workers, the ratio to one worker,
the CPU time of this process and its children, and the load average before and after each
run (the machine is shared: a busy machine stretches the wall times, the ratio is measured in
the same run). With ``--reference`` each run's ``results.csv`` (compute times left out) and
scale-sensitivity outcomes are compared with snapshots written by another version::

    python tests/experiment_reference.py /tmp/main-job.json.gz --main-job 0 1  # older version
    python bench/bench_experiment.py --seeds 0 1 --reference /tmp/main-job.json.gz

``run.py experiment`` runs one repetition of seed 0 on 2 and 1 workers (``--quick``: the
``--quick`` preset, 200 requests without sensitivity runs).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from common import table

from skyroute.planners import warm_up
from skyroute.simulation.experiment import preset_config, run_experiment
from skyroute.simulation.outputs import write_outputs
from skyroute.simulation.snapshot import differences, read_snapshots, snapshot

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from experiment_reference import PLANNERS


def _cpu_s() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


@dataclasses.dataclass
class JobRun:
    """One main job: wall and CPU time [s], 1-minute load before and after, its results."""

    wall_s: float
    cpu_s: float
    load: tuple[float, float]
    snap: dict[str, Any]


def main_job(seed: int, workers: int, scale: float | None, quick: bool) -> JobRun:
    """One whole main job (planning, figures, report): wall and CPU seconds, load, snapshot."""
    config = dataclasses.replace(preset_config("paper"), planners=PLANNERS, seed=seed)
    if scale is not None:
        config = dataclasses.replace(config, distance_scale=scale)
    if quick:
        config = dataclasses.replace(config, requests=200, sensitivity_scales=())
    load0 = os.getloadavg()[0]
    cpu0, t0 = _cpu_s(), time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        result = run_experiment(config, workers=workers)
        write_outputs(result, Path(tmp) / "results")
    wall = time.perf_counter() - t0
    return JobRun(wall, _cpu_s() - cpu0, (load0, os.getloadavg()[0]), snapshot(result))


def run(quick: bool = False, repeat: int = 1, workers: tuple[int, ...] = (2, 1),
        seeds: tuple[int, ...] = (0,), scale: float | None = None,
        reference: str | None = None) -> str:
    """The table (and the comparison with ``reference`` when given)."""
    warm_up()  # the one-off compilation (or cache load) is not timed
    expected = read_snapshots(reference) if reference else {}
    walls: dict[int, list[float]] = {w: [] for w in workers}
    rows, notes = [], []
    first: dict[int, dict[str, Any]] = {}
    for rep in range(repeat):
        for seed in seeds:
            for w in workers:
                out = main_job(seed, w, scale, quick)
                walls[w].append(out.wall_s)
                rows.append([rep + 1, seed, w, out.wall_s, out.cpu_s,
                             f"{out.load[0]:.1f} -> {out.load[1]:.1f}"])
                print(f"  rep {rep + 1} seed {seed} workers {w}: {out.wall_s:.1f} s wall, "
                      f"{out.cpu_s:.1f} s cpu, load {out.load[0]:.1f}", flush=True)
                if seed not in first:
                    first[seed] = out.snap
                elif differences(first[seed], out.snap):
                    notes.append(f"seed {seed}, {w} workers: results differ from the first run")
                ref = expected.get(f"main-seed{seed}")
                if ref is not None:
                    diff = differences(ref, out.snap)
                    verdict = "identical" if not diff else "DIFFERENT: " + "; ".join(diff)
                    notes.append(f"seed {seed}, {w} workers vs reference: {verdict}")
    lines = [
        f"main job (preset paper{'' if scale is None else f', distance scale {scale:g}'}"
        f"{', --quick' if quick else ''}; {len(PLANNERS)} planners; wall includes figures "
        "and report; load = 1-minute load average before -> after; cores: "
        f"{len(os.sched_getaffinity(0))})",
        table(["rep", "seed", "workers", "wall s", "cpu s", "load"], rows),
        "",
    ]
    med = {w: statistics.median(v) for w, v in walls.items()}
    summary = [[w, len(walls[w]), med[w],
                (med[1] / med[w]) if 1 in med else float("nan")] for w in workers]
    lines.append(table(["workers", "runs", "median wall s", "speed-up vs 1 worker"], summary))
    if notes:
        lines += ["", *notes]
    return "\n".join(lines)


def main() -> None:
    """Command line (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--workers", type=int, nargs="+", default=[2, 1])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--distance-scale", type=float, default=None)
    parser.add_argument("--reference", default=None)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    print(run(args.quick, args.repeat, tuple(args.workers), tuple(args.seeds),
              args.distance_scale, args.reference), flush=True)


if __name__ == "__main__":
    main()
