"""The seed's line-of-sight (LOS) heuristic (Shahzaad et al., Algorithm 1).

At the current node the drone looks at the shortest path by length to the destination. If the
battery covers it (P(A) = 1: every node on it is reached above the reserve, under this payload
and wind) it flies it without stopping; the intermediate nodes are flown through. Otherwise it
moves to the unvisited neighbour ``n`` reachable on the current charge that minimises
``tt(c, n) + rt(n) + wt(n) + ett(n)``: travel time, time to recharge to full at ``n``, pad wait
at ``n`` at the arrival time, and the straight-line distance from ``n`` to the destination
divided by the commanded speed. There it stops, waits, charges to full, and repeats. With no
candidate the composition is unsuccessful.

No revisits: a node once stopped at (or the source) is never a candidate again. This rule is
this project's own, not the seed's: the printed Algorithm 1 picks the best neighbour with no
visited set, and its text argues that the time-to-go term makes the walk converge.
:mod:`skyroute.planners.los_literal` is Algorithm 1 as printed, with only a guard that stops
a walk that cycles. The rule guarantees termination, but the walk can strand itself, with
every reachable neighbour already visited, on a request another planner serves; the
experiment reports how often.

Note that the score adds the recharge time of the next hop but only the *flight* time of
the rest (``ett``), so it prefers short hops whose recharge is short;
:mod:`skyroute.planners.los_recharge_aware` also counts the recharging the rest needs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

from scipy.sparse.csgraph import dijkstra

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
from skyroute.planners.base import timed_planner


@timed_planner
@dataclass
class LosPlanner:
    """The LOS heuristic; see the module docstring."""

    name: str = "los"
    revisits: ClassVar[bool] = False
    """Whether a node already stopped at may be chosen again (False: this project's rule)."""

    def time_to_go_s(self, ctx: Context, request: Request, n: int, dst: int, t_s: float) -> float:
        """Algorithm 1's ``ett(n)``: straight-line distance to go over the commanded speed [s].

        ``request`` and ``t_s`` (the arrival time at ``n``) are unused here; variants that
        price the rest of the trip use them.
        """
        return ctx.network.straight_line_m(n, dst) / ctx.drone.cruise_speed_mps

    def plan(self, ctx: Context, request: Request) -> Plan:
        """Plan a request with Algorithm 1."""
        net, drone = ctx.network, ctx.drone
        src, dst = validate_request(request, net, drone)
        # Shortest paths by length towards the destination: next hop of every node.
        _, pred = dijkstra(
            net.matrix(net.length_m).T, directed=True, indices=dst, return_predecessors=True
        )
        full = drone.charging.full_soc
        mass = drone.empty_mass_kg + request.payload_kg
        route = [src]
        stops: dict[int, float] = {}
        visited = {src}
        moves: set[tuple[int, int]] = set()
        c, t = src, float(request.release_s)
        if self.revisits and pred[src] < 0 and src != dst:  # it would walk until the guard
            reason = f"no route: no path links {net.ids[src]} to {net.ids[dst]}"
            return unsuccessful(request, self.name, reason)
        while True:
            if pred[c] >= 0:
                tail = [c]
                while tail[-1] != dst:
                    tail.append(int(pred[tail[-1]]))
                candidate = evaluate(ctx, request, route + tail[1:], stops, planner=self.name)
                if candidate.delivered:
                    return candidate
            best: tuple[float, int, float] | None = None
            seg = net.out_segments(c)
            for k in range(seg.start, seg.stop):
                n = int(net.segments.dst[k])
                if (n in visited and not self.revisits) or net.pads[n] < 1:
                    continue
                cost = leg_cost(ctx, request.payload_kg, t, k, True, True)
                if cost is None:
                    continue
                tt, e = cost
                soc = (1.0 if c == src else full) - e / drone.capacity_j
                if soc < drone.reserve_fraction - SOC_TOLERANCE:
                    continue
                if n == dst:
                    score = tt
                else:
                    stop = make_stop(ctx, n, t + tt, soc, full, mass)
                    if isinstance(stop, str):
                        continue
                    ett = self.time_to_go_s(ctx, request, n, dst, t + tt)
                    score = tt + stop.charge_s + stop.wait_s + ett
                if best is None or score < best[0] or (score == best[0] and n < best[1]):
                    best = (score, n, tt)
            if best is None:
                reason = (
                    f"no route: no unvisited neighbour of {net.ids[c]} is reachable on the battery"
                )
                return unsuccessful(request, self.name, reason)
            _, n, _ = best
            if (c, n) in moves:
                return unsuccessful(request, self.name, f"cycle: {_cycle(net.ids, route, n)}")
            moves.add((c, n))
            route.append(n)
            visited.add(n)
            if n == dst:
                return evaluate(ctx, request, route, stops, planner=self.name)
            stops[len(route) - 1] = full
            c = n
            t = _departure(ctx, request, route, stops)
            if not math.isfinite(t):
                return unsuccessful(request, self.name, f"no pad at {net.ids[n]}")


def _cycle(ids: Sequence[str], route: list[int], n: int) -> str:
    """Why a walk about to fly a segment it already flew from a stop is stopped, as text."""
    walk = " -> ".join(ids[v] for v in route)
    return f"the walk {walk} would fly {ids[route[-1]]} -> {ids[n]} a second time"


def _departure(ctx: Context, request: Request, route: list[int], stops: dict[int, float]) -> float:
    """Departure time from the last node of a route prefix that ends with a stop."""
    net = ctx.network
    # Evaluate the prefix as if the last node were the destination, then add the stop there.
    prefix = Request(
        request.id, request.source, net.ids[route[-1]], request.release_s, request.payload_kg
    )
    inner = {p: s for p, s in stops.items() if p < len(route) - 1}
    plan = evaluate(ctx, prefix, route, inner)
    if not plan.delivered:
        return math.inf
    last = plan.flights[-1]
    mass = ctx.drone.empty_mass_kg + request.payload_kg
    stop = make_stop(ctx, route[-1], last.arrive_s, last.soc_after, stops[len(route) - 1], mass)
    return math.inf if isinstance(stop, str) else stop.depart_s
