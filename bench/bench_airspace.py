"""``optimal`` with and without booked flights: compute time per request around an airspace
calendar of thousands of booked deliveries (the safe-interval search), against the same
requests with the air unchecked (the compiled search), in the same run.

The booked flights are the plans of a fleet planned first without deconfliction (on every
core, :func:`skyroute.planners.batch.plan_batch`) and booked as they are (``check=False``: the
calendar's query load, not its consistency, is measured); the new requests are released over
the same hours. Cases: the embedded network scaled by 10 with 2000 booked plans, and the
10,000-station synthetic network of ``bench_optimal.py`` (``synthetic_network(10_000, 5)``)
with 20,000.
"""

from __future__ import annotations

import time

import numpy as np
from common import pct, table

from skyroute.io.geojson import load_network
from skyroute.model.airspace import MemoryAirspaceCalendar
from skyroute.model.drones import get_drone
from skyroute.model.evaluate import Context
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar
from skyroute.model.request import Request
from skyroute.model.synthetic import synthetic_network
from skyroute.model.wind import ConstantWind
from skyroute.planners import get_planner
from skyroute.planners.batch import plan_batch
from skyroute.planners.optimal import OptimalPlanner

BUDGET = 400_000
"""Label expansions after which a request counts as over budget."""


def _requests(net: Network, n: int, seed: int, day_s: float, prefix: str) -> list[Request]:
    """``n`` seeded requests between stations with pads, released uniformly over ``day_s``."""
    rng = np.random.default_rng(seed)
    ok = np.flatnonzero(net.pads > 0)
    out = []
    for i in range(n):
        a, b = (int(v) for v in rng.choice(ok, 2, replace=False))
        release = float(rng.uniform(0, day_s))
        out.append(Request(f"{prefix}{i}", net.ids[a], net.ids[b], release, 0.5))
    return out


def _booked(
    net: Network, ctx: Context, booked: list[Request]
) -> tuple[MemoryAirspaceCalendar, int]:
    """An airspace calendar holding the free optimal plans of ``booked``; and its leg count."""
    air = MemoryAirspaceCalendar.for_network(net)
    legs = 0
    for req, plan in zip(booked, plan_batch(get_planner("optimal"), ctx, booked), strict=True):
        if not plan.delivered:
            continue
        flights = [
            (net.segment_index(net.index(f.origin), net.index(f.target)), f.depart_s, f.arrive_s)
            for f in plan.flights
        ]
        air.book(req.id, flights, check=False)
        legs += len(flights)
    return air, legs


def _case(name: str, net: Network, n_booked: int, n_new: int, day_s: float) -> list[object]:
    drone = get_drone("m200v2")
    ctx = Context(net, drone, ConstantWind(6.0, 45.0), MemoryPadCalendar.for_network(net.pads))
    t0 = time.perf_counter()
    air, legs = _booked(net, ctx, _requests(net, n_booked, 1, day_s, "b"))
    setup = time.perf_counter() - t0
    busy = ctx.with_calendar(ctx.pads, air)
    planner = OptimalPlanner(max_expansions=BUDGET)
    free_ms, air_ms, later, over = [], [], [], 0
    for req in _requests(net, n_new, 2, day_s, "n"):
        a = planner.plan(ctx, req)
        b = planner.plan(busy, req)
        free_ms.append(a.compute_ms)
        air_ms.append(b.compute_ms)
        if b.reason.startswith("search budget"):
            over += 1
        elif a.delivered and b.delivered:
            later.append(b.delivery_time_s - a.delivery_time_s)
    ratio = float(np.median(air_ms) / np.median(free_ms))
    ratio90 = pct(air_ms, 90) / pct(free_ms, 90)
    return [
        name, n_booked, legs, f"{setup:.0f}", n_new, pct(free_ms, 50), pct(free_ms, 90),
        pct(air_ms, 50), pct(air_ms, 90), f"{ratio:.1f}x", f"{ratio90:.1f}x", over,
        pct(later, 50), max(later, default=0.0),
    ]


def run(quick: bool = False, cases: tuple[str, ...] = ("sydney", "10k")) -> str:
    """The table: per network, compute ms with the air unchecked and around the bookings."""
    day = 12 * 3600.0
    rows = []
    if "sydney" in cases:
        sydney = load_network().scaled(10)
        rows.append(
            _case("sydney-cbd x10", sydney, 200 if quick else 2000, 20 if quick else 100, day)
        )
    if "10k" in cases:
        big = synthetic_network(10_000, 5)
        rows.append(
            _case("synthetic 10k", big, 2000 if quick else 20_000, 10 if quick else 40, day)
        )
    return table(
        ["network", "booked", "legs", "setup s", "requests", "free p50 ms", "free p90 ms",
         "booked p50 ms", "booked p90 ms", "p50 ratio", "p90 ratio", "over budget",
         "later p50 s", "later max s"],
        rows,
    )


if __name__ == "__main__":
    import sys

    print(run(cases=tuple(sys.argv[1:]) or ("sydney", "10k")))
