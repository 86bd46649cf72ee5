"""The planning context and the one plan evaluator.

Every planner proposes a route (a walk: node repeats allowed) and stop decisions; only
:func:`evaluate` turns them into a :class:`~skyroute.model.plan.Plan` (SPEC section 5). A flight leg
is priced with the wind in force at its departure time; a stop waits for the earliest pad that
fits the whole charge; the battery may never fall below the reserve on arrival at a node.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from skyroute.model.airspace import AirspaceCalendar, leg_conflicts
from skyroute.model.drones import DroneSpec
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar, PadCalendar, earliest_stay
from skyroute.model.plan import Flight, Leg, Plan, Stop
from skyroute.model.pricing import SegmentPrices, price_segments
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, Wind

_CACHE_INPUTS = frozenset({"network", "drone", "wind"})
"""Context attributes the price and memo caches depend on."""

SOC_TOLERANCE = 1e-9
"""Slack on the reserve check, absorbing rounding in sums of energies (fraction of capacity)."""

MEMO_ENTRIES = 1024
"""Values a context's memo keeps (:meth:`Context.memo`)."""

_MISSING = object()
"""What :meth:`Context.memo` finds for a key it has not computed."""


@dataclass(eq=False)
class Context:
    """Everything a plan depends on besides the request: the network state.

    Parameters
    ----------
    network
        Stations, segments and distance scale.
    drone
        Drone type flown.
    wind
        Wind over time.
    calendar
        Pad reservations (empty by default).
    hover_while_waiting
        If True a waiting drone hovers and drains hover power; by default it waits landed.
    airspace
        Booked flights a plan must not meet (None: the air is not checked, as in the seed's
        model).

    Notes
    -----
    The price and memo caches are not constructor fields: they depend on the network, the
    drone and the wind, so ``dataclasses.replace(ctx, wind=...)`` (or ``drone=``,
    ``network=``) starts with empty caches, and assigning one of those three attributes
    empties them. Within one context the prices are keyed by payload and wind state.
    """

    network: Network
    drone: DroneSpec
    wind: Wind = field(default_factory=ConstantWind)
    calendar: PadCalendar | None = None
    hover_while_waiting: bool = False
    airspace: AirspaceCalendar | None = None
    _prices: dict[tuple[float, int], SegmentPrices] = field(
        default_factory=dict, init=False, repr=False
    )
    _single: dict[tuple[float, int], dict[int, tuple[float, float, bool, float]]] = field(
        default_factory=dict, init=False, repr=False
    )
    _memo: dict[Hashable, Any] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.calendar is None:
            self.calendar = MemoryPadCalendar.for_network(self.network.pads)

    def __setattr__(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)
        if name in _CACHE_INPUTS and "_memo" in self.__dict__:
            self._clear_caches()

    def _clear_caches(self) -> None:
        object.__setattr__(self, "_prices", {})
        object.__setattr__(self, "_single", {})
        object.__setattr__(self, "_memo", {})

    @property
    def pads(self) -> PadCalendar:
        """The pad calendar (never None after construction)."""
        assert self.calendar is not None
        return self.calendar

    def prices(self, payload_kg: float, t_s: float) -> SegmentPrices:
        """Every segment priced for this payload and the wind in force at ``t_s`` (cached)."""
        key = (float(payload_kg), self.wind.state_at(t_s))
        cached = self._prices.get(key)
        if cached is None:
            speed, from_deg = self.wind.at(t_s)
            seg = self.network.segments
            cached = price_segments(
                self.drone,
                self.network.length_m,
                seg.heading_rad,
                seg.climb_m,
                payload_kg,
                speed,
                from_deg,
            )
            self._prices[key] = cached
        return cached

    def cached_prices(self, payload_kg: float, t_s: float) -> SegmentPrices | None:
        """The whole-network prices for this payload and wind if already computed, else None."""
        return self._prices.get((float(payload_kg), self.wind.state_at(t_s)))

    def segment(self, payload_kg: float, t_s: float, k: int) -> tuple[float, float, bool, float]:
        """``(time_s, energy_j, feasible, relative_wind_deg)`` of one segment departing at ``t_s``.

        Uses the whole-network prices when they are cached; otherwise prices just this segment
        (a plan on a large network touches few of its segments), switching to whole-network
        pricing once many single segments were asked for under the same payload and wind.
        """
        key = (float(payload_kg), self.wind.state_at(t_s))
        full = self._prices.get(key)
        if full is None:
            single = self._single.setdefault(key, {})
            hit = single.get(k)
            if hit is not None:
                return hit
            if len(single) * 8 < self.network.n_segments:
                speed, from_deg = self.wind.at(t_s)
                seg = self.network.segments
                p = price_segments(
                    self.drone,
                    self.network.length_m[k : k + 1],
                    seg.heading_rad[k : k + 1],
                    seg.climb_m[k : k + 1],
                    payload_kg,
                    speed,
                    from_deg,
                )
                hit = (
                    float(p.time_s[0]),
                    float(p.energy_j[0]),
                    bool(p.feasible[0]),
                    float(p.relative_wind_deg[0]),
                )
                single[k] = hit
                return hit
            full = self.prices(payload_kg, t_s)
        return (
            float(full.time_s[k]),
            float(full.energy_j[k]),
            bool(full.feasible[k]),
            float(full.relative_wind_deg[k]),
        )

    def memo(self, key: Hashable, compute: Callable[[], Any]) -> Any:
        """A value that depends only on the network, drone and wind, computed once.

        At most :data:`MEMO_ENTRIES` are kept (the oldest goes first): the memo is shared by
        every context :meth:`with_calendar` makes, for as long as a planning service runs,
        and its keys hold request values (payloads, endpoints).
        """
        memo = self._memo
        found = memo.get(key, _MISSING)
        if found is _MISSING:
            found = compute()
            if len(memo) >= MEMO_ENTRIES:
                with contextlib.suppress(KeyError, RuntimeError, StopIteration):
                    del memo[next(iter(memo))]  # another thread may be at it too
            memo[key] = found
        return found

    @property
    def airspace_busy(self) -> bool:
        """True when the context has booked flights to keep clear of."""
        return self.airspace is not None and not self.airspace.is_empty()

    def with_calendar(
        self, calendar: PadCalendar, airspace: AirspaceCalendar | None = None
    ) -> Context:
        """The same context over other calendars (sharing the price cache and the memo, which
        depend on neither the pads nor the booked flights)."""
        other = Context(
            self.network, self.drone, self.wind, calendar, self.hover_while_waiting, airspace
        )
        object.__setattr__(other, "_prices", self._prices)
        object.__setattr__(other, "_single", self._single)
        object.__setattr__(other, "_memo", self._memo)
        return other


