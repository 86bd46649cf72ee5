"""Mutation testing of the core with mutmut, one module at a time.

Usage::

    pip install -e ".[dev,mutation]"
    python bench/mutation.py                      # every module in MODULES (hours)
    python bench/mutation.py model/pads.py ...    # some of them
    python bench/mutation.py --max-children 2 model/evaluate.py

For each module it copies ``src``, ``tests`` and ``pyproject.toml`` into a scratch folder,
appends a ``[tool.mutmut]`` table that mutates only that module and selects the test files
mapped to it below, runs ``mutmut run`` there (mutmut first records which of those tests
reach each function, then runs only those tests against each of the function's mutants) and
prints one Markdown row per module: mutants, killed, survived, timeouts, without tests,
others, and the score: killed over every mutant (a timeout, a mutant no test reaches and a
mutant not checked count against it). The survivors' names (every mutant not killed) are
written to ``<scratch>/survivors-<module>.txt`` and can be shown with ``mutmut show NAME`` in
that folder. ``--tests`` replaces the mapped test selection for one run (e.g. to measure a
module against the tests it had before new ones were added).

The compiled kernels (``_optimal_numba.py``, ``_pad_kernels.py``) are not mutated: mutmut
replaces each function by a trampoline, which numba cannot compile. mutmut also leaves
decorated functions alone (``@property``, ``@cached_property``, ``@njit``, ``@timed``).
"""

from __future__ import annotations

import argparse
import fnmatch
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NUMBA_CACHE = ROOT / ".numba-cache"

MODULES: dict[str, list[str]] = {
    "model/pads.py": ["test_pads.py", "test_regressions_simulation.py"],
    "model/evaluate.py": ["test_evaluate.py", "test_regressions_cache.py",
                          "test_oracle_crosscheck.py::test_evaluator_matches_oracle_simulation",
                          "test_oracle_physics.py"],
    "model/pricing.py": ["test_energy.py", "test_oracle_physics.py"],
    "model/energy.py": ["test_energy.py", "test_oracle_physics.py"],
    "model/network.py": ["test_network.py", "test_regressions_model.py"],
    "planners/los.py": ["test_planners.py", "test_regressions_planners.py",
                        "test_los_decisions.py"],
    "planners/exhaustive.py": ["test_planners.py", "test_regressions_planners.py",
                               "test_exhaustive_stops.py"],
    "planners/flagships.py": ["test_planners.py", "test_regressions_cache.py",
                              "test_flagships_weights.py"],
    "planners/base.py": ["test_planners.py", "test_planner_base.py"],
    "planners/optimal.py": ["test_optimal.py", "test_regressions_proven.py",
                            "test_regressions_planners.py", "test_optimal_python_engine.py"],
    "simulation/simulator.py": ["test_simulator.py", "test_regressions_simulation.py",
                                "test_experiment.py"],
    # The report and the claims are tested on hand-made plans and results, without running
    # an experiment (test_experiment.py made each report mutant's run take minutes).
    "simulation/workload.py": ["test_workload.py", "test_regressions_simulation.py"],
    "simulation/report.py": ["test_report.py", "test_regressions_simulation.py",
                             "test_regressions_proven.py::test_report_counts_unproven_plans"],
    "simulation/claims.py": ["test_claims.py", "test_regressions_simulation.py"],
    "io/geojson.py": ["test_geojson.py", "test_network.py"],
    "service/booking.py": ["service/test_booking_unit.py"],
}

STATUS = re.compile(r"^\s*(\S+): (killed|survived|timeout|suspicious|no tests|skipped|"
                    r"segfault|check was interrupted by user|not checked|caught by type check)",
                    re.MULTILINE)


