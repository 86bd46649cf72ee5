"""Network potentials for the safe-interval search's A* key, in a constant wind.

The safe-interval search (:mod:`skyroute.planners._airspace_search`) plans the same flights as
the search without bookings, only with more waits: booked flights remove departure times,
pads add waits, and every wait is non-negative. So every lower bound on the remaining time of
the search without bookings (``docs/optimal.md``, "The A* bound" and "Charging to full")
bounds it here too, and the exact potentials of the compiled engine
(:mod:`skyroute.planners._potentials`, backward Dijkstra searches over the whole network's
prices) replace the straight line, which on a large network undercounts the detours of every
walk and the stops of long trips:

* ``blind``: the least flight time and least energy (with the landing) from every station to
  the destination, ignoring the battery, priced as the straight-line bound prices its line
  (plus the charging of the energy short of the reserve; with charging to full, at least to
  full from the current charge);
* with charging to full, also the key of the compiled search specialised to it
  (:func:`skyroute.planners._full_numba._key`: ``B``, the battery count ``N``).

The key is the largest of these and the straight-line key, so it never overestimates. A
window label's charge grows at most at the fastest charging rate, so each of these keys is
least at the window's start, as the straight-line one is. Only in a constant wind: under a
wind series the prices change along a walk.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from skyroute.model.drones import DroneSpec
from skyroute.model.evaluate import SOC_TOLERANCE, Context
from skyroute.model.request import Request
from skyroute.planners._bounds import Bounds, Charging, search_key
from skyroute.planners._exactness import wind_is_constant
from skyroute.planners._full_numba import _key as full_key
from skyroute.planners._potentials import (
    SHRINK,
    backward_dijkstra,
    reversed_prices,
    stop_potentials,
)

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class NetworkKeys:
    """Exact potentials towards one destination (see the module docstring).

    Attributes
    ----------
    drone
        The drone.
    blind
        Battery-blind least flight time [s] and energy (fraction of the battery, landing
        included) per station.
    full_first
        Charging to full: a stop charges at least to full from the current charge.
    stop
        Charging to full: per station the potentials ``P_*`` of
        :mod:`skyroute.planners._full_numba`, else None.
    consts
        The constants ``C_*`` of that key (or None).
    """

    drone: DroneSpec
    blind: Bounds
    full_first: bool
    stop: FloatArray | None
    consts: FloatArray | None

    def key(self, node: int, t0: float, s0: float, landed: bool) -> float:
        """``t0`` plus a lower bound on the rest of the trip from ``node`` with charge ``s0``
        at ``t0`` [s]."""
        best = search_key(self.blind, self.drone, node, t0, s0, landed, self.full_first)
        if self.stop is not None and self.consts is not None:
            best = max(best, float(full_key.py_func(node, t0, s0, landed, self.consts, self.stop)))
        return best


def network_keys(
    ctx: Context, request: Request, dst: int, charging: Charging
) -> NetworkKeys | None:
    """The potentials of one request's search, or None when the wind is not constant."""
    if not wind_is_constant(ctx.wind):
        return None
    net, drone = ctx.network, ctx.drone
    prices = reversed_prices(ctx, request)
    n = net.n_stations
    everywhere = np.ones(n, dtype=np.uint8)
    time = np.full(n, np.inf)
    time[dst] = 0.0
    backward_dijkstra(prices.in_ptr, prices.src_in, prices.time_in, time, everywhere, np.inf)
    energy = np.full(n, np.inf)
    energy[dst] = 0.0
    backward_dijkstra(prices.in_ptr, prices.src_in, prices.energy_in, energy, everywhere, np.inf)
    energy_soc = (energy + drone.landing_j) / drone.capacity_j * SHRINK
    energy_soc[dst] = 0.0
    blind = Bounds(time_s=time * SHRINK, energy_soc=energy_soc)
    if charging != "full":
        return NetworkKeys(drone, blind, False, None, None)
    pot = stop_potentials(ctx, request, dst, prices)
    ch = drone.charging
    consts = np.array(
        [
            drone.capacity_j,
            drone.reserve_fraction,
            drone.takeoff_j,
            drone.landing_j,
            ch.full_soc,
            ch.min_seconds_per_soc,
            SOC_TOLERANCE,
        ]
    )
    stop = np.column_stack(
        [
            pot.time_s,
            pot.energy_soc,
            pot.charge_s,
            pot.batteries.astype(np.float64),
            pot.first_battery_j,
        ]
    )
    return NetworkKeys(drone, blind, True, stop, consts)
