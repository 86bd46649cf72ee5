"""Plans as BlueSky scenarios: the fleet flown again in TU Delft's open air-traffic simulator.

BlueSky (Hoekstra and Ellerbroek, "BlueSky ATC simulator project: an open data and open source
approach", ICRAT 2016; https://github.com/TUDelft-CNS-ATM/bluesky, on PyPI as
``bluesky-simulator``) reads scenario files of timed stack commands, one per line,
``HH:MM:SS.ss>COMMAND args``. :func:`build_scenario` turns delivered plans into such a file.

What the scenario says, and why
-------------------------------
* **One aircraft per airborne run.** A drone is in the air from a take-off to the next landing
  (a recharging stop or the destination). Each run is one BlueSky aircraft created (``CRE``)
  at the run's planned take-off time on its first station's rooftop, standing still; it
  climbs vertically to cruise, flies its legs, stops over its last station, descends to the
  rooftop and is deleted (``DEL``) once landed (:mod:`skyroute.io.bluesky_profile` says how,
  with the vertical speeds and turn speeds of a multirotor). A landed drone is on a pad, not
  in the airspace: its **hold** at a stop (pad wait plus charge) is the time between its
  landing and the next run's creation, scheduled at the planned departure.
* **Waypoints** are the stations of the run (``ADDWPT``, fly-over, so the drone passes over each
  station) at each leg's **cruise altitude**, :func:`leg_cruise_altitude_m`: with flight
  levels its level's altitude, else the fleet's one altitude, the one given, else the
  network's own cruise altitude (the altitude its segments were cut at, buildings and
  zones), else the highest rooftop plus
  :data:`CRUISE_CLEARANCE_M`. A zone's band is never entered: an altitude inside the band of
  a zone that a flown segment crosses is refused
  (:func:`~skyroute.io.bluesky_checks.check_zone_bands`), never climbed over.
* **Positions at distance scale.** A plan made at ``distance_scale`` s flies segments s times
  longer than the map's; the stations are placed at s times their offset from the network's
  projection centre (azimuthal equidistant, so distances and headings from the plans hold).
* **Speeds.** skyroute commands a ground speed; BlueSky's autopilot commands an airspeed
  (calibrated, knots). Each leg gets the true airspeed ``|Vg u - w|`` that makes its planned
  ground speed ``Vg = length / duration`` along its track ``u`` in the wind ``w`` at its
  departure, converted to calibrated airspeed at cruise altitude in the ISA
  (:func:`tas_to_cas`). BlueSky then finds the heading (crab angle) and the resulting ground
  speed itself, from its own wind field and geodesy.
* **Fly-through stations.** skyroute's model turns on the spot at a station it flies through
  (no turn time). BlueSky's autopilot flies the turn: a fly-over waypoint, slowing down before
  a sharp turn to a turn speed suited to a multirotor at the bank limit (``bank_deg``,
  default :data:`~skyroute.io.bluesky_profile.DEFAULT_BANK_DEG`), and accelerating to the
  next leg's speed as it passes the station.
* **Wind**: one uniform field (``WIND`` at the network centre, direction it blows from, knots),
  replaced at every change of a wind series (``DEL WIND`` then ``WIND``); skyroute prices a leg
  with the wind at its departure, BlueSky flies it in the wind of the moment.
* **Drone type**: the drone's own BlueSky type where BlueSky has one (``DRONE_TYPES``:
  ``M200`` for the m200v2, ``M100`` for the m100; a leg faster than its speed limit is
  refused), else BlueSky's OpenAP rotorcraft ``M600`` (DJI Matrice 600, 18 m/s) or ``AMZN``
  (44 m/s), the first of ``ROTOR_TYPES`` whose speed limit covers the fastest leg's
  airspeed. BlueSky's rotorcraft kinematics use only the type's speed envelope, its
  vertical-speed limits and a fixed 3.5 m/s^2 acceleration.
* **Conflict detection**: state-based, with the protected zone of :data:`SEPARATION_M`
  horizontally and :data:`VERTICAL_SEPARATION_M` vertically (``ZONER``, ``ZONEDH``) and a short
  look-ahead, so BlueSky reports losses of separation between drones.

Times are relative to the scenario start, the earliest take-off exported.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from skyroute.errors import ValidationError
from skyroute.io.bluesky_checks import check_zone_bands, pick_type
from skyroute.io.bluesky_profile import DEFAULT_BANK_DEG
from skyroute.io.bluesky_render import LOOKAHEAD_S as LOOKAHEAD_S
from skyroute.io.bluesky_render import render
from skyroute.io.bluesky_types import Airborne as Airborne
from skyroute.io.bluesky_types import AirLeg as AirLeg
from skyroute.io.bluesky_types import Waypoint as Waypoint
from skyroute.io.plans_json import plan_number, plan_runs
from skyroute.model.atmosphere import isa_pressure_density, tas_to_cas
from skyroute.model.levels import leg_cruise_altitude_m as level_altitude_m
from skyroute.model.network import Network
from skyroute.model.wind import Wind, relative_wind_deg, wind_vector

KNOT_MPS = 1852.0 / 3600.0
"""One knot [m/s]."""
FOOT_M = 0.3048
"""One foot [m]."""
NM_M = 1852.0
"""One nautical mile [m]."""

CRUISE_CLEARANCE_M = 30.0
"""Default cruise altitude above the highest rooftop [m]."""
MIN_CRUISE_CLEARANCE_M = 10.0
"""Least cruise altitude above the highest rooftop [m]: every station is overflown at it, so it
must clear the roofs by a drone's altitude-hold error (a few metres) plus its height."""
MAX_CRUISE_ALTITUDE_M = 11_000.0
"""Highest cruise altitude [m]: the top of the ISA troposphere of :func:`tas_to_cas`."""
SEPARATION_M = 50.0
"""Horizontal separation minimum between small drones [m].

About 3 s of flight at 15 m/s: several times the 5-10 m horizontal error of GNSS navigation
plus the drones' size and a reaction margin. A choice of this project, not a regulation;
configurable.
"""
VERTICAL_SEPARATION_M = 15.0
"""Vertical separation minimum between small drones [m] (about 50 ft); configurable."""

