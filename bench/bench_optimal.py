"""The exact planner's compute time per request against the previous engine and Dijkstra, and
batch planning on every core."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from common import pct, random_requests, table

from skyroute.io.geojson import load_network
from skyroute.model.drones import get_drone
from skyroute.model.evaluate import Context, evaluate
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
from skyroute.model.request import validate_request
from skyroute.model.synthetic import synthetic_network
from skyroute.model.wind import ConstantWind
from skyroute.planners import get_planner
from skyroute.planners._bounds import SearchBudgetExceeded
from skyroute.planners._potentials import reversed_prices
from skyroute.planners.batch import available_workers, plan_batch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from baseline import optimal_v1  # the previous compiled engine

BUDGET = 400_000
"""Label expansions after which a request is counted as over budget (unsuccessful)."""
PREV_BUDGET = 30_000
"""The previous engine's budget on random trips at 10k and 100k stations (it needs minutes
there); a request over it counts as a lower bound on its time."""


def _previous(ctx: Context, req, charging: str, budget: int) -> tuple[float, bool, float]:
    """(ms, finished, delivery time) of the previous engine, setup and evaluation included."""
    t = time.perf_counter()
    src, dst = validate_request(req, ctx.network, ctx.drone)
    try:
        found = optimal_v1.search(ctx, req, src, dst, charging, budget)  # type: ignore[arg-type]
    except SearchBudgetExceeded:
        return 1000 * (time.perf_counter() - t), False, float("nan")
    dt = float("nan")
    if found is not None:
        route, stops, _ = found
        dt = evaluate(ctx, req, route, stops).delivery_time_s
    return 1000 * (time.perf_counter() - t), True, dt


def _ratio(a: list[float], b: list[float]) -> float:
    return float(np.median(a)) / float(np.median(b)) if a and b else float("nan")


def run(quick: bool = False) -> str:
    t0 = time.perf_counter()
    from skyroute.planners._optimal_numba import warm_up

    warm_up()
    optimal_v1.warm_up()
    warm = time.perf_counter() - t0
    drone = get_drone("m200v2")
    sizes = [("sydney-cbd x50", None), ("synthetic 1k", 1000), ("synthetic 10k", 10_000)]
    if not quick:
        sizes.append(("synthetic 100k", 100_000))
    rows, setup_rows, batch_rows, thread_rows = [], [], [], []
    for label, n in sizes:
        t = time.perf_counter()
        net = load_network().scaled(50) if n is None else synthetic_network(n, 5)
        build = time.perf_counter() - t
        t = time.perf_counter()
        cal = MemoryPadCalendar.for_network(net.pads)
        add_background_traffic(cal, seed=1, utilisation=0.3, horizon_s=(0.0, 12 * 3600.0))
        cal.flat_arrays()
        traffic = time.perf_counter() - t
        ctx = Context(net, drone, ConstantWind(6.0, 45.0), cal)
        probe = random_requests(net, 1, seed=7)[0]
        t = time.perf_counter()
        reversed_prices(ctx, probe)
        pricing = time.perf_counter() - t
        setup_rows.append([label, net.n_stations, net.n_segments, build, traffic, pricing])
        print(f"  {label}: built in {build:.1f} s", file=sys.stderr, flush=True)
        kinds = [("all trips", None)] if n is None else [("<= 15 km", 15.0), ("random", None)]
        for kind, max_km in kinds:
            for charging in ("full", "partial"):
                if n is None:
                    count = 30
                elif n <= 1000:
                    count = 20
                elif n <= 10_000:
                    count = 10
                else:
                    count = 12 if charging == "full" else (6 if max_km else 4)
                if quick:
                    count = min(count, 6)
                reqs = random_requests(net, count, seed=7, max_km=max_km)
                planner = get_planner("optimal", charging=charging, max_expansions=BUDGET)
                ms, delivered, over, times = [], 0, 0, []
                for r in reqs:
                    p = planner.plan(ctx, r)
                    ms.append(p.compute_ms)
                    delivered += p.delivered
                    over += p.reason.startswith("search budget")
                    times.append(p.delivery_time_s if p.delivered else float("nan"))
                print(f"  {label} {kind} {charging}: new engine done", file=sys.stderr,
                      flush=True)
                prev_reqs = reqs
                budget = BUDGET
                if n is not None and n >= 10_000 and max_km is None:
                    prev_reqs, budget = reqs[:3], PREV_BUDGET
                prev_ms, prev_over, same = [], 0, 0
                for i, r in enumerate(prev_reqs):
                    pm, finished, dt = _previous(ctx, r, charging, budget)
                    prev_ms.append(pm)
                    prev_over += not finished
                    both_none = bool(np.isnan(dt) and np.isnan(times[i]))
                    same += finished and (both_none or abs(dt - times[i]) <= 1e-6)
                dij = get_planner("dijkstra")
                dij_ms = [dij.plan(ctx, r).compute_ms for r in reqs]
                rows.append([label, kind, charging, len(reqs), f"{delivered}/{len(reqs)}", over,
                             float(np.median(ms)), pct(ms, 90),
                             f"{len(prev_reqs)}: {float(np.median(prev_ms)):.3g}"
                             + (f" ({prev_over} over {budget})" if prev_over else ""),
                             _ratio(prev_ms, ms[: len(prev_ms)]),
                             f"{same}/{len(prev_reqs) - prev_over}",
                             float(np.median(dij_ms)), _ratio(dij_ms, ms)])
        if n is not None and n >= 100_000:
            # the potentials' two whole-network searches on one thread and on every core
            reqs = random_requests(net, 12, seed=7)
            one, every = get_planner("optimal", threads=1), get_planner("optimal")
            t1, tn = [], []
            for r in reqs:
                t1.append(one.plan(ctx, r).compute_ms)
                tn.append(every.plan(ctx, r).compute_ms)
            thread_rows.append([label, len(reqs), available_workers(), float(np.median(t1)),
                                float(np.median(tn)), _ratio(t1, tn)])
        if n is not None and n >= 10_000:
            count = 12 if n >= 100_000 else 240
            reqs = random_requests(net, min(count, 12) if quick else count, seed=11)
            planner = get_planner("optimal")
            t = time.perf_counter()
            seq = [planner.plan(ctx, r) for r in reqs]
            t_seq = time.perf_counter() - t
            workers = available_workers()
            t = time.perf_counter()
            par = plan_batch(planner, ctx, reqs, workers=workers)
            t_par = time.perf_counter() - t
            agree = sum(a.route == b.route for a, b in zip(seq, par, strict=True))
            batch_rows.append([label, len(reqs), workers, t_seq, t_par, t_seq / t_par,
                               f"{agree}/{len(reqs)}"])
    out = f"one-off: compiled kernels loaded/compiled and warmed up in {warm:.2f} s\n"
    out += table(["network", "stations", "segments", "build s", "background traffic s",
                  "first pricing s"], setup_rows)
    out += ("\n\noptimal per request, setup included (validation, calendar flattening, "
            "potentials, search, evaluation) [ms]; budget "
            f"{BUDGET} label expansions; previous engine and dijkstra on the same requests\n")
    out += table(["network", "trips", "charging", "requests", "delivered", "over budget",
                  "median ms", "p90 ms", "previous: n, median ms", "previous/new",
                  "same time", "dijkstra ms", "dijkstra/new"], rows)
    out += ("\n\npotentials' whole-network searches on one thread vs every core (optimal, "
            "charge to full, random trips; same requests, alternating) [ms]\n")
    out += table(["network", "requests", "cores", "1 thread median", "every core median",
                  "1 thread / every core"], thread_rows)
    out += ("\n\nbatch planning (optimal, charge to full, random trips, no reservations): "
            "one process vs plan_batch\n")
    out += table(["network", "requests", "workers", "sequential s", "plan_batch s",
                  "speed-up", "same routes"], batch_rows)
    return out


if __name__ == "__main__":
    print(run(quick="--quick" in sys.argv))
