"""The airspace calendar: booked flights, and the departures at which a new leg meets none.

Pads keep drones apart on the ground (:mod:`skyroute.model.pads`); this module keeps them
apart in the air (docs/model.md, "Airspace: booked flights never meet"). A leg u->v departing
at ``tau`` with flight time ``d`` passes the fraction ``x`` of its segment at ``tau + x d``.
The resources it uses are the segment's *corridor* (u->v and v->u are one resource), the
*stations* at both ends and every *crossing* on it (:mod:`skyroute.model.crossings`). With the
headway ``h``, two legs of different plans conflict when

* on one corridor in the same direction their passing times differ by less than ``h``
  somewhere along it;
* on one corridor in opposite directions their ``[entry, exit]`` intervals overlap or lie less
  than ``h`` apart (each leg occupies ``[entry, exit + h)``);
* they pass one station or one crossing less than ``h`` apart.

With flight levels (:mod:`skyroute.model.levels`, two or more) each direction of a corridor is
its own resource (:func:`~skyroute.model.levels.corridor_key`) and a crossing is a point of one
level; stations are shared by every level.

Each booked item forbids an open interval of departure times for a new leg of duration ``d``
(:func:`forbidden_departures`); the safe departures are its closed complement
(:func:`safe_departures`), the free intervals of a safe-interval search (Phillips and
Likhachev, "SIPP: Safe interval path planning for dynamic environments", ICRA 2011).

:class:`AirspaceCalendar` is the small interface planners, the simulator and the service use;
:class:`MemoryAirspaceCalendar` keeps it in memory.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right, insort
from collections import defaultdict
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from skyroute.errors import ValidationError
from skyroute.model.crossings import Crossings, find_crossings
from skyroute.model.intervals import safe_within
from skyroute.model.levels import corridor_key
from skyroute.model.network import Network

DEFAULT_HEADWAY_S = 5.0
"""Default headway between two drones [s]: 75 m at 15 m/s, the BlueSky cross-check's 50 m
separation plus a margin for the timing errors of real flights."""

TIME_TOLERANCE_S = 1e-6
"""A gap this much short of the headway still counts as the headway (rounding) [s]."""

ConflictKind = Literal["same-direction", "head-on", "station", "crossing"]


@dataclass(frozen=True, slots=True)
class BookedLeg:
    """One leg of a booked plan.

    Attributes
    ----------
    owner
        Who booked it (a request or booking id).
    segment
        Directed segment index into ``network.segments``.
    depart_s, arrive_s
        Entry into and exit from the segment [s].
    """

    owner: str
    segment: int
    depart_s: float
    arrive_s: float


@dataclass(frozen=True, slots=True)
class AirConflict:
    """A new leg departing inside a forbidden interval of a booked item.

    Attributes
    ----------
    owner
        The booked plan met.
    resource
        What both use: ``"corridor S01-S02"``, ``"station S03"`` or
        ``"crossing S01-S04 x S02-S05"``.
    kind
        ``"same-direction"``, ``"head-on"``, ``"station"`` or ``"crossing"``.
    lo_s, hi_s
        The forbidden departure interval ``(lo_s, hi_s)`` of the new leg [s].
    """

    owner: str
    resource: str
    kind: ConflictKind
    lo_s: float
    hi_s: float


@runtime_checkable
class AirspaceCalendar(Protocol):
    """Booked flights of every corridor and point of one network."""

    @property
    def headway_s(self) -> float:
        """Smallest allowed passing-time difference [s]."""
        ...

    @property
    def network(self) -> Network:
        """The network whose segments the legs fly."""
        ...

    @property
    def crossings(self) -> Crossings:
        """The network's crossing points."""
        ...

    def is_empty(self) -> bool:
        """True when nothing is booked."""
        ...

    def corridor_passes(
        self, a: int, b: int, t0_s: float, t1_s: float
    ) -> Sequence[tuple[float, float, bool, str]]:
        """Booked legs on the corridor of stations ``a < b`` entering in ``[t0_s, t1_s]``.

        Each is ``(entry_s, exit_s, flown from the lower station index, owner)``. With two or
        more flight levels ``(a, b)`` is one direction's key (:func:`corridor_key`).
        """
        ...

    def point_passes(self, point: int, t0_s: float, t1_s: float) -> Sequence[tuple[float, str]]:
        """Booked passes ``(time_s, owner)`` of a point in ``[t0_s, t1_s]``.

        Points ``0 .. n_stations - 1`` are the stations, ``n_stations + p`` crossing ``p``.
        """
        ...

    def longest_pass_s(self, a: int, b: int) -> float:
        """Longest booked leg on the corridor of stations ``a < b`` [s] (0 if none)."""
        ...

    def book(
        self, owner: str, legs: Sequence[tuple[int, float, float]], check: bool = True
    ) -> list[BookedLeg]:
        """Book a plan's legs ``(segment, depart_s, arrive_s)``; raises if one conflicts
        (unless ``check`` is False: then it is booked all the same, for counting)."""
        ...

    def release(self, owner: str) -> int:
        """Remove every leg of ``owner``; returns how many."""
        ...

    def legs(self) -> Iterator[BookedLeg]:
        """Every booked leg."""
        ...

    def copy(self) -> AirspaceCalendar:
        """An independent copy."""
        ...


