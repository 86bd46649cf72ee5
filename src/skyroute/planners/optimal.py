"""``optimal``: the minimum-delivery-time plan over all walks and stop decisions.

A label-setting A* search over labels ``(node, time window, state of charge, landed)``
(SPEC section 6.5; the argument for exactness is in ``docs/optimal.md``).

* A *label* at node ``v`` says: the drone can leave ``v`` at any time ``tau`` in
  ``[t0, t1]`` with state of charge ``s0 + (tau - t0) / T`` (``T`` = seconds per unit SoC of a
  linear charger); ``t0 == t1`` for a single point. ``landed`` labels pay a take-off.
* Flying segment ``u -> v`` either flies through ``v`` (airborne label) or lands there. A
  landing at the destination is a goal; a landing elsewhere charges: with
  ``charging="full"`` to full at the earliest pad start that fits the whole charge; with
  ``charging="partial"`` any amount, one label per free pad interval (charging continuously
  from the earliest usable moment until the interval closes or the battery is full).
* Label A dominates B at the same node when everything B can do, A can do no later with at
  least as much charge and without an extra take-off. Dominated labels are dropped.
* Labels are expanded in order of ``t0`` + an admissible bound (straight-line flight time in
  the actual wind, plus the charging the straight-line energy still needs); the first goal
  expanded is optimal.

The search returns a route (a walk) and stop targets; the plan itself comes from the one
evaluator. Two engines: ``"python"``, the readable reference below, and ``"numba"``, the same
search compiled (:mod:`skyroute.planners._optimal_numba`), used by default when the wind is
constant.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from skyroute.errors import ValidationError
from skyroute.model.charging import ExponentialCharging, LinearCharging
from skyroute.model.evaluate import SOC_TOLERANCE, Context, evaluate, unsuccessful
from skyroute.model.plan import Plan
from skyroute.model.request import Request, validate_request
from skyroute.model.wind import ConstantWind
from skyroute.planners._airspace_search import AirspaceSearch
from skyroute.planners._bounds import (
    EPS_S,
    EPS_T,
    GAP_MARGIN_S,
    Bounds,
    Charging,
    SearchBudgetExceeded,
    lower_bounds,
    search_key,
)
from skyroute.planners._exactness import ARRIVAL_TOLERANCE_S, proven_optimal, wind_is_constant
from skyroute.planners.base import timed_planner
from skyroute.planners.batch import available_workers

FloatArray = NDArray[np.float64]
Engine = Literal["auto", "python", "numba"]


@dataclass(slots=True)
class _Label:
    node: int
    t0: float
    s0: float
    t1: float
    landed: bool
    parent: _Label | None
    seg: int  # segment flown to get here (-1 for the start)
    dt: float  # its flight time [s]
    stop: bool  # a charging stop was made here
    arrive: float  # stop labels: the arrival time the window assumes
    start: float  # stop labels: when charging starts
    soc_start: float  # stop labels: SoC when charging starts
    goal: bool = False
    dead: bool = False

    def soc_at(self, tau: float, rate: float) -> float:
        return self.s0 + (tau - self.t0) * rate if self.t1 > self.t0 else self.s0


def _dominates(a: _Label, b: _Label, rate: float) -> bool:
    """Can label ``a`` do everything ``b`` can, no later and with at least as much charge?"""
    if a.landed and not b.landed:
        return False
    if b.t0 < a.t0 - EPS_T:
        return False
    a_max = a.soc_at(a.t1, rate)
    b_max = b.soc_at(b.t1, rate)
    if b_max > a_max + EPS_S:
        return False
    if b.t0 <= a.t1:
        return b.s0 <= a.soc_at(b.t0, rate) + EPS_S
    return True


@dataclass(slots=True)
class _Search:
    ctx: Context
    request: Request
    src: int
    dst: int
    charging: Charging
    time_s: FloatArray
    energy_j: FloatArray
    bounds: Bounds
    constant_wind: bool = True
    budget: int = 0
    labels: dict[int, list[_Label]] = field(default_factory=dict)
    heap: list[tuple[float, int, _Label]] = field(default_factory=list)
    counter: int = 0

    @property
    def rate(self) -> float:
        return 1.0 / self.ctx.drone.charging.min_seconds_per_soc

    def key(self, lab: _Label) -> float:
        if lab.goal:
            return lab.t0
        return search_key(
            self.bounds,
            self.ctx.drone,
            lab.node,
            lab.t0,
            lab.s0,
            lab.landed,
            self.charging == "full",
        )

    def push(self, lab: _Label) -> None:
        key = self.key(lab)
        if not math.isfinite(key):
            return
        bucket = self.labels.setdefault(lab.node if not lab.goal else -1, [])
        rate = self.rate
        for other in bucket:
            if not other.dead and _dominates(other, lab, rate):
                return
        for other in bucket:
            if not other.dead and _dominates(lab, other, rate):
                other.dead = True
        bucket[:] = [o for o in bucket if not o.dead]
        bucket.append(lab)
        self.counter += 1
        heapq.heappush(self.heap, (key, self.counter, lab))

    def run(self, max_expansions: int | None = None) -> _Label | None:
        start = _Label(
            self.src,
            float(self.request.release_s),
            1.0,
            float(self.request.release_s),
            True,
            None,
            -1,
            0.0,
            False,
            math.nan,
            math.nan,
            math.nan,
        )
        self.push(start)
        while self.heap:
            _, _, lab = heapq.heappop(self.heap)
            if lab.dead:
                continue
            if lab.goal:
                return lab
            if max_expansions is not None:
                max_expansions -= 1
                if max_expansions < 0:
                    raise SearchBudgetExceeded(self.budget)
            self.expand(lab)
        return None

    def expand(self, lab: _Label) -> None:
        net, drone = self.ctx.network, self.ctx.drone
        cap, reserve, rate = drone.capacity_j, drone.reserve_fraction, self.rate
        seg = net.segments
        for k in range(int(seg.indptr[lab.node]), int(seg.indptr[lab.node + 1])):
            if self.constant_wind:
                dt, base = float(self.time_s[k]), float(self.energy_j[k])
            else:  # price the leg with the wind at the label's earliest departure
                dt, base, feasible, _ = self.ctx.segment(self.request.payload_kg, lab.t0, k)
                if not feasible:
                    continue
            if not math.isfinite(base):
                continue
            v = int(seg.dst[k])
            base += drone.takeoff_j if lab.landed else 0.0
            for lands in (False, True):
                if v == self.dst and not lands:
                    continue
                if lands and v != self.dst and net.pads[v] < 1:
                    continue
                e = (base + (drone.landing_j if lands else 0.0)) / cap
                # earliest departure in the window that arrives above the reserve
                short = reserve + e - lab.s0
                if short <= SOC_TOLERANCE:  # the evaluator's slack on the reserve
                    dep = lab.t0
                elif lab.t1 > lab.t0:
                    dep = lab.t0 + short / rate
                    if dep > lab.t1 + EPS_T:
                        continue
                    dep = min(dep, lab.t1)
                else:
                    continue
                a0 = dep + dt
                sa0 = lab.soc_at(dep, rate) - e
                a1 = lab.t1 + dt
                if v == self.dst:
                    self.push(
                        _Label(
                            v,
                            a0,
                            sa0,
                            a0,
                            True,
                            lab,
                            k,
                            dt,
                            False,
                            math.nan,
                            math.nan,
                            math.nan,
                            goal=True,
                        )
                    )
                elif not lands:
                    self.push(
                        _Label(
                            v, a0, sa0, a1, False, lab, k, dt, False, math.nan, math.nan, math.nan
                        )
                    )
                elif self.charging == "full":
                    self.stop_full(lab, k, dt, v, a0, sa0)
                else:
                    self.stop_partial(lab, k, dt, v, a0, a1, sa0)

    def stop_full(
        self, parent: _Label, k: int, dt: float, v: int, arrive: float, soc: float
    ) -> None:
        charging = self.ctx.drone.charging
        full = charging.full_soc
        duration = charging.charge_time_s(soc, full)
        start, pad = self.ctx.pads.earliest_start(v, arrive, duration)
        if pad < 0 and duration > 0:
            return
        if duration <= 0:
            start = arrive
        self.push(
            _Label(
                v,
                start + duration,
                full,
                start + duration,
                True,
                parent,
                k,
                dt,
                True,
                arrive,
                start,
                soc,
            )
        )

    def stop_partial(
        self, parent: _Label, k: int, dt: float, v: int, a0: float, a1: float, sa0: float
    ) -> None:
        """One label per free pad interval that can be used after arriving in ``[a0, a1]``."""
        pads = self.ctx.pads
        full = self.ctx.drone.charging.full_soc
        rate = self.rate
        gaps: list[tuple[float, float]] = []
        for pad in range(pads.pad_count(v)):
            starts, ends = pads.busy(v, pad)
            prev_end = -math.inf
            for s, e in zip(starts, ends, strict=True):
                if s > prev_end and s > a0:
                    gaps.append((prev_end, s))
                prev_end = e
            gaps.append((prev_end, math.inf))
        options = []
        for gs, ge in gaps:
            if ge <= a0:
                continue
            if max(a0, gs) <= a1:
                arrive = max(a0, gs)
                begin = arrive
            else:
                arrive, begin = a1, gs
            soc = sa0 + (arrive - a0) * rate
            end = min(ge - GAP_MARGIN_S, begin + (full - soc) / rate)
            if end < begin:
                continue
            options.append((begin, end, arrive, soc))
        options.sort()
        first_full = math.inf
        for begin, end, arrive, soc in options:
            if begin >= first_full:
                break
            self.push(_Label(v, begin, soc, end, True, parent, k, dt, True, arrive, begin, soc))
            if soc + (end - begin) * rate >= full - EPS_S:
                first_full = min(first_full, end)

    def route_and_stops(self, goal: _Label) -> tuple[list[int], dict[int, float]]:
        """Walk back from the goal, fixing the departure time of every label."""
        rate = self.rate
        chain: list[tuple[_Label, float]] = []
        lab: _Label | None = goal
        tau = goal.t0
        while lab is not None:
            chain.append((lab, tau))
            if lab.parent is None:
                break
            tau = (lab.arrive if lab.stop else tau) - lab.dt
            lab = lab.parent
        chain.reverse()
        route = [chain[0][0].node]
        stops: dict[int, float] = {}
        full = self.ctx.drone.charging.full_soc
        for lab, tau in chain[1:]:
            route.append(lab.node)
            if lab.stop:
                target = full if self.charging == "full" else min(lab.soc_at(tau, rate), full)
                stops[len(route) - 1] = target
        return route, stops


@timed_planner
@dataclass
class OptimalPlanner:
    """Exact minimum delivery time over all walks and stop decisions.

    Parameters
    ----------
    charging
        ``"full"``: every stop charges to full (the seed's policy); ``"partial"``: a stop
        charges only what the rest of the trip needs (requires linear charging).
    engine
        ``"numba"`` (compiled), ``"python"`` (reference) or ``"auto"`` (numba when the wind
        is constant and the charging curve is linear or exponential, else python).
    max_expansions
        Give up (unsuccessful, reason ``search budget``) after this many label expansions;
        None (default) searches until optimality is proven.
    threads
        Threads for the potentials of trips that need a stop on large networks (see
        ``docs/optimal.md``); None (default) uses every core this process may run on. The
        plan does not depend on it.
    """

    charging: Charging = "full"
    engine: Engine = "auto"
    max_expansions: int | None = None
    threads: int | None = None
    name: str = "optimal"

    def __post_init__(self) -> None:
        if self.charging not in ("full", "partial"):
            raise ValidationError(f"charging: got {self.charging!r}, expected 'full' or 'partial'")
        if self.engine not in ("auto", "python", "numba"):
            raise ValidationError(
                f"engine: got {self.engine!r}, expected 'auto', 'python' or 'numba'"
            )
        if self.max_expansions is not None and self.max_expansions < 1:
            raise ValidationError(
                f"max_expansions: got {self.max_expansions!r}, expected None or an integer >= 1"
            )
        if self.threads is not None and self.threads < 1:
            raise ValidationError(
                f"threads: got {self.threads!r}, expected None or an integer >= 1"
            )

    def plan(self, ctx: Context, request: Request) -> Plan:
        """Plan a request (see the module docstring)."""
        src, dst = validate_request(request, ctx.network, ctx.drone)
        if self.charging == "partial" and not isinstance(ctx.drone.charging, LinearCharging):
            raise ValidationError(
                "charging: 'partial' needs a linear charging model, got "
                f"{type(ctx.drone.charging).__name__}"
            )
        if ctx.airspace_busy or not (wind_is_constant(ctx.wind) or ctx.hover_while_waiting):
            return self._plan_around(ctx, request, src, dst)
        engine = self.engine
        if engine == "auto":
            compiled_curve = isinstance(ctx.drone.charging, LinearCharging | ExponentialCharging)
            engine = "numba" if isinstance(ctx.wind, ConstantWind) and compiled_curve else "python"
        try:
            if engine == "numba":
                from skyroute.planners import _optimal_numba

                threads = self.threads or available_workers()
                found = _optimal_numba.search(
                    ctx, request, src, dst, self.charging, self.max_expansions, threads
                )
            else:
                found = search_python(ctx, request, src, dst, self.charging, self.max_expansions)
        except SearchBudgetExceeded as exc:
            return self._failed(request, f"{exc}; no plan proven optimal", False)
        if found is None:
            return self._failed(
                request,
                "no route: no walk with any stops reaches the destination on this battery",
                proven_optimal(ctx, None, None),
            )
        route, stops, label_time = found
        plan = evaluate(ctx, request, route, stops, planner=self.name)
        plan.extra["label_arrival_s"] = label_time
        return dataclasses.replace(plan, proven_optimal=proven_optimal(ctx, plan, label_time))

    def _failed(self, request: Request, reason: str, proven: bool) -> Plan:
        failed = unsuccessful(request, self.name, reason)
        return dataclasses.replace(failed, proven_optimal=proven)

    def _plan_around(self, ctx: Context, request: Request, src: int, dst: int) -> Plan:
        """The safe-interval search: booked flights, a changing wind, waits on the ground."""
        search = AirspaceSearch(ctx, request, src, dst, self.charging)
        try:
            goal = search.run(self.max_expansions)
        except SearchBudgetExceeded as exc:
            return self._failed(request, f"{exc}; no plan proven optimal", False)
        if goal is None:  # the search is complete: nothing was left unexplored
            return self._failed(
                request,
                "no route: no walk with any stops and waits on the ground reaches the "
                "destination on this battery clear of booked flights",
                True,
            )
        route, stops, departures = search.decisions(goal)
        plan = evaluate(ctx, request, route, stops, planner=self.name, departures=departures)
        plan.extra["label_arrival_s"] = goal.t0
        proven = plan.delivered and plan.arrival_s <= goal.t0 + ARRIVAL_TOLERANCE_S
        return dataclasses.replace(plan, proven_optimal=proven)


def search_python(
    ctx: Context,
    request: Request,
    src: int,
    dst: int,
    charging: Charging,
    max_expansions: int | None = None,
) -> tuple[list[int], dict[int, float], float] | None:
    """The reference label-setting search; ``(route, stops, arrival time)`` or None."""
    prices = ctx.prices(request.payload_kg, request.release_s)
    search = _Search(
        ctx,
        request,
        src,
        dst,
        charging,
        prices.time_s,
        prices.energy_j,
        lower_bounds(ctx, request, dst),
        isinstance(ctx.wind, ConstantWind),
        max_expansions or 0,
    )
    goal = search.run(max_expansions)
    if goal is None:
        return None
    route, stops = search.route_and_stops(goal)
    return route, stops, goal.t0
