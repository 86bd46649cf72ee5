"""LOS with a recharge-aware time to go (a variant of Algorithm 1, not the seed's).

Algorithm 1 (:mod:`skyroute.planners.los`) scores a candidate hop ``n`` by
``tt(c, n) + rt(n) + wt(n) + ett(n)``: the recharge time of the hop is counted, but the time
to go ``ett(n)`` is only the straight-line *flight* time to the destination. A long hop that
empties the battery pays its full recharge, while a short hop leaves the recharging of the
rest of the trip uncounted, so the heuristic prefers short hops. This variant keeps every
rule of Algorithm 1 and adds to ``ett(n)`` the time to recharge the energy that the
straight line from ``n`` to the destination needs beyond one full battery:

    ett'(n) = d / v + charge time of max(0, E(d) + take-off + landing - usable battery)

with ``E(d)`` the cruise energy of the straight line in the wind at the arrival time at
``n`` and under this payload, charged in whole batteries by the drone's charging model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from skyroute.model.evaluate import Context
from skyroute.model.levels import compass_heading_deg, profile_climb_m, sector_of
from skyroute.model.pricing import price_segments
from skyroute.model.request import Request
from skyroute.planners.los import LosPlanner


@dataclass
class LosRechargeAwarePlanner(LosPlanner):
    """Algorithm 1 with ``ett`` counting the recharging the rest of the trip needs."""

    name: str = "los_recharge_aware"

    def time_to_go_s(self, ctx: Context, request: Request, n: int, dst: int, t_s: float) -> float:
        """Straight-line flight time to go plus the recharge time it needs [s]."""
        return super().time_to_go_s(ctx, request, n, dst, t_s) + recharge_to_go_s(
            ctx, request.payload_kg, n, dst, t_s
        )


def recharge_to_go_s(ctx: Context, payload_kg: float, n: int, dst: int, t_s: float) -> float:
    """Charging time the straight line ``n`` -> ``dst`` needs beyond one full battery [s].

    Its climb is the net climb between the rooftops, or on a network with flight levels the
    gain of the profile at its heading sector's level (:mod:`skyroute.model.levels`), as a
    segment along it would be priced.

    Parameters
    ----------
    ctx
        Network, drone and wind.
    payload_kg
        Payload [kg].
    n, dst
        Station indices (from, to).
    t_s
        Departure time from ``n``, for the wind in force [s].
    """
    net, drone = ctx.network, ctx.drone
    d = net.straight_line_m(n, dst)
    if d <= 0:
        return 0.0
    heading = math.atan2(float(net.y[dst] - net.y[n]), float(net.x[dst] - net.x[n]))
    speed, from_deg = ctx.wind.at(t_s)
    climb = float(net.altitude_m[dst] - net.altitude_m[n])
    if net.levels is not None:  # the straight line flown at its heading sector's level
        level = int(sector_of(compass_heading_deg(np.array([heading])), net.levels.levels.count)[0])
        climb = float(
            profile_climb_m(
                net.altitude_m[n : n + 1],
                net.altitude_m[dst : dst + 1],
                np.array([net.levels.altitude_m(level)]),
            )[0]
        )
    args = (np.array([d]), np.array([heading]), np.array([climb]), payload_kg)
    price = price_segments(drone, *args, speed, from_deg)
    if not bool(price.feasible[0]):  # the wind forbids the straight line: price it in still air
        price = price_segments(drone, *args, 0.0, 0.0)
    need = float(price.energy_j[0]) + drone.takeoff_j + drone.landing_j
    charging = drone.charging
    full = charging.full_soc
    per_battery = drone.capacity_j * (full - drone.reserve_fraction)
    deficit = need - per_battery
    if deficit <= 0 or per_battery <= 0:
        return 0.0
    whole, rest = divmod(deficit, per_battery)
    total = whole * charging.charge_time_s(drone.reserve_fraction, full)
    if rest > 0:
        total += charging.charge_time_s(full - rest / drone.capacity_j, full)
    return float(total)
