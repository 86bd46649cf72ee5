"""Planners behind one interface, and the registry that names them.

=====================  ===============================================================
name                   meaning (README.md, "Planners")
=====================  ===============================================================
``los``                the seed's line-of-sight heuristic (Algorithm 1)
``dijkstra``           static time weights, Dijkstra; stop and charge at every node
``floyd_warshall``     the same weights, Floyd-Warshall (all pairs, cached per weight set)
``bellman_ford``       the same weights, Bellman-Ford
``energy_bellman_ford``  segment energy as weight, Bellman-Ford
``exhaustive``         Yen's k shortest loopless paths, best stops along each
``optimal``            exact minimum delivery time over all walks and stop decisions
``los_recharge_aware``   Algorithm 1 with a time to go that counts recharging (not the seed's)
``los_literal``        Algorithm 1 as printed (revisits allowed), stopped if it cycles
=====================  ===============================================================

Every planner returns plans built by the model's one evaluator. May import:
:mod:`skyroute.model` and :mod:`skyroute.errors`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from skyroute.errors import PlannerNotFound
from skyroute.planners.base import Planner
from skyroute.planners.exhaustive import ExhaustivePlanner
from skyroute.planners.flagships import StaticWeightPlanner
from skyroute.planners.los import LosPlanner
from skyroute.planners.los_literal import LosLiteralPlanner
from skyroute.planners.los_recharge_aware import LosRechargeAwarePlanner
from skyroute.planners.optimal import OptimalPlanner

ALL_PAIRS_PLANNERS = ("floyd_warshall",)
"""Planners whose work grows with all pairs of stations (O(n^3) for Floyd-Warshall)."""


def _registry() -> dict[str, Callable[..., Planner]]:
    entries: dict[str, Callable[..., Planner]] = {
        "los": LosPlanner,
        "dijkstra": lambda: StaticWeightPlanner("dijkstra"),
        "floyd_warshall": lambda: StaticWeightPlanner("floyd_warshall"),
        "bellman_ford": lambda: StaticWeightPlanner("bellman_ford"),
        "energy_bellman_ford": lambda: StaticWeightPlanner(
            "bellman_ford", "energy", "energy_bellman_ford"
        ),
        "exhaustive": ExhaustivePlanner,
    }
    entries["optimal"] = OptimalPlanner
    entries["los_recharge_aware"] = LosRechargeAwarePlanner
    entries["los_literal"] = LosLiteralPlanner
    return entries


def planner_names() -> list[str]:
    """Names of the registered planners: the seed's six in its order, then the others."""
    return list(_registry())


def get_planner(name: str, **options: Any) -> Planner:
    """A new planner by registered name.

    Parameters
    ----------
    name
        One of :func:`planner_names`.
    **options
        Passed to the planner (``k`` and ``literal`` for ``exhaustive``, ``charging`` for
        ``optimal``).

    Raises
    ------
    PlannerNotFound
        For an unknown name; the message lists the valid ones.
    """
    entries = _registry()
    if name not in entries:
        raise PlannerNotFound(name, list(entries))
    return entries[name](**options)


def warm_up() -> None:
    """Compile, or load from the on-disk cache, every compiled kernel the planners use."""
    from skyroute.planners import _exhaustive_numba, _optimal_numba

    _optimal_numba.warm_up()
    _exhaustive_numba.warm_up()


__all__ = ["ALL_PAIRS_PLANNERS", "Planner", "get_planner", "planner_names", "warm_up"]
