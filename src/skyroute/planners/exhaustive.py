"""Top-k search: Yen's k shortest loopless paths by length, best stops along each.

Yen's algorithm (scipy.sparse.csgraph.yen) lists the k shortest loopless paths by flown
length over the segments a full battery can fly; along each fixed path the stops are chosen
optimally (charge-to-full at a stop, fly through otherwise) by a Pareto label search over
(time, state of charge, landed); the fastest delivered plan is kept (the seed uses k = 100).

Requests with the same endpoints, payload and wind state share one Yen search (memoised in
the context, see :func:`_paths`). Under a constant wind with linear charging and landed waits
(the experiment's case) the stop choice of all paths runs compiled in one call
(:mod:`skyroute.planners._exhaustive_numba`) and only the chosen path is evaluated; it makes
the choice of the Python search below, which evaluates every path, bit for bit.

``literal=True`` is the seed's top-k read literally: Yen over every segment, so a path may
contain a segment no battery can fly; such a path is an unsuccessful composition, and the
request is unsuccessful when all k are (the Python search runs: the compiled choice assumes
flyable segments).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse.csgraph import yen

from skyroute.model.charging import LinearCharging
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
from skyroute.model.wind import ConstantWind
from skyroute.planners import _exhaustive_numba as _kernels
from skyroute.planners._pad_kernels import flatten
from skyroute.planners.base import IntArray, flyable, timed_planner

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
    nodes, ptr = _yen(ctx, weights, src, dst, k)
    return [[int(v) for v in nodes[ptr[i] : ptr[i + 1]]] for i in range(len(ptr) - 1)]


def _yen(
    ctx: Context, weights: NDArray[np.float64], src: int, dst: int, k: int
) -> tuple[IntArray, IntArray]:
    """:func:`k_shortest_paths` as flat arrays: path ``i`` is ``nodes[ptr[i]:ptr[i + 1]]``."""
    mat = ctx.network.matrix(weights)
    _, pred = yen(mat, src, dst, k, directed=True, return_predecessors=True)
    return _kernels.paths_from_predecessors(np.asarray(pred, dtype=np.int64), src, dst)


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
        src, dst = validate_request(request, ctx.network, ctx.drone)
        nodes, ptr = _paths(ctx, request, src, dst, self.k, self.literal)
        n_paths = len(ptr) - 1
        if not n_paths:
            return unsuccessful(
                request, self.name, "no route: no path of flyable segments reaches the destination"
            )
        best: Plan | None = None
        chosen = None if self.literal else _compiled_choice(ctx, request, nodes, ptr)
        if chosen is not None and chosen[0] >= 0:
            index, taken = chosen
            best = self._evaluate(ctx, request, nodes[ptr[index] : ptr[index + 1]], taken)
        if chosen is None or (best is not None and not best.delivered):
            best = None  # the Python search: every path's stops, every path evaluated
            for i in range(n_paths):
                path = nodes[ptr[i] : ptr[i + 1]]
                stops = best_stops(ctx, request, [int(v) for v in path])
                if stops is None:
                    continue
                plan = self._evaluate(ctx, request, path, stops)
                if plan.delivered and (best is None or plan.delivery_time_s < best.delivery_time_s):
                    best = plan
        if best is None:
            return unsuccessful(
                request,
                self.name,
                f"no route: none of the {n_paths} shortest paths can be flown with any "
                "choice of stops (battery or pads)",
            )
        return best

    def _evaluate(
        self, ctx: Context, request: Request, path: IntArray, stops: Sequence[int]
    ) -> Plan:
        full = ctx.drone.charging.full_soc
        route = [int(v) for v in path]
        return evaluate(ctx, request, route, dict.fromkeys(stops, full), planner=self.name)


def _paths(
    ctx: Context, request: Request, src: int, dst: int, k: int, literal: bool = False
) -> tuple[IntArray, IntArray]:
    """Yen's paths of a request as flat arrays (path ``i``: ``nodes[ptr[i]:ptr[i + 1]]``).

    Memoised in the context: with the network, drone and wind of the context fixed, the
    segments Yen may use (those a full battery flies, :func:`flyable`; every segment when
    ``literal``) depend only on the payload and the wind state at the release time, so
    requests with the same endpoints, payload and wind state share one search.
    """
    key = ("exhaustive-paths", k, literal, src, dst, float(request.payload_kg),
           ctx.wind.state_at(request.release_s))

    def compute() -> tuple[IntArray, IntArray]:
        if literal:
            return _yen(ctx, ctx.network.length_m, src, dst, k)
        ok = flyable(ctx, request.payload_kg, request.release_s)
        return _yen(ctx, np.where(ok, ctx.network.length_m, np.inf), src, dst, k)

    found: tuple[IntArray, IntArray] = ctx.memo(key, compute)
    return found


def _compiled_choice(
    ctx: Context, request: Request, nodes: IntArray, ptr: IntArray
) -> tuple[int, list[int]] | None:
    """The compiled stop choice over every path: ``(path index or -1, stop positions)``.

    ``None`` where the compiled search does not apply (a wind that changes, non-linear
    charging, a hovering wait); the Python search then runs.
    """
    drone = ctx.drone
    if (
        not isinstance(ctx.wind, ConstantWind)
        or not isinstance(drone.charging, LinearCharging)
        or ctx.hover_while_waiting
    ):
        return None
    prices = ctx.prices(request.payload_kg, request.release_s)
    seg = ctx.network.segments
    consts = np.array(
        [
            float(request.release_s),
            drone.takeoff_j,
            drone.landing_j,
            drone.capacity_j,
            drone.reserve_fraction,
            drone.charging.full_soc,
            drone.charging.full_charge_s,
            SOC_TOLERANCE,
        ]
    )
    pad_base, iv_ptr, iv_start, iv_end = flatten(ctx.pads)
    pool = 4096
    while True:
        index, taken = _kernels.best_path(
            nodes, ptr, seg.indptr, seg.dst, prices.time_s, prices.energy_j, prices.feasible,
            consts, pad_base, iv_ptr, iv_start, iv_end, pool,
        )
        if index != -2:
            return int(index), [int(p) for p in taken]
        pool *= 4
