"""Run the benchmarks and print their tables: ``python run.py [SUITE|all]``.

Timings are wall-clock on a shared machine: medians over repeated calls, and speed-ups are
ratios measured in the same run. ``--quick`` runs smaller cases. Suites: network, planners,
optimal, table, osm, sweep, service, experiment, airspace.
"""

from __future__ import annotations

import argparse
import platform
import time

import bench_airspace
import bench_experiment
import bench_network
import bench_optimal
import bench_osm
import bench_planners
import bench_service
import bench_sweep
import bench_table

SUITES = {"network": bench_network.run, "planners": bench_planners.run,
          "optimal": bench_optimal.run, "table": bench_table.run, "osm": bench_osm.run,
          "sweep": bench_sweep.run, "service": bench_service.run,
          "experiment": bench_experiment.run, "airspace": bench_airspace.run}

def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("suite", nargs="?", default="all", choices=[*SUITES, "all"])
    parser.add_argument("--quick", action="store_true", help="smaller cases")
    args = parser.parse_args()
    names = list(SUITES) if args.suite == "all" else [args.suite]
    print(f"# skyroute benchmarks ({platform.python_implementation()} "
          f"{platform.python_version()}, {platform.machine()})\n")
    for name in names:
        t0 = time.perf_counter()
        print(f"## {name}\n")
        print(SUITES[name](quick=args.quick))
        print(f"\n({name}: {time.perf_counter() - t0:.0f} s)\n")


if __name__ == "__main__":
    main()