def unsuccessful(request: Request, planner: str, reason: str) -> Plan:
    """A plan for a request no route can serve (nothing to fly, so nothing to evaluate)."""
    return _fail(request, planner, reason, [], [])


def _fail(
    request: Request, planner: str, reason: str, legs: list[Leg], route: Sequence[str]
) -> Plan:
    return Plan(
        request=request,
        planner=planner,
        status="unsuccessful",
        reason=reason,
        legs=tuple(legs),
        route=tuple(route),
    )


def leg_cost(
    ctx: Context, payload_kg: float, t_s: float, k: int, from_landed: bool, lands: bool
) -> tuple[float, float] | None:
    """Time [s] and energy [J] of flying segment ``k`` departing at ``t_s``.

    The energy includes a take-off if the drone departs landed and a landing if it lands at
    the end. ``None`` if the wind makes the segment infeasible.
    """
    time_s, energy_j, feasible, _ = ctx.segment(payload_kg, t_s, k)
    if not feasible:
        return None
    drone = ctx.drone
    e = energy_j + (drone.takeoff_j if from_landed else 0.0) + (drone.landing_j if lands else 0.0)
    return time_s, e


def evaluate(
    ctx: Context,
    request: Request,
    route: Sequence[int],
    stops: Mapping[int, float] | None = None,
    planner: str = "",
    departures: Mapping[int, float] | None = None,
) -> Plan:
    """Fly a route with the given stops and return the resulting plan.

    Parameters
    ----------
    ctx
        Network state: network, drone, wind, pad calendar.
    request
        The request (its source and destination must be the route's ends).
    route
        Station indices visited in order, source first, destination last; repeats allowed.
    stops
        Route position -> state of charge to charge up to at that position (positions
        ``1 .. len(route) - 2``). Positions not listed are flown through without landing.
    planner
        Name recorded in the plan.
    departures
        Route position -> earliest departure requested there [s]: position 0 delays the
        take-off at the source (a ground delay), a stop position holds the drone on its pad
        after charging (docs/model.md, airspace). Flown-through positions cannot hold.

    Returns
    -------
    Plan
        Delivered, or unsuccessful with the reason (no segment, wind, battery depletion,
        no pad, airspace). The request starts with a full battery at its release time.
    """
    net, drone = ctx.network, ctx.drone
    stops = dict(stops or {})
    ids = [net.ids[i] for i in route]
    legs: list[Leg] = []
    if (
        len(route) < 2
        or net.ids[route[0]] != request.source
        or net.ids[route[-1]] != request.destination
    ):
        return _fail(
            request, planner, "no route: the route must run from source to destination", legs, ids
        )
    for pos in stops:
        if not 0 < pos < len(route) - 1:
            return _fail(
                request,
                planner,
                f"bad stop position {pos}: stops are made only at intermediate route positions",
                legs,
                ids,
            )
    holds = dict(departures or {})
    for pos in holds:
        if pos != 0 and pos not in stops:
            return _fail(
                request,
                planner,
                f"bad departure position {pos}: a drone waits only at its source or at a stop",
                legs,
                ids,
            )
    capacity = drone.capacity_j
    reserve = drone.reserve_fraction
    mass = drone.empty_mass_kg + request.payload_kg
    t = max(float(request.release_s), holds.get(0, -math.inf))
    soc = 1.0
    landed = True
    energy = 0.0
    last = len(route) - 1
    for i in range(last):
        u, v = route[i], route[i + 1]
        k = net.segment_index(u, v)
        if k < 0:
            return _fail(
                request,
                planner,
                f"no segment: {net.ids[u]}->{net.ids[v]} is not a line-of-sight segment",
                legs,
                ids,
            )
        lands = i + 1 == last or (i + 1) in stops
        cost = leg_cost(ctx, request.payload_kg, t, k, landed, lands)
        if cost is None:
            return _fail(
                request,
                planner,
                f"wind: the commanded speed cannot be held on {net.ids[u]}->{net.ids[v]}",
                legs,
                ids,
            )
        dt, e = cost
        soc_after = soc - e / capacity
        rel = ctx.segment(request.payload_kg, t, k)[3]
        legs.append(
            Flight(
                net.ids[u], net.ids[v], t, t + dt, float(net.length_m[k]), e, soc, soc_after, rel
            )
        )
        energy += e
        if soc_after < reserve - SOC_TOLERANCE:
            return _fail(
                request,
                planner,
                f"battery depletion: {net.ids[u]}->{net.ids[v]} "
                f"arrives at SoC {soc_after:.3f}, below the reserve {reserve:.3f}",
                legs,
                ids,
            )
        t, soc, landed = t + dt, soc_after, lands
        if (i + 1) in stops:
            target = min(max(stops[i + 1], soc), drone.charging.full_soc)
            stop = make_stop(ctx, v, t, soc, target, mass, holds.get(i + 1, -math.inf))
            if isinstance(stop, str):
                return _fail(request, planner, stop, legs, ids)
            legs.append(stop)
            energy += stop.wait_energy_j
            t, soc = stop.depart_s, stop.soc_after
    met = airspace_conflict(ctx, legs)
    if met:
        return _fail(request, planner, met, legs, ids)
    return Plan(
        request=request,
        planner=planner,
        status="delivered",
        reason="",
        legs=tuple(legs),
        route=tuple(ids),
        delivery_time_s=t - request.release_s,
        energy_j=energy,
    )


