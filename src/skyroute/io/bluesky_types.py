"""What a BlueSky export flies: stations, legs and airborne runs.

Built by :func:`skyroute.io.bluesky.build_scenario`, rendered by :mod:`skyroute.io.bluesky_render`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True, slots=True)
class Waypoint:
    """A station as flown in BlueSky.

    Attributes
    ----------
    station
        Station id.
    lat, lon
        Position at the plan's distance scale [deg].
    roof_m
        Rooftop altitude of the station [m].
    """

    station: str
    lat: float
    lon: float
    roof_m: float


@dataclass(frozen=True, slots=True)
class AirLeg:
    """One planned leg of an airborne run, with the speed commanded in BlueSky.

    Attributes
    ----------
    origin, target
        Station ids.
    depart_s, arrive_s
        Planned times, relative to the scenario start [s].
    length_m
        Flown length [m].
    tas_mps
        True airspeed giving the planned ground speed in the wind at departure [m/s].
    cas_kt
        The same as calibrated airspeed at cruise altitude [kt].
    heading_deg
        Heading of the air vector, clockwise from north [deg].
    track_rad
        Direction of the leg over the ground, counter-clockwise from east [rad].
    cruise_altitude_m
        Altitude the leg is flown at [m] (:func:`leg_cruise_altitude_m`).
    ground_mps
        Planned ground speed ``length / duration`` [m/s].
    """

    origin: str
    target: str
    depart_s: float
    arrive_s: float
    length_m: float
    tas_mps: float
    cas_kt: float
    heading_deg: float
    track_rad: float = 0.0
    cruise_altitude_m: float = 0.0
    ground_mps: float = 0.0


@dataclass(frozen=True, slots=True)
class Airborne:
    """One take-off-to-landing run of a plan, flown as one BlueSky aircraft.

    Attributes
    ----------
    callsign
        BlueSky aircraft id.
    planner, request
        Whose plan it is.
    run
        Index of the run within the plan (0 = from the source).
    waypoints
        Stations passed, first = take-off station.
    legs
        ``len(waypoints) - 1`` legs.
    wind_mps, wind_from_deg
        The wind at take-off [m/s, deg] (the hover and the turn speeds are set for it).
    """

    callsign: str
    planner: str
    request: str
    run: int
    waypoints: tuple[Waypoint, ...]
    legs: tuple[AirLeg, ...]
    wind_mps: float = 0.0
    wind_from_deg: float = 0.0

    def waypoint_name(self, k: int) -> str:
        """BlueSky's name of route waypoint ``k`` (1 = the first after take-off)."""
        return f"{self.callsign}{k:03d}"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "callsign": self.callsign,
            "planner": self.planner,
            "request": self.request,
            "run": self.run,
            "waypoints": [[w.station, w.lat, w.lon, w.roof_m] for w in self.waypoints],
            "legs": [
                {
                    "from": leg.origin,
                    "to": leg.target,
                    "depart_s": leg.depart_s,
                    "arrive_s": leg.arrive_s,
                    "length_m": leg.length_m,
                    "tas_mps": leg.tas_mps,
                    "cas_kt": leg.cas_kt,
                    "heading_deg": leg.heading_deg,
                    "cruise_altitude_m": leg.cruise_altitude_m,
                    "ground_mps": leg.ground_mps,
                }
                for leg in self.legs
            ],
        }