def _check_headway(headway_s: float) -> None:
    if isinstance(headway_s, bool) or not math.isfinite(headway_s) or headway_s <= 0:
        raise ValidationError(f"headway_s: got {headway_s!r}, expected a finite number > 0 [s]")


FloatArray = NDArray[np.float64]

Departures = tuple[list[float], list[float]]
"""Merged open forbidden departure intervals ``(lo[i], hi[i])`` of one leg over all time,
sorted and disjoint (so both lists increase) [s]."""


@dataclass(slots=True)
class MemoryAirspaceCalendar:
    """An :class:`AirspaceCalendar` in memory (sorted lists per corridor and point).

    Build it with :meth:`for_network`. :meth:`forbidden_index` keeps, per segment and flight
    time asked for, the merged forbidden departures of all time, so that
    :func:`safe_departures` answers each window with a binary search; any booking or release
    drops what was kept.
    """

    network: Network
    crossings: Crossings
    headway_s: float = DEFAULT_HEADWAY_S
    _corridor: dict[tuple[int, int], list[tuple[float, float, bool, str]]] = field(
        default_factory=lambda: defaultdict(list)
    )
    _longest: dict[tuple[int, int], float] = field(default_factory=dict)
    _points: dict[int, list[tuple[float, str]]] = field(default_factory=lambda: defaultdict(list))
    _legs: dict[str, list[BookedLeg]] = field(default_factory=dict)
    _index: dict[tuple[int, float], Departures] = field(default_factory=dict, repr=False)
    _passes: dict[int, tuple[FloatArray, FloatArray]] = field(default_factory=dict, repr=False)
    _times: dict[int, FloatArray] = field(default_factory=dict, repr=False)

    @classmethod
    def for_network(
        cls, network: Network, headway_s: float = DEFAULT_HEADWAY_S
    ) -> MemoryAirspaceCalendar:
        """An empty calendar for ``network`` (its crossings found once)."""
        _check_headway(headway_s)
        return cls(network, find_crossings(network), float(headway_s))

    def is_empty(self) -> bool:
        return not self._legs

    def corridor_passes(
        self, a: int, b: int, t0_s: float, t1_s: float
    ) -> Sequence[tuple[float, float, bool, str]]:
        rows = self._corridor.get((a, b))
        if not rows:
            return ()
        lo = bisect_left(rows, (t0_s, -math.inf, False, ""))
        hi = bisect_left(rows, (math.nextafter(t1_s, math.inf), -math.inf, False, ""))
        return rows[lo:hi]

    def point_passes(self, point: int, t0_s: float, t1_s: float) -> Sequence[tuple[float, str]]:
        rows = self._points.get(point)
        if not rows:
            return ()
        lo = bisect_left(rows, (t0_s, ""))
        hi = bisect_left(rows, (math.nextafter(t1_s, math.inf), ""))
        return rows[lo:hi]

    def longest_pass_s(self, a: int, b: int) -> float:
        return self._longest.get((a, b), 0.0)

    def book(
        self, owner: str, legs: Sequence[tuple[int, float, float]], check: bool = True
    ) -> list[BookedLeg]:
        """Book a plan's legs; raises :class:`ValidationError` naming the first conflict.

        Parameters
        ----------
        owner
            Who books them (unique per plan; a repeated owner adds to its legs).
        legs
            ``(segment, depart_s, arrive_s)`` per leg, segment a directed index.
        check
            False books conflicting legs too (to count the conflicts of plans made without
            deconfliction).
        """
        n_seg = self.network.n_segments
        checked = []
        for i, (k, d0, d1) in enumerate(legs):
            if isinstance(k, bool) or not 0 <= int(k) < n_seg:
                raise ValidationError(
                    f"legs[{i}] segment: got {k!r}, expected an index in [0, {n_seg})"
                )
            if not (math.isfinite(d0) and math.isfinite(d1)) or d1 < d0:
                raise ValidationError(
                    f"legs[{i}] times: got depart {d0!r}, arrive {d1!r}, expected finite "
                    "times with arrive >= depart [s]"
                )
            met = leg_conflicts(self, int(k), float(d0), float(d1), ignore=owner) if check else []
            if met:
                c = met[0]
                raise ValidationError(
                    f"legs[{i}]: {owner!r} would meet {c.owner!r} ({c.kind}, {c.resource})"
                )
            checked.append(BookedLeg(owner, int(k), float(d0), float(d1)))
        for leg in checked:
            self._insert(leg)
        self._legs.setdefault(owner, []).extend(checked)
        return checked

    def forbidden_index(self, k: int, duration_s: float) -> Departures:
        """The merged open intervals of departures on ``k`` (flight time ``duration_s``)
        that meet a booked flight, over all time (kept until the next booking or release).

        The same intervals as :func:`forbidden_departures` over an unbounded window: every
        corridor pass and every pass of the segment's stations and crossings forbids
        ``(lo, hi)`` by the same formulas, evaluated on arrays.

        Parameters
        ----------
        k
            Directed segment of the new leg.
        duration_s
            Its flight time [s].
        """
        key = (k, duration_s)
        hit = self._index.get(key)
        if hit is None:
            hit = self._build_index(k, duration_s)
            self._index[key] = hit
        return hit

    def _point_times(self, point: int) -> FloatArray:
        """Booked passing times of one point, sorted [s] (kept like the index)."""
        hit = self._times.get(point)
        if hit is None:
            rows = self._points.get(point, ())
            hit = np.fromiter((t for t, _ in rows), np.float64, len(rows))
            self._times[point] = hit
        return hit

    def _segment_passes(self, k: int) -> tuple[FloatArray, FloatArray]:
        """Booked passes of every point of segment ``k``: times [s] and the fraction of
        ``k`` at which the new leg passes that point (0 and 1 at its stations)."""
        hit = self._passes.get(k)
        if hit is None:
            seg = self.network.segments
            n = self.network.n_stations
            points = ((int(seg.src[k]), 0.0), (int(seg.dst[k]), 1.0), *self.crossings.on(k, n))
            times = [self._point_times(point) for point, _ in points]
            counts = [len(t) for t in times]
            hit = (
                np.concatenate(times),
                np.repeat(np.array([f for _, f in points], dtype=np.float64), counts),
            )
            self._passes[k] = hit
        return hit

    def _build_index(self, k: int, d: float) -> Departures:
        h = self.headway_s
        seg = self.network.segments
        u, v = int(seg.src[k]), int(seg.dst[k])
        rows = self._corridor.get(corridor_key(self.network, u, v), [])
        b0 = np.fromiter((r[0] for r in rows), np.float64, len(rows))
        b1 = np.fromiter((r[1] for r in rows), np.float64, len(rows))
        same = np.fromiter((r[2] == (u < v) for r in rows), np.bool_, len(rows))
        # same direction: (b0 - h - max(0, delta), b0 + h + max(0, -delta)), as in _spans
        delta = d - (b1[same] - b0[same])
        s_lo = b0[same] - h - np.maximum(0.0, delta)
        s_hi = b0[same] + h + np.maximum(0.0, -delta)
        # head-on: (b0 - d - h, b1 + h)
        o_lo = b0[~same] - d - h
        o_hi = b1[~same] + h
        # stations and crossings: (e - h - f d, e + h - f d)
        times, fractions = self._segment_passes(k)
        shift = fractions * d
        p_lo = times - h - shift
        p_hi = times + h - shift
        lo = np.concatenate([s_lo, o_lo, p_lo])
        hi = np.concatenate([s_hi, o_hi, p_hi])
        if not lo.size:
            return [], []
        order = np.lexsort((hi, lo))
        lo, hi = lo[order], hi[order]
        reach = np.maximum.accumulate(hi)
        # a new interval starts where it does not overlap the union so far (open intervals:
        # touching ones stay apart, their common end is a safe departure)
        start = np.empty(lo.size, dtype=np.bool_)
        start[0] = True
        start[1:] = lo[1:] >= reach[:-1]
        first = np.flatnonzero(start)
        last = np.append(first[1:] - 1, lo.size - 1)
        return lo[first].tolist(), reach[last].tolist()

    def _forget(self) -> None:
        """Drop the index and the arrays it is built from (the bookings changed)."""
        if self._index or self._passes or self._times:
            self._index.clear()
            self._passes.clear()
            self._times.clear()

    def _insert(self, leg: BookedLeg) -> None:
        self._forget()
        seg = self.network.segments
        u, v = int(seg.src[leg.segment]), int(seg.dst[leg.segment])
        key = corridor_key(self.network, u, v)
        insort(self._corridor[key], (leg.depart_s, leg.arrive_s, u < v, leg.owner))
        self._longest[key] = max(self._longest.get(key, 0.0), leg.arrive_s - leg.depart_s)
        for point, t in _points_of(self, leg.segment, leg.depart_s, leg.arrive_s):
            insort(self._points[point], (t, leg.owner))

    def release(self, owner: str) -> int:
        legs = self._legs.pop(owner, [])
        if not legs:
            return 0
        self._forget()
        for key in list(self._corridor):
            self._corridor[key] = [r for r in self._corridor[key] if r[3] != owner]
        for point in list(self._points):
            self._points[point] = [r for r in self._points[point] if r[1] != owner]
        self._longest = {
            key: max((r[1] - r[0] for r in rows), default=0.0)
            for key, rows in self._corridor.items()
        }
        return len(legs)

    def legs(self) -> Iterator[BookedLeg]:
        for legs in self._legs.values():
            yield from legs

    def copy(self) -> MemoryAirspaceCalendar:
        other = MemoryAirspaceCalendar(self.network, self.crossings, self.headway_s)
        for key, rows in self._corridor.items():
            other._corridor[key] = list(rows)
        for point, prow in self._points.items():
            other._points[point] = list(prow)
        other._longest = dict(self._longest)
        other._legs = {owner: list(legs) for owner, legs in self._legs.items()}
        return other


