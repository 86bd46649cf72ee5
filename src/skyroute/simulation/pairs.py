"""Figure 3(c)'s controlled comparison: two routes alike in all but the wind.

The seed's Figure 3(c) compares two paths of the same distance whose energy differs because
one flies farther against the global wind (paraphrased from "Experiments and Results",
*Relative Wind Effect on Energy Consumption*). To isolate the wind, a pair here is one
request delivered by two planners over different routes whose flown distances are within
:data:`PAIR_DISTANCE_TOLERANCE` of each other, with the same number of stops (within
:data:`PAIR_STOP_TOLERANCE`), and whose mean absolute relative winds differ by at least
:data:`PAIR_MIN_WIND_GAP_DEG`. The wind of a route is the length-weighted mean of its legs'
absolute relative wind (:attr:`~skyroute.model.plan.Plan.mean_abs_relative_wind_deg`, 0
tailwind, 180 headwind): the circular mean of the signed relative wind is the same for
every route between two stations in one wind.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from skyroute.model.plan import Plan

PAIR_DISTANCE_TOLERANCE = 0.05
"""Largest difference of the two routes' flown distances, as a fraction of the longer."""

PAIR_STOP_TOLERANCE = 0
"""Largest difference of the two routes' numbers of stops."""

PAIR_MIN_WIND_GAP_DEG = 5.0
"""Smallest difference of the two routes' mean absolute relative winds [deg]."""


@dataclass(frozen=True, slots=True)
class WindPair:
    """Two plans of one request that differ in wind only (within the tolerances).

    ``head`` is the plan whose legs face the wind more (the larger mean absolute relative
    wind), ``tail`` the other.
    """

    head: Plan
    tail: Plan

    @property
    def wind_gap_deg(self) -> float:
        """Difference of the mean absolute relative winds [deg] (>= 0)."""
        return self.head.mean_abs_relative_wind_deg - self.tail.mean_abs_relative_wind_deg

    @property
    def length_gap(self) -> float:
        """Difference of the flown distances as a fraction of the longer."""
        a, b = self.head.flown_m, self.tail.flown_m
        return abs(a - b) / max(a, b) if max(a, b) > 0 else math.inf

    @property
    def head_costs_more(self) -> bool:
        """True if the plan facing the wind more uses more energy (the seed's Fig. 3(c))."""
        return self.head.energy_j > self.tail.energy_j


def _pair(a: Plan, b: Plan) -> WindPair | None:
    """The two plans as a :class:`WindPair`, or None if they are not an isolated pair."""
    if not (a.delivered and b.delivered) or a.route == b.route:
        return None
    wa, wb = a.mean_abs_relative_wind_deg, b.mean_abs_relative_wind_deg
    if not (math.isfinite(wa) and math.isfinite(wb)):
        return None
    pair = WindPair(a, b) if wa >= wb else WindPair(b, a)
    if (
        pair.length_gap > PAIR_DISTANCE_TOLERANCE
        or abs(a.n_stops - b.n_stops) > PAIR_STOP_TOLERANCE
        or pair.wind_gap_deg < PAIR_MIN_WIND_GAP_DEG
    ):
        return None
    return pair


def isolated_pairs(plans: Mapping[str, Sequence[Plan]]) -> list[WindPair]:
    """Every isolated pair, at most one per request and pair of distinct routes.

    In planner order, then request order; a request whose two routes were already paired by
    earlier planners is not counted again.
    """
    names = list(plans)
    seen: set[tuple[str, tuple[str, ...], tuple[str, ...]]] = set()
    out = []
    for x in range(len(names)):
        for y in range(x + 1, len(names)):
            for a, b in zip(plans[names[x]], plans[names[y]], strict=True):
                pair = _pair(a, b)
                if pair is None:
                    continue
                r1, r2 = sorted((a.route, b.route))
                key = (a.request.id, r1, r2)
                if key in seen:
                    continue
                seen.add(key)
                out.append(pair)
    return out


def pick_pair(pairs: Sequence[WindPair]) -> WindPair | None:
    """The pair with the largest wind gap (ties: closer lengths, then the earlier one)."""
    best: WindPair | None = None
    for p in pairs:
        if best is None or (p.wind_gap_deg, -p.length_gap) > (best.wind_gap_deg, -best.length_gap):
            best = p
    return best
