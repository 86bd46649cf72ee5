"""The oracle's own segment pricing, written out from SPEC section 3 with scalar math.

Nothing here reads skyroute: the drone's parameters come from ``drones.toml``
(:mod:`oracle.drones`), the wind vector from :mod:`oracle.wind`.

* Air velocity = ground velocity - wind velocity. A commanded ground speed ``V`` flies the
  segment at ``V`` with airspeed ``|V u - w|``; a commanded airspeed ``V`` flies at the ground
  speed ``g`` along ``u`` solving ``|g u - w| = V``, ``g = w.u + sqrt(V^2 - |w|^2 + (w.u)^2)``
  (infeasible if the root is not real or ``g <= 0``; SPEC's ``-h + sqrt(Va^2 - c^2)``).
  Airspeeds above the drone's limit are infeasible.
* Liu et al. (ICUAS 2017) power: ``P = c_h T^1.5 + c4 Va^3`` with
  ``T = sqrt((m g - c5 Va^2)^2 + (c4 Va^2)^2)``.
* A segment takes ``length / g`` seconds and ``P * time + m g max(climb, 0) / eff`` joules
  (docs/model.md: descents are free, climb does not change the time).
"""

from __future__ import annotations

import math

from oracle.drones import Drone, gravity
from oracle.wind import velocity

GRAVITY = gravity()
"""m/s^2 (SPEC section 3), from the oracle's data file."""


def liu_power_w(c_h: float, c4: float, c5: float, mass_kg: float, airspeed: float) -> float:
    """Level-flight battery power of the Liu model [W]."""
    weight = mass_kg * GRAVITY
    va2 = airspeed * airspeed
    thrust = math.sqrt((weight - c5 * va2) ** 2 + (c4 * va2) ** 2)
    return c_h * thrust**1.5 + c4 * va2 * airspeed


def hover_power_w(c_h: float, mass_kg: float) -> float:
    """Liu model at zero airspeed: ``c_h (m g)^1.5`` [W]."""
    return c_h * (mass_kg * GRAVITY) ** 1.5


def speeds(policy: str, speed: float, wind_speed: float, from_deg: float,
           heading_rad: float) -> tuple[float, float] | None:
    """``(airspeed, ground speed)`` along a heading, or None when the wind forbids it."""
    we, wn = velocity(wind_speed, from_deg)
    ue, un = math.cos(heading_rad), math.sin(heading_rad)
    if policy == "ground":
        return math.hypot(speed * ue - we, speed * un - wn), speed
    along = we * ue + wn * un
    disc = speed * speed - (we * we + wn * wn) + along * along
    if disc <= 0.0:
        return None
    ground = along + math.sqrt(disc)
    if ground <= 0.0:
        return None
    return speed, ground


def price_leg(drone: Drone, length_m: float, heading_rad: float, climb_m: float,
              payload_kg: float, wind_speed: float, from_deg: float) -> tuple[float, float] | None:
    """``(time_s, energy_j)`` of one straight segment, or None where the wind forbids it.

    The energy is cruise plus climb; take-offs and landings are the caller's.
    """
    sp = speeds(drone.speed_policy, drone.cruise_speed_mps, wind_speed, from_deg, heading_rad)
    if sp is None:
        return None
    airspeed, ground = sp
    limit = drone.max_airspeed_mps
    if limit is not None and airspeed > limit:
        return None
    mass = drone.empty_mass_kg + payload_kg
    time_s = length_m / ground
    energy = liu_power_w(drone.c_h, drone.c4, drone.c5, mass, airspeed) * time_s
    energy += mass * GRAVITY * max(climb_m, 0.0) / drone.climb_efficiency
    return time_s, energy