def _points_of(
    air: AirspaceCalendar, k: int, depart_s: float, arrive_s: float
) -> list[tuple[int, float]]:
    """The points a leg on segment ``k`` passes, with its passing times."""
    seg = air.network.segments
    n = air.network.n_stations
    d = arrive_s - depart_s
    out = [(int(seg.src[k]), depart_s), (int(seg.dst[k]), arrive_s)]
    out += [(p, depart_s + f * d) for p, f in air.crossings.on(k, n)]
    return out


def _name(air: AirspaceCalendar, point: int) -> str:
    net = air.network
    if point < net.n_stations:
        return f"station {net.ids[point]}"
    a, b = air.crossings.pair[point - net.n_stations]
    seg = net.segments
    level = air.crossings.level
    return (
        f"crossing {net.ids[seg.src[a]]}-{net.ids[seg.dst[a]]} x "
        f"{net.ids[seg.src[b]]}-{net.ids[seg.dst[b]]}"
        + ("" if level is None else f" at level {int(level[point - net.n_stations])}")
    )


Span = tuple[float, float, str, ConflictKind, int]
"""A forbidden departure interval ``(lo, hi)``, its owner, kind and resource (a point id, or
-1 for the corridor)."""


def _spans(
    air: AirspaceCalendar, k: int, duration_s: float, lo_s: float, hi_s: float
) -> list[Span]:
    """Raw forbidden intervals of a leg on ``k`` meeting ``[lo_s, hi_s]`` (see booked_items)."""
    net, h, d = air.network, air.headway_s, duration_s
    seg = net.segments
    u, v = int(seg.src[k]), int(seg.dst[k])
    a, b = corridor_key(net, u, v)
    forward = u < v
    out: list[Span] = []
    longest = air.longest_pass_s(a, b)
    for b0, b1, fwd, owner in air.corridor_passes(a, b, lo_s - longest - h, hi_s + d + h):
        if fwd == forward:
            delta = d - (b1 - b0)
            lo, hi = b0 - h - max(0.0, delta), b0 + h + max(0.0, -delta)
            if hi > lo_s and lo < hi_s:
                out.append((lo, hi, owner, "same-direction", -1))
        elif b1 + h > lo_s and b0 - d - h < hi_s:
            out.append((b0 - d - h, b1 + h, owner, "head-on", -1))
    n = net.n_stations
    for point, f in ((u, 0.0), (v, 1.0), *air.crossings.on(k, n)):
        kind: ConflictKind = "station" if point < n else "crossing"
        shift = f * d
        for e, owner in air.point_passes(point, lo_s - h + shift, hi_s + h + shift):
            lo, hi = e - h - shift, e + h - shift
            if hi > lo_s and lo < hi_s:
                out.append((lo, hi, owner, kind, point))
    return out


