"""How one airborne run of a multirotor is flown in BlueSky: take-off, cruise, turns, landing.

:mod:`skyroute.io.bluesky` builds the runs; this module turns one run into BlueSky stack
commands, with the kinematic choices of a multirotor:

* **Take-off.** The aircraft is created on its first station's rooftop (the station's
  altitude) standing still over the ground, climbs vertically to the first leg's cruise
  altitude (``ALT`` with a vertical speed, LNAV off), and only then (``ATALT``) turns onto
  its route (``LNAV ON``) and accelerates to the leg's speed. BlueSky moves every aircraft
  above 50 ft with the air mass, so in a wind a drone standing still is one flying into the
  wind at the wind's speed (how a multirotor hovers in wind): it is created nose into the
  wind at the wind's airspeed plus :data:`HOVER_CREEP_MPS` (BlueSky needs a ground track to
  steer by; it creeps upwind at that speed).
* **Vertical speeds.** skyroute's planned times contain no vertical phase: a take-off and a
  landing cost energy, each that of :data:`~skyroute.model.drones.TAKEOFF_LANDING_HOVER_S`
  seconds of hover (:mod:`skyroute.model.drones`), and no time. The scenario gives each
  vertical phase that duration: the vertical speed is the height to climb (or descend)
  divided by it, bounded by the BlueSky type's limits
  (:data:`~skyroute.io.bluesky_checks.VERTICAL_SPEEDS`), so a higher climb takes longer.
* **Fly-through stations** are fly-over waypoints flown by BlueSky's autopilot. A multirotor
  slows down for a sharp turn and pivots rather than banking round a wide arc: before a
  station turning by ``theta`` the drone slows (``ATDIST``, at BlueSky's rotorcraft
  acceleration) to the airspeed at which a turn at the bank limit strays at most
  :data:`TURN_OFFSET_M` from the tracks (``r (1 - cos theta) <= TURN_OFFSET_M`` with
  ``r = v^2 / (g tan bank)``; :func:`turn_airspeed_mps`), never below the wind speed plus
  :data:`MIN_TURN_MARGIN_MPS` (it must make headway in every direction), never above the
  legs' own airspeeds, turns at that speed, and accelerates to the next leg's speed once the
  turn is flown, :func:`turn_exit_m` from the station (an ``ATDIST`` registered as it passes
  the station). Gentle turns are flown at the leg's speed.
* **Landing.** Before its last station the drone slows to the wind speed plus
  :data:`APPROACH_MARGIN_MPS` (1 m/s in calm; BlueSky's autopilot cannot fly a leg slower
  over the ground than a tailwind), and as it passes the station it stops (LNAV off, nose
  into the wind, hover airspeed); once stopped (``ATSPD``) it descends vertically to the
  rooftop (``ALT``) and is deleted when it reaches the rooftop altitude
  (``ATALT ... DEL``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

G0 = 9.80665
"""Standard gravity [m/s^2] (BlueSky's ``g0``)."""
BLUESKY_ROTOR_ACCEL_MPS2 = 3.5
"""BlueSky's horizontal acceleration of every rotorcraft [m/s^2]
(``traffic/performance/openap/perfoap.py``, ``axmax_rotor``)."""
DEFAULT_BANK_DEG = 25.0
"""Bank limit of the turns when none is given [deg]: BlueSky's default (``bankdef``)."""
TURN_OFFSET_M = 5.0
"""Largest distance a turn at a fly-through station may stray from the station's tracks [m]
(a quarter of the 20 m clearance kept from zones and buildings)."""
MIN_TURN_MARGIN_MPS = 1.0
"""The turn airspeed is at least the wind speed plus this [m/s]."""
APPROACH_MARGIN_MPS = 1.0
"""Airspeed above the wind speed at which a drone reaches its landing station [m/s]."""
HOVER_CREEP_MPS = 0.05
"""Upwind creep of a hovering drone in a wind [m/s] (BlueSky steers by the ground track)."""
CALM_MPS = 0.5
"""Winds below this [m/s] are hovered in as calm (airspeed 0): BlueSky reads a speed between
0.1 and 1 kt as a Mach number."""
FOOT_M = 0.3048
NM_M = 1852.0
KNOT_MPS = NM_M / 3600.0
FPM_MPS = FOOT_M / 60.0


def decel_distance_m(v0_mps: float, v1_mps: float, accel_mps2: float = BLUESKY_ROTOR_ACCEL_MPS2
                     ) -> float:
    """Distance [m] to change speed from ``v0`` to ``v1`` [m/s] at ``accel`` [m/s^2]."""
    return abs(v0_mps * v0_mps - v1_mps * v1_mps) / (2.0 * accel_mps2)


def speed_change_time_s(v_mps: float, v_end_mps: float,
                        accel_mps2: float = BLUESKY_ROTOR_ACCEL_MPS2) -> float:
    """Time [s] a speed change between ``v`` (the leg's) and ``v_end`` adds to a leg flown at
    ``v``: ``(v - v_end)^2 / (2 a v)`` (the change lasts ``|v - v_end| / a`` and covers
    ``|v^2 - v_end^2| / 2a``)."""
    if v_mps <= 0.0:
        return 0.0
    return (v_mps - v_end_mps) ** 2 / (2.0 * accel_mps2 * v_mps)


def vertical_speed_mps(height_m: float, duration_s: float, limit_mps: float) -> float:
    """Vertical speed [m/s] covering ``height_m`` in ``duration_s``, at most ``limit_mps``."""
    return min(abs(height_m) / duration_s, limit_mps)


def turn_airspeed_mps(turn_deg: float, bank_deg: float, leg_mps: float, wind_mps: float) -> float:
    """Airspeed [m/s] at which a fly-over turn by ``turn_deg`` at ``bank_deg`` strays at most
    :data:`TURN_OFFSET_M` from the tracks, between the wind speed plus
    :data:`MIN_TURN_MARGIN_MPS` and ``leg_mps`` (the slower leg's airspeed)."""
    drift = 1.0 - math.cos(math.radians(min(abs(turn_deg), 180.0)))
    if drift <= 1e-9:
        return leg_mps
    v = math.sqrt(TURN_OFFSET_M * G0 * math.tan(math.radians(bank_deg)) / drift)
    return min(leg_mps, max(v, wind_mps + MIN_TURN_MARGIN_MPS))


@dataclass(frozen=True, slots=True)
class Hover:
    """How a drone stands still over the ground in BlueSky.

    Attributes
    ----------
    heading_deg
        Nose direction, clockwise from north [deg] (into the wind).
    airspeed_mps
        True airspeed [m/s]: the wind's speed plus :data:`HOVER_CREEP_MPS`, or 0 in calm.
    """

    heading_deg: float
    airspeed_mps: float


def turn_radius_m(airspeed_mps: float, bank_deg: float) -> float:
    """Radius [m] of a level turn at ``airspeed_mps`` banked ``bank_deg``, ``v^2 / (g tan b)``."""
    return airspeed_mps * airspeed_mps / (G0 * math.tan(math.radians(bank_deg)))


def turn_exit_m(airspeed_mps: float, bank_deg: float) -> float:
    """Distance [m] from a fly-over station at which a turn of up to 180 deg at
    ``airspeed_mps`` and ``bank_deg`` is over: twice its radius, plus 1 m."""
    return 2.0 * turn_radius_m(airspeed_mps, bank_deg) + 1.0


def hover(wind_speed_mps: float, wind_from_deg: float, calm_heading_deg: float) -> Hover:
    """The hover in a wind blowing from ``wind_from_deg`` (``calm_heading_deg`` in calm)."""
    if wind_speed_mps < CALM_MPS:
        return Hover(calm_heading_deg % 360.0, 0.0)
    return Hover(wind_from_deg % 360.0, wind_speed_mps + HOVER_CREEP_MPS)
