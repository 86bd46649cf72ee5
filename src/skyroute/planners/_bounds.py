"""Shared pieces of the exact planner's engines: tolerances, the search budget, the
admissible lower bounds of the A* search (``docs/optimal.md``) and the growth of the compiled
engines' label arrays."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numba import njit
from numpy.typing import NDArray

from skyroute.model.drones import DroneSpec
from skyroute.model.evaluate import Context
from skyroute.model.pricing import price_segments, wind_triangle
from skyroute.model.request import Request
from skyroute.model.wind import relative_wind_deg

FloatArray = NDArray[np.float64]
Charging = Literal["full", "partial"]

EPS_T = 1e-9
"""Time tolerance in dominance tests [s]."""
EPS_S = 1e-12
"""SoC tolerance in dominance tests."""
GAP_MARGIN_S = 1e-6
"""A partial charge ends this much before the next reservation, so that rounding in the
charge target can never push it past the free interval [s]."""
HEADING_SAMPLES = 3600
"""Headings sampled for the energy-per-metre lower bound."""
LOWER_BOUND_SAFETY = 0.99
"""The sampled minimum energy per metre is multiplied by this to stay a lower bound."""


class SearchBudgetExceeded(Exception):
    """The search expanded more labels than its budget allows before proving optimality."""

    def __init__(self, budget: int) -> None:
        super().__init__(f"search budget: more than {budget} labels expanded")
        self.budget = budget


@dataclass(frozen=True, slots=True)
class Bounds:
    """Admissible lower bounds towards one destination, per station.

    Attributes
    ----------
    time_s
        Straight-line distance over the fastest ground speed along that line [s].
    energy_soc
        Straight-line distance times the least energy per metre over all headings, plus the
        landing at the destination, as a fraction of the battery.
    """

    time_s: FloatArray
    energy_soc: FloatArray


def search_key(
    bounds: Bounds,
    drone: DroneSpec,
    node: int,
    t0: float,
    s0: float,
    landed: bool,
    full_first: bool,
) -> float:
    """The A* key of a label: its earliest time plus a lower bound on the rest [s].

    The bound is the straight-line time from ``node`` plus the charging that the straight
    line's least energy (and a take-off when ``landed``) still needs beyond the charge ``s0``.
    With ``full_first`` (charging to full) a stop that is needed charges from below ``s0`` to
    full, so at least ``full_soc - s0`` is charged.
    """
    need = bounds.energy_soc[node] + (drone.takeoff_j / drone.capacity_j if landed else 0.0)
    short = need - (s0 - drone.reserve_fraction)
    if short > 0 and full_first:
        short = max(short, drone.charging.full_soc - s0)
    charge = short * drone.charging.min_seconds_per_soc if short > 0 else 0.0
    return t0 + float(bounds.time_s[node]) + charge


def lower_bounds(ctx: Context, request: Request, dst: int) -> Bounds:
    """Bounds that never overestimate the remaining time or energy (see ``docs/optimal.md``).

    Every segment is a straight leg, so any walk from ``v`` covers at least the straight-line
    distance to the destination. Time: with a commanded ground speed every leg flies at that
    speed; with a commanded airspeed the achievable ground velocities form a disk of radius
    ``Va`` around the wind vector, so the mean velocity of any walk lies in that disk and the
    straight line at the fastest achievable speed along it is never slower. Energy: each metre
    costs at least the least energy per metre over all headings (climbs add, descents are
    free), and the walk ends with a landing.
    """
    net, drone = ctx.network, ctx.drone
    speed, from_deg = ctx.wind.at(request.release_s)
    dx = (net.x[dst] - net.x) * net.distance_scale
    dy = (net.y[dst] - net.y) * net.distance_scale
    dist = np.hypot(dx, dy)
    # The wind triangle only: an airspeed limit removes segments, never makes a walk faster.
    alpha = np.radians(relative_wind_deg(from_deg, np.arctan2(dy, dx)))
    _, vg, ok = wind_triangle(drone.speed_policy, drone.cruise_speed_mps, speed, alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        time = np.where(ok, dist / np.where(ok, vg, 1.0), np.inf) * (1.0 - 1e-9)
    time[dist == 0.0] = 0.0
    energy = (dist * least_energy_per_metre(ctx, request) + drone.landing_j) / drone.capacity_j
    energy[dst] = 0.0
    return Bounds(
        time_s=np.asarray(time, dtype=np.float64), energy_soc=np.asarray(energy, dtype=np.float64)
    )


def least_energy_per_metre(ctx: Context, request: Request) -> float:
    """Least cruise energy per metre over all headings for this payload and wind [J/m].

    Sampled at ``HEADING_SAMPLES`` headings and multiplied by ``LOWER_BOUND_SAFETY`` so it
    stays below the true minimum between samples; memoised in the context.
    """
    key = ("optimal.per_metre", float(request.payload_kg), ctx.wind.state_at(request.release_s))

    def compute() -> float:
        speed, from_deg = ctx.wind.at(request.release_s)
        headings = np.linspace(-math.pi, math.pi, HEADING_SAMPLES, endpoint=False)
        zeros = np.zeros(HEADING_SAMPLES)
        unit = price_segments(
            ctx.drone,
            np.ones(HEADING_SAMPLES),
            headings,
            zeros,
            request.payload_kg,
            speed,
            from_deg,
        )
        finite = unit.energy_j[np.isfinite(unit.energy_j)]
        return float(finite.min()) * LOWER_BOUND_SAFETY if finite.size else 0.0

    return float(ctx.memo(key, compute))


@njit(cache=True)
def grow_labels(f: np.ndarray, i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The float and integer label arrays with twice the rows (the first half copied)."""
    n = f.shape[0]
    f2 = np.empty((2 * n, f.shape[1]))
    i2 = np.empty((2 * n, i.shape[1]), dtype=np.int64)
    f2[:n] = f
    i2[:n] = i
    return f2, i2
