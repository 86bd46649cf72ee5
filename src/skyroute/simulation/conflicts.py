"""In-air conflicts: drones of one fleet too close in time on a segment, a station or a crossing.

The pad calendars keep drones apart on the ground; nothing in the seed's model keeps them apart
in the air. Two drones **conflict** on a segment when, at some point of it, they pass within
the headway ``h`` of each other. A segment is one straight line flown both ways (u->v and
v->u at the same altitude), so:

* **same direction**: at constant ground speed the gap in passing times is the same all along
  (the difference of the departure times when both fly equally fast); a conflict when it is
  below ``h`` somewhere on the segment;
* **head-on** (opposite directions): the passing-time difference changes sign along the segment
  when both are on it at once, i.e. they meet; a conflict when they meet or pass an end of the
  segment within ``h`` of each other.

Each flight's passing time is linear along the segment, so the difference of two flights'
passing times is linear too and its smallest absolute value is at an end unless it changes
sign. Only flights of different plans count (a plan never meets itself), and only within one
planner's fleet: every planner flies its own copy of the request stream.

The default headway, :data:`DEFAULT_HEADWAY_S`, is 5 s: at the paper preset's 15 m/s, 75 m,
the 50 m separation minimum used in the BlueSky cross-check
(:data:`skyroute.io.bluesky.SEPARATION_M`) plus a margin for timing errors of real flights.
A gap short of the headway by less than :data:`~skyroute.model.airspace.TIME_TOLERANCE_S`
(rounding) is not a conflict. :func:`fleet_conflicts` also counts drones passing one station
or one crossing of two segments within the headway, by the rules of the airspace calendar
(:mod:`skyroute.model.airspace`) that deconfliction keeps. On a network with flight levels
(:mod:`skyroute.model.levels`) both counts follow the levels: the two directions of a segment
are two levels (no head-on), and a crossing is shared only by directions on one level.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

from skyroute.errors import ValidationError
from skyroute.model.airspace import (
    DEFAULT_HEADWAY_S,
    TIME_TOLERANCE_S,
    ConflictKind,
    MemoryAirspaceCalendar,
    leg_conflicts,
)
from skyroute.model.network import Network
from skyroute.model.plan import Plan

__all__ = [
    "DEFAULT_HEADWAY_S",
    "ConflictSummary",
    "FleetConflict",
    "SegmentConflict",
    "conflicts_section",
    "fleet_conflicts",
    "segment_conflicts",
    "summarise_conflicts",
]

Kind = Literal["same-direction", "head-on"]


@dataclass(frozen=True, slots=True)
class SegmentConflict:
    """Two drones on one segment within the headway.

    Attributes
    ----------
    planner
        Fleet (planner) both belong to.
    segment
        The two station ids, sorted (with two or more flight levels: as flown, the
        direction is its own level).
    request_a, request_b
        The two plans' requests (``request_a`` departs onto the segment first).
    time_s
        When the first of them enters the segment [s].
    gap_s
        Smallest passing-time difference along the segment (0 when they meet) [s].
    kind
        ``"same-direction"`` or ``"head-on"``.
    """

    planner: str
    segment: tuple[str, str]
    request_a: str
    request_b: str
    time_s: float
    gap_s: float
    kind: Kind


@dataclass(frozen=True, slots=True)
class ConflictSummary:
    """One fleet's in-air conflicts.

    Attributes
    ----------
    planner
        Fleet.
    deliveries
        Delivered plans.
    conflicts
        Segment encounters within the headway.
    head_on
        Of which head-on.
    drone_pairs
        Distinct pairs of plans with at least one conflict.
    headway_s
        Headway used [s].
    at_stations, at_crossings
        Passes of one station, or of one crossing of two segments, within the headway
        (None when not counted: no network given).
    """

    planner: str
    deliveries: int
    conflicts: int
    head_on: int
    drone_pairs: int
    headway_s: float
    at_stations: int | None = None
    at_crossings: int | None = None

    @property
    def per_1000(self) -> float:
        """Conflicts per 1000 deliveries (NaN without deliveries)."""
        return 1000.0 * self.conflicts / self.deliveries if self.deliveries else math.nan


def _check_headway(headway_s: float) -> None:
    if not math.isfinite(headway_s) or headway_s <= 0:
        raise ValidationError(f"headway_s: got {headway_s!r}, expected a finite number > 0")


def segment_conflicts(
    plans: Sequence[Plan],
    headway_s: float = DEFAULT_HEADWAY_S,
    planner: str | None = None,
    network: Network | None = None,
) -> list[SegmentConflict]:
    """Conflicts among the delivered ``plans`` of one fleet, ordered by time.

    Parameters
    ----------
    plans
        One planner's plans (unsuccessful ones fly nothing).
    headway_s
        Smallest allowed passing-time difference [s].
    planner
        Name recorded in the results (default: the first plan's planner).
    network
        The network flown; on one with two or more flight levels
        (:mod:`skyroute.model.levels`) the two directions of a segment fly different levels
        and never meet head-on (None: one altitude band per segment).
    """
    _check_headway(headway_s)
    name = planner if planner is not None else (plans[0].planner if plans else "")
    lv = network.levels if network is not None else None
    directed = lv is not None and lv.directed_corridors
    # (depart, arrive, forward?, plan index) per undirected segment
    by_segment: dict[tuple[str, str], list[tuple[float, float, bool, int]]] = defaultdict(list)
    for i, plan in enumerate(plans):
        if not plan.delivered:
            continue
        for f in plan.flights:
            key = (
                (f.origin, f.target)
                if f.origin <= f.target or directed
                else (f.target, f.origin)
            )
            by_segment[key].append((f.depart_s, f.arrive_s, f.origin == key[0], i))
    found: list[SegmentConflict] = []
    for key, flights in by_segment.items():
        flights.sort()
        for a in range(len(flights)):
            da, aa, fwd_a, ia = flights[a]
            for b in range(a + 1, len(flights)):
                db, ab, fwd_b, ib = flights[b]
                if db >= aa + headway_s:
                    break  # sorted by departure: no later flight comes closer
                if ia == ib:
                    continue
                gap = _min_gap(da, aa, fwd_a, db, ab, fwd_b)
                if gap < headway_s - TIME_TOLERANCE_S:
                    found.append(
                        SegmentConflict(
                            planner=name,
                            segment=key,
                            request_a=plans[ia].request.id,
                            request_b=plans[ib].request.id,
                            time_s=da,
                            gap_s=gap,
                            kind="same-direction" if fwd_a == fwd_b else "head-on",
                        )
                    )
    found.sort(key=lambda c: (c.time_s, c.segment, c.request_a, c.request_b))
    return found


@dataclass(frozen=True, slots=True)
class FleetConflict:
    """Two drones of one fleet within the headway on one resource of the airspace.

    Attributes
    ----------
    planner
        Fleet.
    request_a, request_b
        The earlier-planned plan's request and the later one's.
    resource
        ``"corridor A-B"``, ``"station A"`` or ``"crossing A-B x C-D"``.
    kind
        ``"same-direction"``, ``"head-on"``, ``"station"`` or ``"crossing"``.
    time_s
        Departure of the later plan's leg that meets it [s].
    """

    planner: str
    request_a: str
    request_b: str
    resource: str
    kind: ConflictKind
    time_s: float


def fleet_conflicts(
    plans: Sequence[Plan],
    network: Network,
    headway_s: float = DEFAULT_HEADWAY_S,
    planner: str | None = None,
) -> list[FleetConflict]:
    """Every pair of one fleet's delivered plans that meet on a corridor, station or crossing.

    Each plan's legs are checked against the legs of the plans before it (in the given order),
    one conflict per leg and booked item met.
    """
    _check_headway(headway_s)
    name = planner if planner is not None else (plans[0].planner if plans else "")
    air = MemoryAirspaceCalendar.for_network(network, headway_s)
    found: list[FleetConflict] = []
    for plan in plans:
        if not plan.delivered:
            continue
        legs = [
            (
                network.segment_index(network.index(f.origin), network.index(f.target)),
                f.depart_s,
                f.arrive_s,
            )
            for f in plan.flights
        ]
        for k, d0, d1 in legs:
            for c in leg_conflicts(air, k, d0, d1, ignore=plan.request.id):
                found.append(FleetConflict(name, c.owner, plan.request.id, c.resource, c.kind, d0))
        air.book(plan.request.id, legs, check=False)
    return found


def _min_gap(da: float, aa: float, fwd_a: bool, db: float, ab: float, fwd_b: bool) -> float:
    """Smallest |passing-time difference| of two flights along one segment [s]."""
    # Passing time at fraction x of the segment (from its first station), for x = 0 and 1.
    ta0, ta1 = (da, aa) if fwd_a else (aa, da)
    tb0, tb1 = (db, ab) if fwd_b else (ab, db)
    d0, d1 = ta0 - tb0, ta1 - tb1
    if d0 == 0.0 or d1 == 0.0 or (d0 < 0.0) != (d1 < 0.0):
        return 0.0
    return min(abs(d0), abs(d1))


def summarise_conflicts(
    plans_by_planner: Mapping[str, Sequence[Plan]],
    headway_s: float = DEFAULT_HEADWAY_S,
    network: Network | None = None,
) -> list[ConflictSummary]:
    """Per planner: deliveries, segment and head-on conflicts, distinct drone pairs, and with
    ``network`` the station and crossing conflicts too."""
    out = []
    for name, plans in plans_by_planner.items():
        found = segment_conflicts(plans, headway_s, planner=name, network=network)
        pairs = {frozenset((c.request_a, c.request_b)) for c in found}
        stations = crossings = None
        if network is not None:
            points = [
                c
                for c in fleet_conflicts(plans, network, headway_s, planner=name)
                if c.kind in ("station", "crossing")
            ]
            stations = sum(1 for c in points if c.kind == "station")
            crossings = len(points) - stations
        out.append(
            ConflictSummary(
                planner=name,
                deliveries=sum(1 for p in plans if p.delivered),
                conflicts=len(found),
                head_on=sum(1 for c in found if c.kind == "head-on"),
                drone_pairs=len(pairs),
                headway_s=headway_s,
                at_stations=stations,
                at_crossings=crossings,
            )
        )
    return out


def conflicts_section(
    plans_by_planner: Mapping[str, Sequence[Plan]],
    headway_s: float = DEFAULT_HEADWAY_S,
    network: Network | None = None,
    deconflicted: bool = False,
) -> str:
    """The report's Markdown section on in-air conflicts."""
    rows = summarise_conflicts(plans_by_planner, headway_s, network)
    points = network is not None
    said = (
        "The fleets were deconflicted: every plan kept clear of the flights booked before it."
        if deconflicted
        else "The plans ignore each other in the air; these are the encounters an operator "
        "would have to separate."
    )
    lines = [
        "## In-air conflicts",
        "",
        f"Pairs of drones of one fleet on the same segment within a {headway_s:g} s headway "
        "(same direction, or head-on: meeting on the segment)"
        + (", and passes of one station or one crossing within it" if points else "")
        + f". {said}",
        "",
        "| planner | deliveries | conflicts | head-on | drone pairs | per 1000 deliveries |"
        + (" at stations | at crossings |" if points else ""),
        "|---|---|---|---|---|---|" + ("---|---|" if points else ""),
    ]
    for r in rows:
        per = f"{r.per_1000:.1f}" if r.deliveries else "-"
        extra = f" {r.at_stations} | {r.at_crossings} |" if points else ""
        lines.append(
            f"| {r.planner} | {r.deliveries} | {r.conflicts} | {r.head_on} | {r.drone_pairs} "
            f"| {per} |{extra}"
        )
    return "\n".join(lines) + "\n"

