"""What a BlueSky export may fly: the aircraft type of a drone, and the zones' bands.

See :mod:`skyroute.io.bluesky` for the scenario these choices go into.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import shapely

from skyroute.errors import ValidationError
from skyroute.model.network import Network

ROTOR_TYPES: tuple[tuple[str, float], ...] = (("M600", 18.0), ("AMZN", 44.0))
"""BlueSky OpenAP rotorcraft types and their speed limits [m/s], in order of preference, for
plans whose drone has no BlueSky type of its own."""

DRONE_TYPES: Mapping[str, tuple[str, float]] = {"m200v2": ("M200", 23.0), "m100": ("M100", 22.0)}
"""A catalogue drone's own BlueSky type and its speed limit [m/s] (``v_max`` of the DJI
Matrice 200 and 100 in BlueSky's OpenAP rotorcraft data, ``performance/OpenAP/rotor/
aircraft.json``; checked against the installed package by the tests)."""


VERTICAL_SPEEDS: Mapping[str, tuple[float, float]] = {
    "M200": (5.0, 3.0),
    "M100": (5.0, 4.0),
    "M600": (5.0, 5.0),
    "AMZN": (8.0, 8.0),
}
"""Climb and descent speed limits [m/s] of BlueSky's rotorcraft types (``vs_max`` and
``-vs_min`` of ``performance/OpenAP/rotor/aircraft.json``; checked by the tests)."""
DEFAULT_VERTICAL_SPEEDS = (5.0, 5.0)
"""BlueSky's climb and descent limits [m/s] of a rotorcraft whose data give none."""


def vertical_limits(aircraft_type: str) -> tuple[float, float]:
    """Climb and descent speed limits [m/s] of a BlueSky type (both positive)."""
    return VERTICAL_SPEEDS.get(aircraft_type.upper(), DEFAULT_VERTICAL_SPEEDS)


def pick_type(aircraft_type: str | None, drone: str | None, fastest_mps: float) -> str:
    """The BlueSky type flown: the one asked for, the drone's own, else the first fast enough.

    Raises
    ------
    ValidationError
        If the fastest leg's airspeed [m/s] is above the chosen type's limit.
    """
    if aircraft_type is not None:
        return aircraft_type
    if drone is not None and drone in DRONE_TYPES:
        name, vmax = DRONE_TYPES[drone]
        if fastest_mps > vmax:
            raise ValidationError(
                f"airspeed: the fastest leg needs {fastest_mps:.1f} m/s, above the {name}'s "
                f"{vmax:g} m/s in BlueSky (the type of drone {drone!r})"
            )
        return name
    for name, vmax in ROTOR_TYPES:
        if fastest_mps <= vmax:
            return name
    raise ValidationError(
        f"airspeed: the fastest leg needs {fastest_mps:.1f} m/s, above every BlueSky rotorcraft "
        f"type's limit ({', '.join(f'{n} {v:g} m/s' for n, v in ROTOR_TYPES)})"
    )


def check_zone_bands(network: Network, flown: set[tuple[str, str]], altitude_m: float) -> None:
    """Refuse a cruise altitude inside the band of a zone that a flown segment crosses.

    The export never climbs over or dives under a zone: the fleet flies one altitude, so a
    segment whose line meets a zone (grown by the network's clearance) must be flown outside
    that zone's band (closed, as :func:`skyroute.model.vertical_limits.bands_meet`).

    Raises
    ------
    ValidationError
        Naming the altitude, the first such segment and zone, and the zone's band.
    """
    if not network.zones:
        return
    lo, hi = network.zone_bands
    inside = np.flatnonzero((lo <= altitude_m) & (altitude_m <= hi))
    if not inside.size:
        return
    grown = [network.zones[k].polygon_m.buffer(network.clearance_m) for k in inside]
    for origin, target in sorted(flown):
        u, v = network.index(origin), network.index(target)
        line = shapely.LineString([(network.x[u], network.y[u]), (network.x[v], network.y[v])])
        for k, poly in zip(inside.tolist(), grown, strict=True):
            if line.intersects(poly):
                zone = network.zones[k]
                raise ValidationError(
                    f"cruise_altitude_m: {altitude_m:g} m lies in the band of zone "
                    f"{zone.name!r} ({zone.limits.describe()}), which segment {origin}->{target} "
                    "crosses; the export flies one altitude and never enters a zone's band: "
                    "give --cruise-altitude-m outside it (or a network with a cruise altitude)"
                )
