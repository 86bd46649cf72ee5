"""Top-k search: Yen's k shortest loopless paths by length, best stops along each.

Yen's algorithm (scipy.sparse.csgraph.yen) lists the k shortest loopless paths by flown
length over the segments a full battery can fly; along each fixed path the stops are chosen
optimally (charge-to-full at a stop, fly through otherwise) by a Pareto label search over
(time, state of charge, landed); the fastest delivered plan is kept (the seed uses k = 100).

``literal=True`` is the seed's top-k read literally: Yen over every segment, so a path may
contain a segment no battery can fly; such a path is an unsuccessful composition, and the
request is unsuccessful when all k are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse.csgraph import yen

from skyroute.model.evaluate import (
    SOC_TOLERANCE,
    Context,
    evaluate,
    leg_cost,
    make_stop,
    unsuccessful,
)
from skyroute.model.plan import Plan
from skyroute.model.request import Request, validate_request
from skyroute.planners.base import flyable, timed_planner

# A label on a fixed path: (time, soc, landed, stop positions taken so far).
Label = tuple[float, float, bool, tuple[int, ...]]


def _dominates(a: Label, b: Label) -> bool:
    return a[0] <= b[0] and a[1] >= b[1] and (b[2] or not a[2])


def _insert(front: list[Label], label: Label) -> None:
    if any(_dominates(f, label) for f in front):
        return
    front[:] = [f for f in front if not _dominates(label, f)]
    front.append(label)


def best_stops(ctx: Context, request: Request, path: list[int]) -> tuple[int, ...] | None:
    """Stop positions along a fixed path that deliver earliest (charge to full at each stop).

    Labels are Pareto-pruned on (earlier, fuller, departing airborne); valid because a pad's
    earliest fit never decreases with the arrival time and never increases as the charge
    shortens. ``None`` if no choice of stops delivers.
    """
    net, drone = ctx.network, ctx.drone
    cap, reserve = drone.capacity_j, drone.reserve_fraction
    full = drone.charging.full_soc
    mass = drone.empty_mass_kg + request.payload_kg
    front: list[Label] = [(float(request.release_s), 1.0, True, ())]
    last = len(path) - 1
    for i in range(last):
        k = net.segment_index(path[i], path[i + 1])
        nxt: list[Label] = []
        for t, soc, landed, taken in front:
            for lands in (True,) if i + 1 == last else (False, True):
                cost = leg_cost(ctx, request.payload_kg, t, k, landed, lands)
                if cost is None:
                    continue
                dt, e = cost
                soc_after = soc - e / cap
                if soc_after < reserve - SOC_TOLERANCE:
                    continue
                if not lands or i + 1 == last:
                    _insert(nxt, (t + dt, soc_after, lands, taken))
                    continue
                stop = make_stop(ctx, path[i + 1], t + dt, soc_after, full, mass)
                if isinstance(stop, str):
                    continue
                _insert(nxt, (stop.depart_s, stop.soc_after, True, (*taken, i + 1)))
        front = nxt
        if not front:
            return None
    return min(front, key=lambda lab: (lab[0], len(lab[3])))[3]


def k_shortest_paths(
    ctx: Context, weights: NDArray[np.float64], src: int, dst: int, k: int
) -> list[list[int]]:
    """Yen's k shortest loopless paths on the finite-weight segments, shortest first."""
    net = ctx.network
    mat = net.matrix(weights)
    dist, pred = yen(mat, src, dst, k, directed=True, return_predecessors=True)
    paths = []
    for row in range(len(dist)):
        p = [dst]
        while p[-1] != src:
            p.append(int(pred[row, p[-1]]))
        paths.append(p[::-1])
    return paths


@timed_planner
@dataclass
class ExhaustivePlanner:
    """The seed's top-k search.

    Parameters
    ----------
    k
        Number of shortest loopless paths examined (default 100, as in the seed).
    literal
        Search Yen over every segment instead of the segments one full battery flies (see
        the module docstring).
    """

    k: int = 100
    literal: bool = False
    name: str = "exhaustive"

    def __post_init__(self) -> None:
        if self.k < 1:
            from skyroute.errors import ValidationError

            raise ValidationError(f"k: got {self.k!r}, expected an integer >= 1")

    def plan(self, ctx: Context, request: Request) -> Plan:
        """Plan a request (see the module docstring)."""
        net = ctx.network
        src, dst = validate_request(request, net, ctx.drone)
        if self.literal:
            w = net.length_m
        else:
            w = np.where(flyable(ctx, request.payload_kg, request.release_s), net.length_m, np.inf)
        paths = k_shortest_paths(ctx, w, src, dst, self.k)
        if not paths:
            return unsuccessful(
                request, self.name, "no route: no path of flyable segments reaches the destination"
            )
        best: Plan | None = None
        full = ctx.drone.charging.full_soc
        for path in paths:
            taken = best_stops(ctx, request, path)
            if taken is None:
                continue
            plan = evaluate(ctx, request, path, dict.fromkeys(taken, full), planner=self.name)
            if plan.delivered and (best is None or plan.delivery_time_s < best.delivery_time_s):
                best = plan
        if best is None:
            return unsuccessful(
                request,
                self.name,
                f"no route: none of the {len(paths)} shortest paths can be flown with any "
                "choice of stops (battery or pads)",
            )
        return best
