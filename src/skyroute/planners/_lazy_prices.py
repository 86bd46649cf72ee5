"""Compiled lazy segment pricing (Liu model) and battery-blind backward bounds.

Used by the general compiled engine of ``optimal`` (:mod:`skyroute.planners._optimal_numba`):
a segment is priced the first time the search or the backward bounds touch it, with the same
formulas as :func:`skyroute.model.pricing.price_segments` (the wind triangle and Liu power),
so that a short trip on a large network prices only the segments near it.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numba import njit

from skyroute.model.energy import GRAVITY_MPS2, LiuModel
from skyroute.model.evaluate import Context
from skyroute.model.request import Request
from skyroute.model.wind import toward_angle_rad


@njit(cache=True)
def price_segment(
    k: int,
    geo_len: np.ndarray,
    heading: np.ndarray,
    climb: np.ndarray,
    params: np.ndarray,
    time_s: np.ndarray,
    energy_j: np.ndarray,
    priced: np.ndarray,
) -> None:
    """Liu model with the wind triangle for segment ``k`` (same formulas as price_segments)."""
    (scale, policy, speed, wind, theta, c_h, c4, c5, mass, max_va, eta, g) = (
        params[0],
        params[1],
        params[2],
        params[3],
        params[4],
        params[5],
        params[6],
        params[7],
        params[8],
        params[9],
        params[10],
        params[11],
    )
    length = geo_len[k] * scale
    alpha = theta - heading[k]
    along = wind * math.cos(alpha)
    cross = wind * math.sin(alpha)
    ok = True
    if policy == 0.0:
        vg = speed
        va = math.sqrt(max(speed * speed - 2.0 * speed * along + wind * wind, 0.0))
    else:
        va = speed
        disc = speed * speed - cross * cross
        ok = disc > 0.0
        vg = along + math.sqrt(max(disc, 0.0))
        ok = ok and vg > 0.0
    if va > max_va:
        ok = False
    priced[k] = 1
    if not ok:
        time_s[k] = np.inf
        energy_j[k] = np.inf
        return
    weight = mass * g
    va2 = va * va
    thrust = math.sqrt((weight - c5 * va2) ** 2 + (c4 * va2) ** 2)
    power = c_h * thrust**1.5 + c4 * va2 * va
    t = length / vg
    time_s[k] = t
    energy_j[k] = power * t + mass * g * max(climb[k], 0.0) / eta


@njit(cache=True)
def backward_bounds(
    in_ptr: np.ndarray,
    in_order: np.ndarray,
    seg_src: np.ndarray,
    geo_len: np.ndarray,
    heading: np.ndarray,
    climb: np.ndarray,
    params: np.ndarray,
    time_s: np.ndarray,
    energy_j: np.ndarray,
    priced: np.ndarray,
    lazy: bool,
    dst: int,
    landing_j: float,
    cap: float,
    lb_t: np.ndarray,
    lb_e: np.ndarray,
) -> None:
    """Exact potentials: least flight time and least energy from every station to ``dst``.

    Two Dijkstra searches on the reversed segments, ignoring the battery (so both are lower
    bounds on any walk); the energy bound adds the landing and is a fraction of the battery.
    """
    n = lb_t.shape[0]
    for which in range(2):
        dist = np.full(n, np.inf)
        dist[dst] = 0.0
        heap = [(0.0, dst)]
        while len(heap) > 0:
            d, v = heapq.heappop(heap)
            if d > dist[v]:
                continue
            for idx in range(in_ptr[v], in_ptr[v + 1]):
                k = in_order[idx]
                if lazy and priced[k] == 0:
                    price_segment(k, geo_len, heading, climb, params, time_s, energy_j, priced)
                w = time_s[k] if which == 0 else energy_j[k]
                if not math.isfinite(w):
                    continue
                u = seg_src[k]
                nd = d + w
                if nd < dist[u]:
                    dist[u] = nd
                    heapq.heappush(heap, (nd, u))
        if which == 0:
            lb_t[:] = dist * (1.0 - 1e-9)
        else:
            lb_e[:] = (dist + landing_j) / cap * (1.0 - 1e-9)
            lb_e[dst] = 0.0


def lazy_params(ctx: Context, request: Request) -> tuple[np.ndarray, bool]:
    """The constants :func:`price_segment` reads, and whether lazy pricing applies (the drone
    flies the Liu model; any other model is priced whole by the model itself)."""
    drone = ctx.drone
    speed_w, from_deg = ctx.wind.at(request.release_s)
    theta = float(toward_angle_rad(from_deg))
    model = drone.energy_model
    lazy = isinstance(model, LiuModel)
    c_h, c4, c5 = (model.c_h, model.c4, model.c5) if isinstance(model, LiuModel) else (0, 0, 0)
    params = np.array(
        [
            ctx.network.distance_scale,
            0.0 if drone.speed_policy == "ground" else 1.0,
            drone.cruise_speed_mps,
            speed_w,
            theta,
            c_h,
            c4,
            c5,
            drone.empty_mass_kg + request.payload_kg,
            np.inf if drone.max_airspeed_mps is None else drone.max_airspeed_mps,
            drone.climb_efficiency,
            GRAVITY_MPS2,
        ],
        dtype=np.float64,
    )
    return params, lazy
