"""The safe-interval search's A* key: the straight line, and network potentials in a constant
wind.

The safe-interval search (:mod:`skyroute.planners._airspace_search`) plans the same flights as
the search without bookings, only with more waits: booked flights remove departure times,
pads add waits, and every wait is non-negative. So every lower bound on the remaining time of
the search without bookings (``docs/optimal.md``, "The A* bound" and "Charging to full")
bounds it here too. In a constant wind the exact potentials of the compiled engine
(:mod:`skyroute.planners._potentials`, backward Dijkstra searches over the whole network's
prices) join the straight line, which on a large network undercounts the detours of every
walk and the stops of long trips:

* the least flight time and least energy (with the landing) to the destination: the larger
  of the straight-line bound and the battery-blind network one, each a lower bound, so their
  maximum is one; the key adds the charging of the energy short of the reserve (with charging
  to full, at least to full from the current charge);
* with charging to full, also the key of the compiled search specialised to it
  (:func:`skyroute.planners._full_numba._key`, the same formula on Python floats: ``B`` and
  the battery count ``N``); the key is the larger of the two.

A window label's charge grows at most at the fastest charging rate, so each key is least at
the window's start. Under a wind series only the straight line is used (the prices change
along a walk).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from skyroute.model.drones import DroneSpec
from skyroute.model.evaluate import SOC_TOLERANCE, Context
from skyroute.model.request import Request
from skyroute.planners._bounds import Bounds, Charging
from skyroute.planners._exactness import wind_is_constant
from skyroute.planners._potentials import (
    SHRINK,
    backward_dijkstra,
    reversed_prices,
    stop_potentials,
)


@dataclass(frozen=True, slots=True)
class StopKey:
    """Per station the potentials of the search specialised to charging to full (lists of
    floats, see :class:`skyroute.planners._potentials.StopPotentials`)."""

    time_s: list[float]
    energy_soc: list[float]
    charge_s: list[float]
    batteries: list[float]
    first_battery_j: list[float]


@dataclass(frozen=True, slots=True)
class SearchKey:
    """The key of one request's search (see the module docstring).

    Attributes
    ----------
    time_s
        Per station a lower bound on the flight time to the destination [s].
    energy_soc
        Per station a lower bound on the energy to the destination with its landing, as a
        fraction of the battery (0 at the destination).
    full_first
        A stop charges at least to full from the current charge (charging to full, free
        routing).
    stop
        Charging to full in a constant wind: the potentials of ``B`` and ``N``, else None.
    """

    drone: DroneSpec
    time_s: list[float]
    energy_soc: list[float]
    full_first: bool
    stop: StopKey | None = None
    _c: tuple[float, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        d, ch = self.drone, self.drone.charging
        cap = d.capacity_j
        consts = (d.reserve_fraction, d.takeoff_j / cap, d.landing_j / cap, ch.full_soc,
                  ch.min_seconds_per_soc, cap, (d.takeoff_j + d.landing_j) / cap)
        object.__setattr__(self, "_c", consts)

    def __call__(self, node: int, t0: float, s0: float, landed: bool) -> float:
        """``t0`` plus a lower bound on the rest of the trip from ``node`` with charge ``s0``
        at ``t0`` [s]."""
        reserve, takeoff, landing, full_soc, sec_per_soc, cap, cycle = self._c
        tk = takeoff if landed else 0.0
        # as skyroute.planners._bounds.search_key
        short = self.energy_soc[node] + tk - (s0 - reserve)
        if short > 0 and self.full_first:
            short = max(short, full_soc - s0)
        key = t0 + self.time_s[node] + (short * sec_per_soc if short > 0 else 0.0)
        stop = self.stop
        if stop is None:
            return key
        # as skyroute.planners._full_numba._key
        direct = math.inf
        if s0 - tk - stop.energy_soc[node] >= reserve - SOC_TOLERANCE:
            direct = stop.time_s[node]
        via_b = sec_per_soc * (full_soc - s0 + tk + landing) + stop.charge_s[node]
        if s0 - tk <= full_soc - takeoff:
            more = stop.batteries[node] - 2.0
            if (s0 - reserve + SOC_TOLERANCE - tk) * cap < stop.first_battery_j[node] * (
                1.0 - 1e-9
            ):
                more += 1.0
            if more > 0.0:
                via_b += sec_per_soc * cycle * more
        bound = direct if direct < via_b else via_b
        return key if key > t0 + bound else t0 + bound


def search_key_of(
    ctx: Context, request: Request, dst: int, charging: Charging, line: Bounds, free: bool
) -> SearchKey:
    """The key of one request's search.

    Parameters
    ----------
    ctx, request, dst
        What is planned.
    charging
        ``"full"`` or ``"partial"``.
    line
        The straight-line bounds.
    free
        True when every walk is searched (False: a fixed route, straight line only).
    """
    drone = ctx.drone
    full_first = charging == "full" and free
    if not free or not wind_is_constant(ctx.wind):
        return SearchKey(drone, line.time_s.tolist(), line.energy_soc.tolist(), full_first)
    prices = reversed_prices(ctx, request)
    n = ctx.network.n_stations
    everywhere = np.ones(n, dtype=np.uint8)
    time = np.full(n, np.inf)
    time[dst] = 0.0
    backward_dijkstra(prices.in_ptr, prices.src_in, prices.time_in, time, everywhere, np.inf)
    energy = np.full(n, np.inf)
    energy[dst] = 0.0
    backward_dijkstra(prices.in_ptr, prices.src_in, prices.energy_in, energy, everywhere, np.inf)
    energy_soc = (energy + drone.landing_j) / drone.capacity_j * SHRINK
    energy_soc[dst] = 0.0
    time_s = np.maximum(line.time_s, time * SHRINK)
    energy_soc = np.maximum(line.energy_soc, energy_soc)
    stop = None
    if charging == "full":
        pot = stop_potentials(ctx, request, dst, prices)
        stop = StopKey(
            pot.time_s.tolist(),
            pot.energy_soc.tolist(),
            pot.charge_s.tolist(),
            pot.batteries.astype(np.float64).tolist(),
            pot.first_battery_j.tolist(),
        )
    return SearchKey(drone, time_s.tolist(), energy_soc.tolist(), full_first, stop)
