"""What one server worker plans with: network, drone, wind, and a shared pricing context.

Built once per worker from :class:`~skyroute.service.settings.ServiceSettings`; every request
gets the same :class:`~skyroute.model.evaluate.Context` over its own database calendar (the
segment price caches are shared, the calendar is not).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from skyroute.errors import ValidationError
from skyroute.io.geojson import load_network
from skyroute.model.airspace import AirspaceCalendar
from skyroute.model.crossings import Crossings, find_crossings
from skyroute.model.drones import DroneSpec, load_drone
from skyroute.model.evaluate import Context
from skyroute.model.levels import levelled
from skyroute.model.network import Network
from skyroute.model.pads import PadCalendar
from skyroute.model.plan import Plan
from skyroute.model.request import Request, validate_request
from skyroute.model.wind import ConstantWind, Wind, WindSeries
from skyroute.planners import get_planner, planner_names
from skyroute.service.settings import ServiceSettings

CHARGING = ("full", "partial")
"""Charging policies a request may ask for (``partial`` only with the optimal planner)."""


@dataclass(frozen=True, slots=True)
class Order:
    """A delivery asked for: the request and how to plan it.

    Attributes
    ----------
    request
        Source, destination, release time [s since the Unix epoch] and payload [kg].
    planner
        Registered planner name.
    charging
        ``"full"`` or ``"partial"``.
    """

    request: Request
    planner: str = "optimal"
    charging: str = "full"


@dataclass(eq=False)
class PlanningState:
    """Network, drone and wind of one worker, and the context whose caches they share.

    Attributes
    ----------
    settings
        The settings it was built from.
    network
        The network (already scaled by ``settings.distance_scale``).
    drone
        The drone flown.
    wind
        The wind over time.
    context
        Pricing context over an empty calendar; :meth:`plan` swaps in a calendar per request.
    crossings
        The network's crossing points (airspace resources, found once).
    """

    settings: ServiceSettings
    network: Network
    drone: DroneSpec
    wind: Wind
    context: Context
    crossings: Crossings

    @classmethod
    def from_settings(cls, settings: ServiceSettings) -> PlanningState:
        """Load the network, drone and wind named by the settings."""
        network = load_network(settings.network)
        if settings.distance_scale != 1.0:
            network = network.scaled(settings.distance_scale)
        network = levelled(network, settings.levels, settings.level_spacing_m)
        drone = load_drone(settings.drone, settings.energy_model)
        wind: Wind = (
            WindSeries.from_csv(settings.wind_file)
            if settings.wind_file
            else ConstantWind(settings.wind_speed_mps, settings.wind_from_deg)
        )
        context = Context(network, drone, wind)
        return cls(settings, network, drone, wind, context, find_crossings(network))

    def check(self, order: Order) -> None:
        """Validate an order with the model's own rules (field named in the message).

        Raises
        ------
        ValidationError, StationNotFound
            For a bad request, an unknown planner or a charging policy the planner lacks.
        """
        if order.planner not in planner_names():
            raise ValidationError(
                f"planner: unknown name {order.planner!r}; valid names: "
                f"{', '.join(planner_names())}"
            )
        if order.charging not in CHARGING:
            raise ValidationError(
                f"charging: got {order.charging!r}, expected one of {', '.join(CHARGING)}"
            )
        if order.charging != "full" and order.planner != "optimal":
            raise ValidationError(
                f"charging: {order.charging!r} is planned only by the optimal planner, "
                f"got planner {order.planner!r}"
            )
        validate_request(order.request, self.network, self.drone)

    def plan(
        self, order: Order, calendar: PadCalendar, airspace: AirspaceCalendar | None = None
    ) -> Plan:
        """Plan an order against a pad calendar and, if given, around the booked flights of
        ``airspace`` (nothing is reserved)."""
        self.check(order)
        options = {"charging": order.charging} if order.planner == "optimal" else {}
        planner = get_planner(order.planner, **options)
        return planner.plan(self.context.with_calendar(calendar, airspace), order.request)

    def warm_up(self) -> None:
        """Plan one request so compiled kernels are loaded before the first real one."""
        from skyroute.model.pads import MemoryPadCalendar

        net = self.network
        for u in range(net.n_stations):
            for k in range(net.out_segments(u).start, net.out_segments(u).stop):
                v = int(net.segments.dst[k])
                if net.pads[v] >= 1:
                    request = Request("warm-up", net.ids[u], net.ids[v], 0.0, 0.0)
                    calendar = MemoryPadCalendar.for_network(net.pads)
                    self.plan(Order(request), calendar)
                    return


def finite_or_none(value: float) -> float | None:
    """``value`` if finite, else None (JSON has no infinity)."""
    return value if math.isfinite(value) else None
