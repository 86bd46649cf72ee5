"""Plans: the legs a drone flies and the stops it makes, with totals.

Plans are built only by :func:`skyroute.model.evaluate.evaluate`, the one evaluator, so every
planner's totals are computed the same way.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Literal

from skyroute.model.request import Request

Status = Literal["delivered", "unsuccessful"]


@dataclass(frozen=True, slots=True)
class Flight:
    """One straight segment flown.

    Attributes
    ----------
    origin, target
        Station ids.
    depart_s, arrive_s
        Times [s].
    length_m
        Flown (scaled) length [m].
    energy_j
        Energy of the leg including a take-off before it and a landing after it, if any [J].
    soc_before, soc_after
        State of charge on leaving ``origin`` and on reaching ``target``.
    relative_wind_deg
        Relative wind alpha on the leg at departure (0 tailwind, +-180 headwind) [deg].
    """

    origin: str
    target: str
    depart_s: float
    arrive_s: float
    length_m: float
    energy_j: float
    soc_before: float
    soc_after: float
    relative_wind_deg: float

    kind: Literal["flight"] = "flight"


@dataclass(frozen=True, slots=True)
class Stop:
    """A landing to recharge at an intermediate station.

    Attributes
    ----------
    station
        Station id.
    arrive_s
        Landing time [s].
    wait_s
        Time waiting for a pad [s].
    charge_s
        Time charging [s].
    depart_s
        Take-off time ``arrive_s + wait_s + charge_s + hold_s`` [s].
    pad
        Pad used (-1 if no charge was needed).
    soc_before, soc_after
        State of charge on landing and on leaving.
    wait_energy_j
        Energy drawn while waiting (0 when waiting landed) [J].
    charge_start_s
        When charging starts on the pad (``arrive_s + wait_s`` up to rounding) [s]; the pad is
        busy over ``[charge_start_s, depart_s)``.
    hold_s
        Time held on the pad after charging, until the air is free [s].
    """

    station: str
    arrive_s: float
    wait_s: float
    charge_s: float
    depart_s: float
    pad: int
    soc_before: float
    soc_after: float
    wait_energy_j: float = 0.0
    charge_start_s: float = math.nan
    hold_s: float = 0.0

    kind: Literal["stop"] = "stop"


Leg = Flight | Stop


@dataclass(frozen=True, slots=True)
class Plan:
    """The answer to one request.

    Attributes
    ----------
    request
        The request planned.
    planner
        Name of the planner that chose the route and stops.
    status
        ``"delivered"`` or ``"unsuccessful"``.
    reason
        Why it is unsuccessful (empty when delivered).
    legs
        Flights and stops in order.
    route
        Every station visited, stops and fly-throughs alike, source first.
    delivery_time_s
        Arrival at the destination minus release [s]; ``inf`` when unsuccessful.
    energy_j
        Total energy drawn [J] (flights and waits); ``inf`` when unsuccessful.
    compute_ms
        Wall time the planner took [ms].
    proven_optimal
        ``True`` when the planner proved that no plan delivers earlier (for an unsuccessful
        plan: that none delivers at all); ``False`` when a planner that aims at the optimum
        could not prove it (``optimal`` with hovering waits that slowed its plan or under a
        wind series, or out of search budget); ``None`` for heuristics, which claim nothing.
    """

    request: Request
    planner: str
    status: Status
    reason: str
    legs: tuple[Leg, ...] = ()
    route: tuple[str, ...] = ()
    delivery_time_s: float = math.inf
    energy_j: float = math.inf
    compute_ms: float = 0.0
    proven_optimal: bool | None = None
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def delivered(self) -> bool:
        """True if the package arrives."""
        return self.status == "delivered"

    @property
    def flights(self) -> tuple[Flight, ...]:
        """The flight legs."""
        return tuple(leg for leg in self.legs if isinstance(leg, Flight))

    @property
    def stops(self) -> tuple[Stop, ...]:
        """The stop legs."""
        return tuple(leg for leg in self.legs if isinstance(leg, Stop))

    @property
    def n_stops(self) -> int:
        """Number of recharging stops."""
        return len(self.stops)

    @property
    def arrival_s(self) -> float:
        """Arrival time at the destination [s]."""
        return self.request.release_s + self.delivery_time_s

    @property
    def flown_m(self) -> float:
        """Total flown length [m]."""
        return sum(f.length_m for f in self.flights)

    @property
    def flight_s(self) -> float:
        """Total time in the air on flight legs [s] (waits and charges excluded)."""
        return sum(f.arrive_s - f.depart_s for f in self.flights)

    @property
    def flown_through(self) -> int:
        """Intermediate nodes passed without stopping: a flight followed directly by a flight."""
        legs = self.legs
        return sum(
            isinstance(a, Flight) and isinstance(b, Flight) for a, b in itertools.pairwise(legs)
        )

    @property
    def wait_s(self) -> float:
        """Total time waiting for pads [s]."""
        return sum(s.wait_s for s in self.stops)

    @property
    def hold_s(self) -> float:
        """Total time held on pads after charging, for the air to be free [s]."""
        return sum(s.hold_s for s in self.stops)

    @property
    def ground_delay_s(self) -> float:
        """Time between release and take-off at the source [s] (0 without flights)."""
        flights = self.flights
        return flights[0].depart_s - self.request.release_s if flights else 0.0

    @property
    def charge_s(self) -> float:
        """Total time charging [s]."""
        return sum(s.charge_s for s in self.stops)

    @property
    def mean_abs_relative_wind_deg(self) -> float:
        """Length-weighted mean of the legs' absolute relative wind [deg], NaN without legs.

        0 = tailwind on every leg, 90 = crosswind, 180 = headwind. Unlike
        :attr:`mean_relative_wind_deg` it depends on the route taken, not only on its ends.
        """
        flights = self.flights
        total = sum(f.length_m for f in flights)
        if not flights or total <= 0:
            return math.nan
        return sum(f.length_m * abs(f.relative_wind_deg) for f in flights) / total

    @property
    def mean_relative_wind_deg(self) -> float:
        """Length-weighted circular mean of the legs' relative wind [deg], NaN without legs.

        Under a wind that is the same on every leg this is the relative wind of the straight
        line from source to destination, whatever the route: the length-weighted sum of the
        legs' directions is the displacement from source to destination.
        """
        flights = self.flights
        total = sum(f.length_m for f in flights)
        if not flights or total <= 0:
            return math.nan
        sx = sum(f.length_m * math.cos(math.radians(f.relative_wind_deg)) for f in flights)
        sy = sum(f.length_m * math.sin(math.radians(f.relative_wind_deg)) for f in flights)
        if math.hypot(sx, sy) < 1e-9 * total:
            return math.nan
        return math.degrees(math.atan2(sy, sx))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the CLI's ``--json`` shape)."""
        legs: list[dict[str, Any]] = []
        for leg in self.legs:
            if isinstance(leg, Flight):
                legs.append(
                    {
                        "kind": "flight",
                        "from": leg.origin,
                        "to": leg.target,
                        "depart_s": leg.depart_s,
                        "arrive_s": leg.arrive_s,
                        "length_m": leg.length_m,
                        "energy_j": leg.energy_j,
                        "soc_before": leg.soc_before,
                        "soc_after": leg.soc_after,
                        "relative_wind_deg": leg.relative_wind_deg,
                    }
                )
            else:
                legs.append(
                    {
                        "kind": "stop",
                        "station": leg.station,
                        "arrive_s": leg.arrive_s,
                        "wait_s": leg.wait_s,
                        "charge_s": leg.charge_s,
                        "depart_s": leg.depart_s,
                        "pad": leg.pad,
                        "soc_before": leg.soc_before,
                        "soc_after": leg.soc_after,
                    }
                )
        finite = self.delivered
        return {
            "planner": self.planner,
            "request": self.request.id,
            "source": self.request.source,
            "destination": self.request.destination,
            "status": self.status,
            "reason": self.reason,
            "delivery_time_s": self.delivery_time_s if finite else None,
            "energy_j": self.energy_j if finite else None,
            "stops": self.n_stops,
            "route": list(self.route),
            "legs": legs,
            "compute_ms": self.compute_ms,
            "proven_optimal": self.proven_optimal,
        }