def booked_items(
    air: AirspaceCalendar, k: int, duration_s: float, lo_s: float, hi_s: float
) -> list[AirConflict]:
    """Every booked item forbidding departures of a leg on ``k`` somewhere in ``[lo_s, hi_s]``.

    Parameters
    ----------
    air
        The calendar.
    k
        Directed segment of the new leg.
    duration_s
        Its flight time [s].
    lo_s, hi_s
        Departure times of interest [s].
    """
    net = air.network
    u, v = int(net.segments.src[k]), int(net.segments.dst[k])
    corridor = f"corridor {net.ids[min(u, v)]}-{net.ids[max(u, v)]}"
    return [
        AirConflict(owner, corridor if point < 0 else _name(air, point), kind, lo, hi)
        for lo, hi, owner, kind, point in _spans(air, k, duration_s, lo_s, hi_s)
    ]


def forbidden_departures(
    air: AirspaceCalendar, k: int, duration_s: float, lo_s: float, hi_s: float
) -> list[tuple[float, float]]:
    """The merged open intervals of departures on ``k`` that meet a booked flight, sorted."""
    spans = sorted((sp[0], sp[1]) for sp in _spans(air, k, duration_s, lo_s, hi_s))
    merged: list[tuple[float, float]] = []
    for lo, hi in spans:
        if merged and lo < merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
        else:
            merged.append((lo, hi))
    return merged