def airspace_conflict(ctx: Context, legs: Sequence[Leg]) -> str:
    """The first booked flight the legs meet, as an ``airspace: ...`` reason, or ``""``."""
    if not ctx.airspace_busy:
        return ""
    assert ctx.airspace is not None
    net = ctx.network
    for leg in legs:
        if not isinstance(leg, Flight):
            continue
        k = net.segment_index(net.index(leg.origin), net.index(leg.target))
        met = leg_conflicts(ctx.airspace, k, leg.depart_s, leg.arrive_s)
        if met:
            c = met[0]
            return (
                f"airspace: {leg.origin}->{leg.target} departing at {leg.depart_s:.1f} s meets "
                f"booked flight {c.owner} ({c.kind}, {c.resource})"
            )
    return ""


def make_stop(
    ctx: Context,
    station: int,
    t: float,
    soc: float,
    target: float,
    mass_kg: float,
    depart_s: float = -math.inf,
) -> Stop | str:
    """A stop at ``station`` landing at ``t`` [s] with ``soc``, charging up to ``target``.

    The charge starts at the earliest time a pad can take the whole stay: the charge and, when
    ``depart_s`` is later than the charge's end, the hold on the pad until ``depart_s``
    (docs/model.md). Returns the reason as a string when the stop is impossible (no pad, or
    the battery drains while hovering).
    """
    if depart_s > t and not ctx.hover_while_waiting:
        return _holding_stop(ctx, station, t, soc, target, depart_s)
    net, drone = ctx.network, ctx.drone
    pads = ctx.pads
    sid = net.ids[station]
    if pads.pad_count(station) < 1:
        return f"no pad: station {sid} has no recharging pad"
    if target <= soc:
        return Stop(sid, t, 0.0, 0.0, t, -1, soc, soc, charge_start_s=t)
    duration = drone.charging.charge_time_s(soc, target)
    start, pad = pads.earliest_start(station, t, duration)
    wait_energy = 0.0
    soc_start = soc
    if ctx.hover_while_waiting and start > t:
        hover_w = float(np.asarray(drone.energy_model.hover_power_w(mass_kg)))
        # Hovering drains the battery, which lengthens the charge: iterate to a fixed point.
        # The starts never decrease and are reservation ends, so this settles.
        for _ in range(100_000):
            wait_energy = hover_w * (start - t)
            soc_start = soc - wait_energy / drone.capacity_j
            duration = drone.charging.charge_time_s(soc_start, target)
            new_start, pad = pads.earliest_start(station, t, duration)
            if new_start == start or not math.isfinite(new_start):
                break
            start = new_start
        else:
            return f"no pad: the hovering wait for a pad at {sid} does not settle"
        if soc_start < drone.reserve_fraction - SOC_TOLERANCE:
            return (
                f"battery depletion: hovering {start - t:.0f} s for a pad at {sid} drains "
                f"the battery to SoC {soc_start:.3f}"
            )
    if not math.isfinite(start):
        return f"no pad: no pad at {sid} can take a {duration:.0f} s charge"
    return Stop(
        sid,
        t,
        start - t,
        duration,
        start + duration,
        pad,
        soc,
        target,
        wait_energy_j=wait_energy,
        charge_start_s=start,
    )


def _holding_stop(
    ctx: Context, station: int, t: float, soc: float, target: float, depart_s: float
) -> Stop | str:
    """A landed stop that charges to ``target`` and holds on its pad until ``depart_s``."""
    sid = ctx.network.ids[station]
    if ctx.pads.pad_count(station) < 1:
        return f"no pad: station {sid} has no recharging pad"
    target = max(target, soc)
    duration = ctx.drone.charging.charge_time_s(soc, target) if target > soc else 0.0
    start, pad = earliest_stay(ctx.pads, station, t, duration, depart_s)
    if not math.isfinite(start):
        return f"no pad: no pad at {sid} is free for a {duration:.0f} s charge and a hold"
    end = start + duration
    depart = max(end, depart_s)
    return Stop(
        sid,
        t,
        start - t,
        duration,
        depart,
        pad,
        soc,
        target,
        charge_start_s=start,
        hold_s=depart - end,
    )
