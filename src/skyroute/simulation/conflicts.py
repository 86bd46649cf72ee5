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

import numpy as np
from numpy.typing import NDArray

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
    "CloseApproach",
    "close_approaches",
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


SEPARATION_M = 50.0
"""Horizontal separation minimum of the planned-track check [m] (the BlueSky cross-check's)."""
VERTICAL_SEPARATION_M = 15.0
"""Vertical separation minimum of the planned-track check [m] (the BlueSky cross-check's)."""

Where = Literal["corridor", "station", "crossing"]


@dataclass(frozen=True, slots=True)
class CloseApproach:
    """Two planned legs of one fleet closer than both separation minima at once.

    Attributes
    ----------
    request_a, request_b
        The two plans' requests (in the order of the plans).
    leg_a, leg_b
        The legs, ``"S01->S02"``.
    where
        ``"corridor"`` (one segment, either direction), ``"station"`` (two segments with a
        common station) or ``"crossing"`` (no common station).
    time_s
        When they are closest horizontally while vertically too close [s].
    horizontal_m, vertical_m
        Their horizontal and vertical distance then [m].
    """

    request_a: str
    request_b: str
    leg_a: str
    leg_b: str
    where: Where
    time_s: float
    horizontal_m: float
    vertical_m: float


def _tracks(
    plans: Sequence[Plan], network: Network
) -> list[tuple[float, float, NDArray[np.float64], NDArray[np.float64], int, str, str, str]]:
    """Per leg: start, end [s], position at start and velocity (x, y, z) [m, m/s], plan index,
    request id, origin and target."""
    from skyroute.model.levels import leg_cruise_altitude_m

    scale = network.distance_scale
    out = []
    for i, plan in enumerate(plans):
        if not plan.delivered:
            continue
        for f in plan.flights:
            u, v = network.index(f.origin), network.index(f.target)
            k = network.segment_index(u, v)
            cruise = leg_cruise_altitude_m(network, k) if k >= 0 else network.cruise_altitude_m
            z0 = float(network.altitude_m[u]) if cruise is None else cruise
            z1 = float(network.altitude_m[v]) if cruise is None else cruise
            p0 = np.array([network.x[u] * scale, network.y[u] * scale, z0])
            p1 = np.array([network.x[v] * scale, network.y[v] * scale, z1])
            d = f.arrive_s - f.depart_s
            vel = (p1 - p0) / d if d > 0 else np.zeros(3)
            out.append((f.depart_s, f.arrive_s, p0, vel, i, plan.request.id, f.origin, f.target))
    out.sort(key=lambda r: (r[0], r[4]))
    return out


def close_approaches(
    plans: Sequence[Plan],
    network: Network,
    separation_m: float = SEPARATION_M,
    vertical_separation_m: float = VERTICAL_SEPARATION_M,
) -> list[CloseApproach]:
    """Pairs of one fleet's planned legs closer than ``separation_m`` horizontally while
    closer than ``vertical_separation_m`` vertically, found exactly on the planned tracks.

    Each leg is flown at constant velocity from its start station to its end station over
    ``[depart_s, arrive_s]`` at the export's positions (offsets from the projection centre
    times the distance scale): at its level's altitude on a network with flight levels
    (:func:`skyroute.model.levels.leg_cruise_altitude_m`), at the cruise altitude, or along the
    line between the rooftops. Climbs and descents at the stations take no time (as in the
    flight times). Two legs' relative position is then linear in time: the times their
    vertical distance is below the minimum are one interval, and on it the horizontal distance
    is smallest at the vertex of a quadratic or an end. One approach per pair of legs of two
    different plans.
    """
    for label, value in (
        ("separation_m", separation_m),
        ("vertical_separation_m", vertical_separation_m),
    ):
        if not math.isfinite(value) or value <= 0:
            raise ValidationError(f"{label}: got {value!r}, expected a finite number > 0 [m]")
    tracks = _tracks(plans, network)
    found: list[CloseApproach] = []
    for a in range(len(tracks)):
        ta0, ta1, pa, va, ia, ra, oa, da = tracks[a]
        for b in range(a + 1, len(tracks)):
            tb0, tb1, pb, vb, ib, rb, ob, db = tracks[b]
            if tb0 >= ta1:
                break
            if ia == ib:
                continue
            hit = _closest(ta0, ta1, pa, va, tb0, tb1, pb, vb, vertical_separation_m)
            if hit is None or hit[1] >= separation_m:
                continue
            t, horizontal, vertical = hit
            shared = {oa, da} & {ob, db}
            where: Where = (
                "corridor" if {oa, da} == {ob, db} else "station" if shared else "crossing"
            )
            first, second = (a, b) if ia < ib else (b, a)
            found.append(
                CloseApproach(
                    tracks[first][5],
                    tracks[second][5],
                    f"{tracks[first][6]}->{tracks[first][7]}",
                    f"{tracks[second][6]}->{tracks[second][7]}",
                    where,
                    t,
                    horizontal,
                    vertical,
                )
            )
    return found


def _closest(
    ta0: float,
    ta1: float,
    pa: NDArray[np.float64],
    va: NDArray[np.float64],
    tb0: float,
    tb1: float,
    pb: NDArray[np.float64],
    vb: NDArray[np.float64],
    vertical_m: float,
) -> tuple[float, float, float] | None:
    """``(time, horizontal, vertical)`` of the horizontally closest moment of two legs while
    their vertical distance is below ``vertical_m``, or None if it never is."""
    lo, hi = max(ta0, tb0), min(ta1, tb1)
    if hi < lo:
        return None
    # relative position r(t) = r0 + w (t - lo)
    r0 = (pa + va * (lo - ta0)) - (pb + vb * (lo - tb0))
    w = va - vb
    # vertical: |r0z + wz s| < vertical_m for s in [0, hi - lo]
    s0, s1 = 0.0, hi - lo
    if w[2] == 0.0:
        if abs(r0[2]) >= vertical_m:
            return None
    else:
        e0, e1 = sorted(((-vertical_m - r0[2]) / w[2], (vertical_m - r0[2]) / w[2]))
        s0, s1 = max(s0, e0), min(s1, e1)
        if s1 <= s0:
            return None
    wh2 = float(w[0] ** 2 + w[1] ** 2)
    s = s0 if wh2 == 0.0 else min(max(-float(r0[0] * w[0] + r0[1] * w[1]) / wh2, s0), s1)
    r = r0 + w * s
    return lo + s, float(math.hypot(r[0], r[1])), float(abs(r[2]))
