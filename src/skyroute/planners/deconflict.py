"""The seed's planners around booked flights: the same route and stops, later departures.

The seed's planners know nothing of other drones in the air. :class:`Deconflicted` keeps the
route and the stops a planner chooses against the pads (as in the seed) and then schedules
them around the booked flights: a ground delay at the source and holds on the pads at its
stops, the earliest schedule that meets no booked flight (the safe-interval search of
:mod:`skyroute.planners._airspace_search` restricted to that route). This is the project's
own extension, not part of the seed's algorithms.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from skyroute.model.evaluate import Context, airspace_conflict, evaluate
from skyroute.model.plan import Flight, Plan, Stop
from skyroute.model.request import Request
from skyroute.planners._airspace_search import AirspaceSearch
from skyroute.planners._bounds import SearchBudgetExceeded
from skyroute.planners.base import Planner, timed_planner

DEFAULT_BUDGET = 200_000
"""Label expansions allowed to schedule one route."""


def route_and_targets(ctx: Context, plan: Plan) -> tuple[list[int], dict[int, float]]:
    """Station indices of a plan's route and its stops' charge targets by route position."""
    net = ctx.network
    route = [net.index(plan.request.source)]
    targets: dict[int, float] = {}
    for leg in plan.legs:
        if isinstance(leg, Flight):
            route.append(net.index(leg.target))
        elif isinstance(leg, Stop):
            targets[len(route) - 1] = leg.soc_after
    return route, targets


def schedule(ctx: Context, request: Request, plan: Plan, name: str) -> Plan:
    """The earliest schedule of ``plan``'s route and stops that meets no booked flight."""
    route, targets = route_and_targets(ctx, plan)
    src, dst = route[0], route[-1]
    search = AirspaceSearch(ctx, request, src, dst, "full", route=route, targets=targets)
    try:
        goal = search.run(DEFAULT_BUDGET)
    except SearchBudgetExceeded as exc:
        return _failed(plan, name, f"{exc} while scheduling the route around booked flights")
    if goal is None:
        return _failed(
            plan, name, "airspace: no ground delay or hold on this route avoids the booked flights"
        )
    route_found, stops, departures = search.decisions(goal)
    return evaluate(ctx, request, route_found, stops, planner=name, departures=departures)


def _failed(plan: Plan, name: str, reason: str) -> Plan:
    return dataclasses.replace(
        plan,
        planner=name,
        status="unsuccessful",
        reason=reason,
        delivery_time_s=float("inf"),
        energy_j=float("inf"),
    )


@timed_planner
@dataclass
class Deconflicted:
    """A planner whose plans are rescheduled around booked flights (see the module docstring).

    Parameters
    ----------
    inner
        The planner choosing the route and the stops (against the pads only).
    """

    inner: Planner
    _ground: dict[int, tuple[Context, Context]] = field(default_factory=dict, repr=False)

    @property
    def name(self) -> str:
        """The inner planner's name."""
        return self.inner.name

    def plan(self, ctx: Context, request: Request) -> Plan:
        """Plan with the inner planner, then schedule the plan around the booked flights."""
        if not ctx.airspace_busy:
            return self.inner.plan(ctx, request)
        first = self.inner.plan(self.ground(ctx), request)
        if not first.delivered or not airspace_conflict(ctx, first.legs):
            return first
        return schedule(ctx, request, first, self.name)

    def ground(self, ctx: Context) -> Context:
        """``ctx`` without its booked flights (one per context, so its caches are kept)."""
        held = self._ground.get(id(ctx))
        if held is None or held[0] is not ctx:
            held = (ctx, ctx.with_calendar(ctx.pads))
            self._ground[id(ctx)] = held
        return held[1]