@dataclass(frozen=True, slots=True)
class ExportSettings:
    """Choices of a BlueSky export.

    Attributes
    ----------
    cruise_altitude_m
        Altitude of every waypoint [m]; ``None``: highest rooftop + :data:`CRUISE_CLEARANCE_M`.
        A given altitude must lie in [highest rooftop + :data:`MIN_CRUISE_CLEARANCE_M`,
        :data:`MAX_CRUISE_ALTITUDE_M`] (checked by :func:`build_scenario`, which knows the
        network).
    aircraft_type
        BlueSky type; ``None``: the drone's own (``DRONE_TYPES``), else the first of
        ``ROTOR_TYPES`` fast enough.
    separation_m, vertical_separation_m
        Protected zone of the conflict detection [m].
    bank_deg
        Bank limit of the turns at fly-through stations [deg]; ``None``:
        :data:`~skyroute.io.bluesky_profile.DEFAULT_BANK_DEG`. It sets the turn speed
        (:func:`~skyroute.io.bluesky_profile.turn_airspeed_mps`) and BlueSky's ``BANK``.
    drone
        Catalogue name of the drone the plans were made for (None: unknown).
    """

    cruise_altitude_m: float | None = None
    aircraft_type: str | None = None
    separation_m: float = SEPARATION_M
    vertical_separation_m: float = VERTICAL_SEPARATION_M
    bank_deg: float | None = None
    drone: str | None = None

    def __post_init__(self) -> None:
        for name in ("separation_m", "vertical_separation_m"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0:
                raise ValidationError(f"{name}: got {value!r}, expected a finite number > 0")
        if self.bank_deg is not None and not 0.0 < self.bank_deg < 90.0:
            raise ValidationError(f"bank_deg: got {self.bank_deg!r}, expected (0, 90) deg")
        if self.aircraft_type is not None and not re.fullmatch(r"[A-Z0-9]+", self.aircraft_type):
            raise ValidationError(
                f"aircraft_type: got {self.aircraft_type!r}, expected a BlueSky type code "
                "such as M600"
            )

    @property
    def bank(self) -> float:
        """The bank limit flown [deg]."""
        return DEFAULT_BANK_DEG if self.bank_deg is None else self.bank_deg


def check_cruise_altitude(altitude_m: float, roof_m: float) -> None:
    """Refuse a cruise altitude [m] below the highest rooftop ``roof_m`` [m] plus
    :data:`MIN_CRUISE_CLEARANCE_M`, or above :data:`MAX_CRUISE_ALTITUDE_M` (ValidationError
    naming ``cruise_altitude_m``, the value, the range and why)."""
    low = roof_m + MIN_CRUISE_CLEARANCE_M
    if math.isfinite(altitude_m) and low <= altitude_m <= MAX_CRUISE_ALTITUDE_M:
        return
    raise ValidationError(
        f"cruise_altitude_m: got {altitude_m:g} m, expected [{low:g}, "
        f"{MAX_CRUISE_ALTITUDE_M:g}] m: every station of a run is overflown at this altitude, "
        f"so it must clear the highest rooftop ({roof_m:g} m) by at least "
        f"{MIN_CRUISE_CLEARANCE_M:g} m"
    )


@dataclass(frozen=True)
class Scenario:
    """A BlueSky scenario and what each of its aircraft is meant to do.

    Attributes
    ----------
    text
        The scenario file's content.
    aircraft
        The airborne runs, in creation order.
    start_s
        skyroute time of the scenario's zero [s].
    cruise_altitude_m
        Altitude flown [m].
    aircraft_type
        BlueSky type flown.
    settings
        The export settings.
    """

    text: str
    aircraft: tuple[Airborne, ...]
    start_s: float
    cruise_altitude_m: float
    aircraft_type: str
    settings: ExportSettings = field(default_factory=ExportSettings)

    @property
    def end_s(self) -> float:
        """Last planned arrival, relative to the scenario start [s]."""
        return max((a.legs[-1].arrive_s for a in self.aircraft), default=0.0)

    def manifest(self) -> dict[str, Any]:
        """JSON-ready description of the aircraft (what a cross-check compares against)."""
        return {
            "start_s": self.start_s,
            "cruise_altitude_m": self.cruise_altitude_m,
            "aircraft_type": self.aircraft_type,
            "separation_m": self.settings.separation_m,
            "vertical_separation_m": self.settings.vertical_separation_m,
            "aircraft": [a.to_dict() for a in self.aircraft],
        }


# --------------------------------------------------------------------------- building


def _scaled_positions(network: Network) -> tuple[np.ndarray, np.ndarray]:
    s = network.distance_scale
    lon, lat = network.projection.inverse(network.x * s, network.y * s)
    return lat, lon


def _waypoint(network: Network, i: int, lat: np.ndarray, lon: np.ndarray) -> Waypoint:
    return Waypoint(network.ids[i], float(lat[i]), float(lon[i]), float(network.altitude_m[i]))


def leg_cruise_altitude_m(network: Network, segment: int, fleet_altitude_m: float) -> float:
    """Altitude [m] at which segment ``segment`` of ``network`` is flown in BlueSky.

    The one place the export takes a leg's altitude from. On a network flown with flight
    levels (:func:`skyroute.model.levels.with_levels`) each directed segment is flown at its
    heading sector's level (:func:`skyroute.model.levels.leg_cruise_altitude_m`); otherwise
    every leg is flown at the fleet's one cruise altitude ``fleet_altitude_m`` (see
    :func:`build_scenario`). Each leg's zones are checked at the altitude returned, and a run
    climbs or descends at a fly-through station where the next leg's altitude differs.
    """
    if network.levels is None:
        return fleet_altitude_m
    level_altitude = level_altitude_m(network, segment)
    return fleet_altitude_m if level_altitude is None else level_altitude


def build_scenario(
    plans: Sequence[Mapping[str, Any]],
    network: Network,
    wind: Wind,
    settings: ExportSettings | None = None,
) -> Scenario:
    """A BlueSky scenario flying the delivered ``plans`` over ``network`` in ``wind``.

    Parameters
    ----------
    plans
        Plans in the shape of :meth:`skyroute.model.plan.Plan.to_dict`; unsuccessful ones are
        skipped.
    network
        The network the plans were made on, at their distance scale.
    wind
        The wind they were made with.
    settings
        Export choices (module defaults if ``None``).

    Raises
    ------
    ValidationError
        If a flight does not match the network (unknown station, no segment, a length that is
        not the segment's at this distance scale), its relative wind does not match ``wind``,
        or no plan is delivered.
    """
    settings = settings or ExportSettings()
    lat, lon = _scaled_positions(network)
    delivered = [p for p in plans if p.get("status") == "delivered"]
    if not delivered:
        raise ValidationError("plans: none is delivered, nothing to fly")
    runs: list[tuple[Mapping[str, Any], int, list[Mapping[str, Any]]]] = []
    for i, plan in enumerate(delivered):
        label = f"plan {i} ({plan.get('planner')}, request {plan.get('request')})"
        for r, run in enumerate(plan_runs(plan, label)):
            runs.append((plan, r, run))
    start_s = min(plan_number("plan", run[0], "depart_s") for _, _, run in runs)
    roof = float(np.max(network.altitude_m))
    if settings.cruise_altitude_m is not None and network.levels is not None:
        raise ValidationError(
            f"cruise_altitude_m: got {settings.cruise_altitude_m:g} m, but the plans fly "
            f"{network.levels.levels.count} flight levels (each leg at its level's "
            "altitude); drop it"
        )
    if settings.cruise_altitude_m is not None:
        altitude = float(settings.cruise_altitude_m)
        check_cruise_altitude(altitude, roof)
    elif network.cruise_altitude_m is not None:
        altitude = float(network.cruise_altitude_m)
        check_cruise_altitude(altitude, roof)
    else:
        altitude = roof + CRUISE_CLEARANCE_M
    isa_pressure_density(altitude)  # validates the altitude

    aircraft: list[Airborne] = []
    for n, (plan, r, run) in enumerate(runs):
        label = f"plan of {plan.get('planner')} for request {plan.get('request')}"
        legs: list[AirLeg] = []
        waypoints: list[Waypoint] = []
        for j, leg in enumerate(run):
            leg_label = f"{label} flight {j}"
            u = network.index(str(leg.get("from")), field=f"{leg_label} from")
            v = network.index(str(leg.get("to")), field=f"{leg_label} to")
            k = network.segment_index(u, v)
            if k < 0:
                raise ValidationError(
                    f"{leg_label}: no segment {network.ids[u]}->{network.ids[v]} in network "
                    f"{network.name!r} (was the plan made on another --network?)"
                )
            depart = plan_number(leg_label, leg, "depart_s")
            arrive = plan_number(leg_label, leg, "arrive_s")
            length = plan_number(leg_label, leg, "length_m")
            expected = float(network.length_m[k])
            if not math.isclose(length, expected, rel_tol=1e-6, abs_tol=1e-3):
                raise ValidationError(
                    f"{leg_label} length_m: got {length:.3f}, expected {expected:.3f} (segment "
                    f"{network.ids[u]}->{network.ids[v]} at distance scale "
                    f"{network.distance_scale:g}; was the plan made with another "
                    "--distance-scale or --network?)"
                )
            if not arrive > depart:
                raise ValidationError(
                    f"{leg_label} arrive_s: got {arrive!r}, expected later than depart_s {depart!r}"
                )
            w_speed, w_from = wind.at(depart)
            heading = float(network.segments.heading_rad[k])
            if w_speed > 0 and "relative_wind_deg" in leg:
                got = plan_number(leg_label, leg, "relative_wind_deg")
                want = float(relative_wind_deg(w_from, heading))
                if abs((got - want + 180.0) % 360.0 - 180.0) > 0.5:
                    raise ValidationError(
                        f"{leg_label} relative_wind_deg: got {got:.2f}, expected {want:.2f} for "
                        f"a wind from {w_from:g} deg (was the plan made with another --wind-from?)"
                    )
            vg = length / (arrive - depart)
            we, wn = wind_vector(w_speed, w_from)
            air_e = vg * math.cos(heading) - float(we)
            air_n = vg * math.sin(heading) - float(wn)
            tas = math.hypot(air_e, air_n)
            leg_alt = leg_cruise_altitude_m(network, k, altitude)
            check_cruise_altitude(leg_alt, roof)
            legs.append(
                AirLeg(
                    origin=network.ids[u],
                    target=network.ids[v],
                    depart_s=depart - start_s,
                    arrive_s=arrive - start_s,
                    length_m=length,
                    tas_mps=tas,
                    cas_kt=tas_to_cas(tas, leg_alt) / KNOT_MPS,
                    heading_deg=math.degrees(math.atan2(air_e, air_n)) % 360.0,
                    track_rad=heading,
                    cruise_altitude_m=leg_alt,
                    ground_mps=vg,
                )
            )
            if not waypoints:
                waypoints.append(_waypoint(network, u, lat, lon))
            elif waypoints[-1].station != network.ids[u]:
                raise ValidationError(
                    f"{leg_label} from: got {network.ids[u]!r}, expected {waypoints[-1].station!r} "
                    "(the previous flight's target)"
                )
            waypoints.append(_waypoint(network, v, lat, lon))
        aircraft.append(
            Airborne(
                callsign=f"SR{n + 1:06d}",
                planner=str(plan.get("planner")),
                request=str(plan.get("request")),
                run=r,
                waypoints=tuple(waypoints),
                legs=tuple(legs),
                wind_mps=float(wind.at(legs[0].depart_s + start_s)[0]),
                wind_from_deg=float(wind.at(legs[0].depart_s + start_s)[1]),
            )
        )
    by_altitude: dict[float, set[tuple[str, str]]] = {}
    for c in aircraft:
        for a in c.legs:
            by_altitude.setdefault(a.cruise_altitude_m, set()).add((a.origin, a.target))
    for leg_alt, flown in sorted(by_altitude.items()):
        check_zone_bands(network, flown, leg_alt)
    fastest = max(leg.tas_mps for a in aircraft for leg in a.legs)
    actype = pick_type(settings.aircraft_type, settings.drone, fastest)
    scenario = Scenario(
        text="",
        aircraft=tuple(aircraft),
        start_s=start_s,
        cruise_altitude_m=altitude,
        aircraft_type=actype,
        settings=settings,
    )
    text = render(
        scenario.aircraft,
        start_s,
        scenario.end_s,
        altitude,
        actype,
        (settings.separation_m, settings.vertical_separation_m, settings.bank),
        network,
        wind,
    )
    return Scenario(
        text=text,
        aircraft=scenario.aircraft,
        start_s=start_s,
        cruise_altitude_m=altitude,
        aircraft_type=actype,
        settings=settings,
    )