def run_module(
    module: str, tests: list[str], max_children: int, only: list[str] | None = None
) -> dict[str, object]:
    """Mutate one module in a scratch copy; returns its counts and survivors.

    ``only``: run just these mutants (e.g. the survivors of an earlier run), not all.
    """
    scratch = Path(tempfile.mkdtemp(prefix=f"mutmut-{Path(module).stem}-"))
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info", "mutants")
    shutil.copytree(ROOT / "src", scratch / "src", ignore=ignore)
    shutil.copytree(ROOT / "tests", scratch / "tests", ignore=ignore)
    config = (ROOT / "pyproject.toml").read_text()
    selection = ", ".join(f'"tests/{t}"' for t in tests)
    config += (
        "\n[tool.mutmut]\n"
        'source_paths = ["src/skyroute"]\n'
        f'only_mutate = ["src/skyroute/{module}"]\n'
        f"pytest_add_cli_args_test_selection = [{selection}]\n"
        'pytest_add_cli_args = ["-p", "no:randomly", "-p", '
        '"no:cacheprovider", "-W", "ignore::DeprecationWarning"]\n'
    )
    (scratch / "pyproject.toml").write_text(config)
    mutmut = Path(sys.executable).with_name("mutmut")
    env = dict(os.environ)
    # One persistent cache for the compiled kernels, so a mutant's run does not recompile them.
    env.setdefault("NUMBA_CACHE_DIR", str(NUMBA_CACHE))
    t0 = time.perf_counter()
    with open(scratch / "mutmut.log", "w") as log:
        subprocess.run([str(mutmut), "run", "--max-children", str(max_children), *(only or [])],
                       cwd=scratch, stdout=log, stderr=subprocess.STDOUT, env=env, check=False)
    wall = time.perf_counter() - t0
    out = subprocess.run([str(mutmut), "results", "--all", "true"], cwd=scratch,
                         capture_output=True, text=True, check=False).stdout
    status = STATUS.findall(out)
    if only:
        status = [(name, st) for name, st in status
                  if any(fnmatch.fnmatchcase(name, pattern) for pattern in only)]
    counts: dict[str, int] = {}
    for _, s in status:
        counts[s] = counts.get(s, 0) + 1
    survivors = [name for name, s in status if s != "killed"]
    (scratch / f"survivors-{Path(module).stem}.txt").write_text("\n".join(survivors) + "\n")
    return {"module": module, "counts": counts, "wall_s": wall, "scratch": scratch,
            "survivors": survivors}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", help="modules under src/skyroute (default: all)")
    parser.add_argument("--max-children", type=int, default=1, help="parallel mutant runs")
    parser.add_argument("--only", type=Path, default=None,
                        help="re-run just the mutants named in this file (one per line, e.g. a "
                             "survivors-<module>.txt of an earlier run), for one module")
    parser.add_argument("--tests", default=None,
                        help="comma-separated test files (under tests/) to use instead of the "
                             "module's mapped ones")
    args = parser.parse_args()
    modules = args.modules or list(MODULES)
    unknown = [m for m in modules if m not in MODULES]
    if unknown:
        parser.error(f"modules: got {', '.join(unknown)}, expected some of {', '.join(MODULES)}")
    print("| module | mutants | killed | survived | timeout | no tests | other | "
          "score % (killed / all) | wall s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for module in modules:
        only = args.only.read_text().split() if args.only else None
        tests = args.tests.split(",") if args.tests else MODULES[module]
        r = run_module(module, tests, args.max_children, only)
        c: dict[str, int] = r["counts"]  # type: ignore[assignment]
        total = sum(c.values())
        killed, survived, timeout = c.get("killed", 0), c.get("survived", 0), c.get("timeout", 0)
        untested = c.get("no tests", 0)
        other = total - killed - survived - timeout - untested
        score = 100.0 * killed / total if total else float("nan")
        print(f"| {module} | {total} | {killed} | {survived} | {timeout} | {untested} | "
              f"{other} | {score:.1f} | {r['wall_s']:.0f} |", flush=True)
        print(f"<!-- survivors listed in {r['scratch']}/survivors-{Path(module).stem}.txt -->",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
