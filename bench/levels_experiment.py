"""Flight levels on the ``deconflict`` preset: conflicts, delays, energy and close approaches.

For each number of levels (none, 1, 2, 4 by default) the preset is run with and without
deconfliction on the same request stream, and per planner this prints:

* the conflicts of the fleet planned without deconfliction (same segment, of which head-on,
  at stations, at crossings: :func:`skyroute.simulation.conflicts.summarise_conflicts`);
* the conflicts left with deconfliction (must be 0), the mean extra delivery time and the
  deliveries delayed on the ground (:mod:`skyroute.simulation.deconfliction`);
* the mean energy per delivery and its extra against the first setting listed, on the
  requests both delivered;
* the close approaches of the deconflicted fleet's planned tracks, 50 m horizontally and 15 m
  vertically at once (:func:`skyroute.simulation.approaches.close_approaches`), by where.

Run: ``python bench/levels_experiment.py --requests 400 --planners optimal,dijkstra``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from collections import Counter

import numpy as np

from skyroute.simulation.approaches import close_approaches
from skyroute.simulation.conflicts import fleet_conflicts, summarise_conflicts
from skyroute.simulation.deconfliction import deconfliction_rows
from skyroute.simulation.experiment import preset_config, run_experiment


def _levels(text: str) -> int | None:
    return None if text == "none" else int(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=400)
    parser.add_argument("--planners", default="optimal,dijkstra")
    parser.add_argument("--levels", default="none,1,2,4")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    planners = tuple(p for p in args.planners.split(",") if p)
    settings = [_levels(v) for v in args.levels.split(",")]
    base = preset_config("deconflict")
    runs = {}
    for levels in settings:
        config = dataclasses.replace(
            base, requests=args.requests, planners=planners, levels=levels, seed=args.seed
        )
        t0 = time.perf_counter()
        runs[levels] = run_experiment(config, workers=args.workers)
        print(f"levels {levels}: {time.perf_counter() - t0:.0f} s", flush=True)
    h = base.conflict_headway_s
    ref = runs[settings[0]]
    print()
    print(
        "| levels | planner | delivered | conflicts without deconfliction: segment (head-on) "
        "/ station / crossing | with | extra time [s] | delayed take-offs | mean ground delay "
        "[s] | energy per delivery [Wh] | extra energy vs first [Wh] | close approaches "
        "corridor / station / crossing |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for levels, result in runs.items():
        net = result.network
        free = result.undeconflicted or {}
        summary = {s.planner: s for s in summarise_conflicts(free, h, net)}
        rows = {r.planner: r for r in deconfliction_rows(net, result.plans, free, h)}
        for name in planners:
            plans = result.plans[name]
            done = {p.request.id: p for p in plans if p.delivered}
            mine = [p.energy_j for p in done.values()]
            other = {p.request.id: p for p in ref.plans[name] if p.delivered}
            both = [done[i].energy_j - other[i].energy_j for i in done if i in other]
            near = Counter(c.where for c in close_approaches(plans, net))
            s, r = summary[name], rows[name]
            left = len(fleet_conflicts(plans, net, h))
            print(
                f"| {levels or 'none'} | {name} | {len(done)} | {s.conflicts} ({s.head_on}) / "
                f"{s.at_stations} / {s.at_crossings} | {left} | {r.extra_time_s:.1f} | "
                f"{r.delayed} | {r.ground_delay_s:.1f} | {np.mean(mine) / 3600:.2f} | "
                f"{(np.mean(both) if both else math.nan) / 3600:+.2f} | "
                f"{near['corridor']} / {near['station']} / {near['crossing']} |"
            )


if __name__ == "__main__":
    main()
