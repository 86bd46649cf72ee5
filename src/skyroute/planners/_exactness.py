"""When the exact planner's optimality argument covers the plan it returns.

This covers the searches without booked flights in a constant wind; under a changing wind or
around booked flights ``optimal`` runs the safe-interval search, which proves its own plans
(docs/optimal.md). Their proof assumes waits that cost nothing.

* Under a wind that changes over time with hovering waits (the one case the safe-interval
  search does not take), the reference search prices each leg at its label's earliest
  departure: its plan is not proven optimal, and when it finds none, infeasibility is not
  proven either.
* With hovering waits the search ignores the energy a wait drains, which only makes trips
  easier: its answer is a lower bound on the true optimum. A plan whose evaluated arrival
  equals the search's arrival is therefore optimal; a plan the waits slowed, or one the
  evaluator rejects, is not proven. No walk found means none exists.
"""

from __future__ import annotations

from skyroute.model.evaluate import Context
from skyroute.model.plan import Plan
from skyroute.model.wind import ConstantWind, Wind, WindSeries

ARRIVAL_TOLERANCE_S = 1e-6
"""Slack between the evaluated arrival and the search's arrival [s]."""


def wind_is_constant(wind: Wind) -> bool:
    """True for a constant wind, or a series whose every row has the same speed and direction."""
    if isinstance(wind, ConstantWind):
        return True
    if isinstance(wind, WindSeries):
        return len(set(zip(wind.speeds_mps, wind.from_degs, strict=True))) == 1
    return False


def proven_optimal(ctx: Context, plan: Plan | None, search_arrival_s: float | None) -> bool:
    """Whether the exact search's argument proves ``plan`` optimal (or infeasibility).

    Parameters
    ----------
    ctx
        The context planned in.
    plan
        The evaluated plan of the search's route and stops; None when the search found none.
    search_arrival_s
        The arrival time the search proved for that route [s] (None with ``plan``).
    """
    if not wind_is_constant(ctx.wind):
        return False
    if plan is None:
        return True
    if not plan.delivered or search_arrival_s is None:
        return False
    if not ctx.hover_while_waiting:
        return True
    return plan.arrival_s <= search_arrival_s + ARRIVAL_TOLERANCE_S