def safe_departures(
    air: AirspaceCalendar, k: int, duration_s: float, lo_s: float, hi_s: float
) -> list[tuple[float, float]]:
    """The closed intervals of departures in ``[lo_s, hi_s]`` on ``k`` that meet nothing."""
    return list(iter_safe_departures(air, k, duration_s, lo_s, hi_s))


def iter_safe_departures(
    air: AirspaceCalendar, k: int, duration_s: float, lo_s: float, hi_s: float
) -> Iterator[tuple[float, float]]:
    """:func:`safe_departures` in time order, made as they are asked for.

    A :class:`MemoryAirspaceCalendar` answers from its index of all time
    (:meth:`MemoryAirspaceCalendar.forbidden_index`), any other calendar from
    :func:`forbidden_departures` of the window; both give the same intervals.
    """
    if isinstance(air, MemoryAirspaceCalendar):
        los, his = air.forbidden_index(k, duration_s)
        return safe_within(los, his, bisect_right(his, lo_s), lo_s, hi_s)
    forbidden = forbidden_departures(air, k, duration_s, lo_s, hi_s)
    return safe_within([f[0] for f in forbidden], [f[1] for f in forbidden], 0, lo_s, hi_s)


def leg_conflicts(
    air: AirspaceCalendar, k: int, depart_s: float, arrive_s: float, ignore: str | None = None
) -> list[AirConflict]:
    """Booked items a leg on ``k`` flown over ``[depart_s, arrive_s]`` meets.

    A departure within :data:`TIME_TOLERANCE_S` of a forbidden interval's end meets nothing
    (a gap of the headway, up to rounding, is allowed). Items of ``ignore`` are skipped.
    """
    tol = TIME_TOLERANCE_S
    return [
        c
        for c in booked_items(air, k, arrive_s - depart_s, depart_s, depart_s)
        if c.lo_s + tol < depart_s < c.hi_s - tol and c.owner != ignore
    ]
