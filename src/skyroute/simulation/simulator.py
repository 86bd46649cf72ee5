"""Fleet simulation: a stream of requests planned one by one against shared pad calendars.

Requests are taken in release order (ties by id); each is planned against the calendar as it
stands, and the stops of a delivered plan are committed as reservations; unsuccessful requests
commit nothing. With deconfliction on, each fleet also books its delivered plans' flights in
an airspace calendar of its own (:mod:`skyroute.model.airspace`), every later plan keeps clear
of them (``optimal`` by its safe-interval search, the other planners by ground delays and pad
holds on their own routes: :class:`~skyroute.planners.deconflict.Deconflicted`). Every
planner runs on its own copy of the same background traffic and the same request stream, so
planners are compared on equal terms.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from skyroute.model.airspace import AirspaceCalendar, MemoryAirspaceCalendar
from skyroute.model.drones import DroneSpec
from skyroute.model.evaluate import Context
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar, PadCalendar, add_background_traffic
from skyroute.model.plan import Plan
from skyroute.model.request import Request
from skyroute.model.wind import Wind
from skyroute.planners.base import Planner
from skyroute.planners.deconflict import Deconflicted
from skyroute.simulation.workload import horizon_s

Progress = Callable[[int, int], None]


@dataclass(frozen=True, slots=True)
class Background:
    """Other operators' use of the pads.

    Attributes
    ----------
    utilisation
        Target busy fraction of every pad, in [0, 1).
    seed
        Seed of the background process.
    mean_charge_s
        Mean length of one background charge [s].
    """

    utilisation: float = 0.2
    seed: int = 0
    mean_charge_s: float = 1800.0


def commit(
    calendar: PadCalendar,
    network: Network,
    plan: Plan,
    airspace: AirspaceCalendar | None = None,
) -> int:
    """Reserve the pads a delivered plan uses (and book its flights in ``airspace``).

    A stop's pad is reserved over ``[charge start, departure)`` (its charge and its hold).
    Returns the number of pad reservations made.
    """
    if not plan.delivered:
        return 0
    if airspace is not None:
        airspace.book(
            plan.request.id,
            [
                (
                    network.segment_index(network.index(f.origin), network.index(f.target)),
                    f.depart_s,
                    f.arrive_s,
                )
                for f in plan.flights
            ],
        )
    made = 0
    for stop in plan.stops:
        if stop.pad < 0 or stop.depart_s <= stop.charge_start_s:
            continue
        calendar.reserve(
            network.index(stop.station),
            stop.pad,
            stop.charge_start_s,
            stop.depart_s,
            owner=plan.request.id,
        )
        made += 1
    return made


def simulate(
    network: Network,
    drone: DroneSpec,
    wind: Wind | Callable[[Request], Wind],
    requests: Sequence[Request],
    planners: Mapping[str, Planner],
    *,
    background: Background | None = None,
    hover_while_waiting: bool = False,
    progress: Progress | None = None,
    headway_s: float | None = None,
) -> dict[str, list[Plan]]:
    """Run every planner over the same request stream; plans in release order per planner.

    Parameters
    ----------
    wind
        One wind for all requests, or a function giving each request its wind (a scenario per
        request, e.g. a sweep over directions).
    progress
        Called as ``progress(done, total)`` after every planned request.
    headway_s
        Deconflict each fleet in the air with this headway [s]; None (default) leaves the air
        unchecked, as in the seed's model.
    """
    order = sorted(requests, key=lambda r: (r.release_s, r.id))
    base = MemoryPadCalendar.for_network(network.pads)
    if background is not None and background.utilisation > 0:
        add_background_traffic(
            base,
            seed=background.seed,
            utilisation=background.utilisation,
            horizon_s=horizon_s(list(order)),
            mean_charge_s=background.mean_charge_s,
        )
    results: dict[str, list[Plan]] = {}
    total = len(order) * len(planners)
    done = 0
    # One context per wind and planner; contexts of the same wind share their price cache.
    first: dict[int, Context] = {}
    # One (costly) protocol check for the whole stream rather than one per request.
    wind_of: Callable[[Request], Wind] = (lambda _: wind) if isinstance(wind, Wind) else wind
    for name, chosen in planners.items():
        calendar = base.copy()
        air = None if headway_s is None else MemoryAirspaceCalendar.for_network(network, headway_s)
        planner = chosen if air is None or name == "optimal" else Deconflicted(chosen)
        contexts: dict[int, Context] = {}
        plans: list[Plan] = []
        for req in order:
            w = wind_of(req)
            ctx = contexts.get(id(w))
            if ctx is None:
                shared = first.get(id(w))
                if shared is None:
                    ctx = Context(network, drone, w, calendar, hover_while_waiting, air)
                    first[id(w)] = ctx
                else:
                    ctx = shared.with_calendar(calendar, air)
                contexts[id(w)] = ctx
            plan = planner.plan(ctx, req)
            commit(calendar, network, plan, air)
            plans.append(plan)
            done += 1
            if progress is not None:
                progress(done, total)
        results[name] = plans
    return results
