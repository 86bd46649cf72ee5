"""Brute force for planning around booked flights, written from docs/model.md alone.

The model (docs/model.md, "Airspace: booked flights never meet", "Stops, pads and waiting",
"Battery", "Plans"): a plan is a walk from the source to the destination (ending at its first
arrival there), a set of stop positions (stations with pads) and the departure times. The drone
waits only on the ground: before its first take-off (a ground delay) or landed at a stop, where
it waits off-pad for a pad, charges over ``[t', t' + c)`` and may hold on the pad until it
departs at ``D``; the pad is reserved over ``[t', D)`` and must be free over all of it.

What is taken from the library: the time and cruise energy of one segment departing at ``t``
(``Context.segment(payload_kg, t_s, k)``, with the wind in force at ``t``), the drone's
``takeoff_j`` / ``landing_j`` / capacity / reserve / charging curve, the network's arrays and
the pad calendar's raw busy intervals (``busy(station, pad)``). Everything else (the
conflict rules, the crossings, pad gaps, the battery, charging and the enumeration) is here.

Why the enumeration is exact
----------------------------
A plan splits into *chains*: runs of legs flown without landing, each departing from a ground
point (the source or a stop) at a time ``D``. Within a chain leg ``j`` departs at
``D + off_j`` and lasts ``d_j``; under a wind series ``off_j`` and ``d_j`` are constant on
*pieces* of ``D`` (half-open intervals cut where some leg's departure crosses a wind change,
found leg by leg: the cut of leg ``j`` is ``T - off_j`` inside a piece of legs ``< j``).
Each booked item forbids an open interval of departures of leg ``j``, hence of ``D`` (shifted
by ``off_j``); the safe set of ``D`` in a piece is closed on the left. The departures a ground
point allows are closed intervals: ``[release, inf)`` at the source; at a stop landing at ``t``
with SoC ``s``, for every free gap ``[a, b)`` of a pad (``b > t``), ``D`` in
``[max(t, a) + c, b]`` (a pad free over ``[t', D)`` with ``t' >= t`` and ``t' + c <= D``;
the evaluator's earliest ``t'`` then gives this same ``D``).

*Full charging.* Every stop leaves with ``S = full_soc``, and in one piece a chain arrives at
``D + const`` with a constant SoC, so an earlier ``D`` dominates (earlier arrival, same SoC;
landing earlier at a stop only enlarges the set of departures there). The earliest safe ``D``
in a piece is the left end of the allowed interval, the piece's start, or the right end of a
forbidden interval: those are the candidates, and the least feasible one per piece is kept.

*Partial charging* (linear charging, constant wind only). At a stop, a gap ``[g0, g1)`` and a
departure ``D`` the drone charges during any hold too, so it leaves with
``S(D) = min(1, (D - phi) / F)``, ``phi = g0 - F s`` (more charge never hurts: the pad is taken
over ``[g0, D)`` whatever the charge). The future after the next stop depends only on the
gap used there, its start ``g0' = max(D + d, gs)`` and ``phi' = g0' - F (S(D) - E / C)``,
both better smaller. For ``D + d <= gs`` ``g0'`` is constant and ``phi'`` non-increasing in
``D``: the largest safe ``D <= min(gs - d, g1)`` (that bound itself or the left end of a
forbidden interval) is best; for ``D + d >= gs`` both are non-decreasing: the earliest safe
``D >= gs - d`` is best. With the battery threshold ``D >= phi + F (reserve + E / C)`` and the
destination's earliest safe ``D`` this is a finite candidate set containing an optimum.

Candidates are checked against the conflict rules themselves (:func:`pair_conflicts`, with a
1e-7 s tolerance for the rounding of interval ends), not only against the forbidden intervals
(:func:`forbidden_intervals`, the docs' formulas) that produced them.

Longer walks: a plan of more than ``max_legs`` legs flies at least the least flight time of
``max_legs + 1`` legs from the source and then on to the destination (least over the wind
states); with linear charging it also charges at least what its energy beyond the usable
battery needs (:meth:`AirspaceBruteForce.longer_bound`). When the brute force's answer is
within that bound it is the optimum over all walks (:attr:`AirResult.certified`).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import shapely

from skyroute.model.charging import LinearCharging
from skyroute.model.evaluate import Context
from skyroute.model.network import Network
from skyroute.model.wind import ConstantWind, WindSeries

SOC_SLACK = 1e-9
"""Slack of the reserve check (docs/model.md)."""
FEASIBLE_TOL_S = 1e-7
"""Tolerance of the conflict test at a candidate departure (candidates sit on interval ends)."""


# ---------------------------------------------------------------------- the rules
@dataclass(frozen=True)
class BookedFlight:
    """One booked leg: segment ``segment`` (directed) flown over ``[depart_s, arrive_s]``."""

    owner: str
    segment: int
    depart_s: float
    arrive_s: float


def sector(a: tuple[float, float], b: tuple[float, float], levels: int) -> int:
    """Level of the track from ``a`` to ``b`` (projected east, north [m]) among ``levels``
    heading sectors: the compass track clockwise from north, sectors half-open."""
    width = 360.0 / levels
    q = (math.degrees(math.atan2(b[0] - a[0], b[1] - a[1])) % 360.0) / width
    if abs(q - round(q)) * width <= 1e-9:
        q = float(round(q))
    return math.floor(q) % levels


class AirGeometry:
    """Corridors, station points and crossings of a network (docs/model.md, resources).

    A crossing is a pair of corridors with no common station whose straight lines (stations'
    projected ``x, y``) meet in one point interior to both, and whose altitude bands (lowest
    to highest rooftop, widened to the cruise altitude when the network sets one) meet.
    Points ``0 .. n-1`` are the stations, ``n ..`` the crossings.

    With ``levels`` N (docs/model.md, "Flight levels"): a directed segment flies the level of
    its compass track's sector, ``floor(track / (360 / N))`` (a track within 1e-9 deg of a
    boundary on it); with N >= 2 each direction is its own corridor; a crossing is a point
    per level that a direction of each line flies, passed only by the directions on it (no
    altitude bands: both are at the level's altitude there).
    """

    def __init__(self, net: Network, levels: int | None = None) -> None:
        seg = net.segments
        self.n = net.n_stations
        self.src = [int(u) for u in seg.src]
        self.dst = [int(v) for v in seg.dst]
        xy = list(zip(net.x.tolist(), net.y.tolist(), strict=True))
        self.level = [0 if levels is None else sector(xy[u], xy[v], levels)
                      for u, v in zip(self.src, self.dst, strict=True)]
        directed = levels is not None and levels >= 2
        self.corridor = [(u, v) if directed else (min(u, v), max(u, v))
                         for u, v in zip(self.src, self.dst, strict=True)]
        lines = sorted({(min(u, v), max(u, v)) for u, v in zip(self.src, self.dst, strict=True)})
        on_line: dict[tuple[int, int], list[int]] = {c: [] for c in lines}
        for k, (u, v) in enumerate(zip(self.src, self.dst, strict=True)):
            on_line[(min(u, v), max(u, v))].append(k)
        alt = net.altitude_m.tolist()
        cruise = net.cruise_altitude_m

        def band(c: tuple[int, int]) -> tuple[float, float]:
            hs = [alt[c[0]], alt[c[1]], *([cruise] if cruise is not None else [])]
            return min(hs), max(hs)

        self.crossing_points: list[tuple[float, float]] = []
        at: dict[int, list[tuple[int, Any]]] = {k: [] for k in range(len(self.src))}
        for i, c1 in enumerate(lines):
            for c2 in lines[i + 1:]:
                if set(c1) & set(c2):
                    continue
                (lo1, hi1), (lo2, hi2) = band(c1), band(c2)
                if levels is None and (lo1 > hi2 or lo2 > hi1):
                    continue
                l1 = shapely.LineString([xy[c1[0]], xy[c1[1]]])
                l2 = shapely.LineString([xy[c2[0]], xy[c2[1]]])
                p = l1.intersection(l2)
                if p.geom_type != "Point":
                    continue
                ends = shapely.MultiPoint([xy[c1[0]], xy[c1[1]], xy[c2[0]], xy[c2[1]]])
                if p.distance(ends) < 1e-6:
                    continue
                ks1, ks2 = on_line[c1], on_line[c2]
                for lv in sorted({self.level[k] for k in ks1} & {self.level[k] for k in ks2}):
                    pid = self.n + len(self.crossing_points)
                    self.crossing_points.append((p.x, p.y))
                    for k in ks1 + ks2:
                        if self.level[k] == lv:
                            at[k].append((pid, p))
        self._passages: dict[tuple[int, float, float], list[tuple[int, float]]] = {}
        self.crossings: list[list[tuple[int, float]]] = []
        for k in range(len(self.src)):
            line = shapely.LineString([xy[self.src[k]], xy[self.dst[k]]])
            self.crossings.append([(pid, float(line.project(p, normalized=True)))
                                   for pid, p in at[k]])

    def fractions(self, k: int) -> list[tuple[int, float]]:
        """``(point, fraction along segment k)``: its two stations and its crossings."""
        return [(self.src[k], 0.0), (self.dst[k], 1.0), *self.crossings[k]]

    def passages(self, k: int, t0: float, t1: float) -> list[tuple[int, float]]:
        """``(point, time)`` at which a leg of segment ``k`` over ``[t0, t1]`` passes."""
        key = (k, t0, t1)
        hit = self._passages.get(key)
        if hit is None:
            hit = self._passages[key] = [(pid, t0 + f * (t1 - t0)) for pid, f in self.fractions(k)]
        return hit

    def name(self, pid: int) -> str:
        return f"station {pid}" if pid < self.n else f"crossing {pid - self.n}"


def pair_conflicts(geom: AirGeometry, ka: int, a0: float, a1: float, kb: int, b0: float,
                   b1: float, h: float, tol: float = 1e-6) -> list[str]:
    """Conflicts of two legs of different plans (gaps of at least ``h - tol`` are allowed)."""
    found = []
    if geom.corridor[ka] == geom.corridor[kb]:
        if geom.src[ka] == geom.src[kb]:
            d0, d1 = a0 - b0, a1 - b1
            if d0 * d1 <= 0.0 or min(abs(d0), abs(d1)) < h - tol:
                found.append(f"same direction on corridor {geom.corridor[ka]}")
        elif a0 < b1 + h - tol and b0 < a1 + h - tol:
            found.append(f"head-on on corridor {geom.corridor[ka]}")
    pb = geom.passages(kb, b0, b1)
    for pid, ta in geom.passages(ka, a0, a1):
        for qid, tb in pb:
            if pid == qid and abs(ta - tb) < h - tol:
                found.append(f"{geom.name(pid)} at {ta:.3f} s and {tb:.3f} s")
    return found


def leg_meets(geom: AirGeometry, k: int, t0: float, t1: float,
              booked: Sequence[BookedFlight], h: float, tol: float) -> bool:
    """True when a leg of segment ``k`` over ``[t0, t1]`` meets a booked flight."""
    return any(pair_conflicts(geom, k, t0, t1, b.segment, b.depart_s, b.arrive_s, h, tol)
               for b in booked)


def forbidden_intervals(geom: AirGeometry, k: int, d: float, booked: Sequence[BookedFlight],
                        h: float) -> list[tuple[float, float]]:
    """Open intervals of departures of a leg of segment ``k`` lasting ``d`` that meet a
    booked flight (derived from :func:`pair_conflicts`: the passing-time difference is linear
    along the corridor; a point passed at fraction ``f`` is passed at ``tau + f d``)."""
    out = []
    mine = geom.fractions(k)
    for b in booked:
        b0, b1 = b.depart_s, b.arrive_s
        if geom.corridor[b.segment] == geom.corridor[k]:
            if geom.src[b.segment] == geom.src[k]:
                db = b1 - b0
                out.append((b0 - h - max(0.0, d - db), b0 + h + max(0.0, db - d)))
            else:
                out.append((b0 - d - h, b1 + h))
        theirs = dict(geom.passages(b.segment, b0, b1))
        for pid, f in mine:
            if pid in theirs:
                e = theirs[pid]
                out.append((e - h - f * d, e + h - f * d))
    return out


def plan_conflicts(net: Network, flights: Sequence[Any], booked: Sequence[BookedFlight],
                   h: float = 5.0, tol: float = 1e-6, levels: int | None = None) -> list[str]:
    """Every conflict of a plan's flights (``origin``, ``target``, ``depart_s``,
    ``arrive_s``) with the booked flights, as readable lines (``levels``: see AirGeometry)."""
    geom = AirGeometry(net, levels)
    out = []
    for f in flights:
        k = net.segment_index(net.index(f.origin), net.index(f.target))
        for b in booked:
            for what in pair_conflicts(geom, k, f.depart_s, f.arrive_s, b.segment, b.depart_s,
                                       b.arrive_s, h, tol):
                out.append(f"{f.origin}->{f.target} [{f.depart_s:.3f}, {f.arrive_s:.3f}] meets "
                           f"{b.owner} segment {b.segment} [{b.depart_s:.3f}, "
                           f"{b.arrive_s:.3f}]: {what}")
    return out


# ---------------------------------------------------------------------- the search
class BudgetExceeded(RuntimeError):
    """The enumeration was stopped by its node budget (a count, not a clock)."""


Step = tuple[list[int], float, "float | None", "Piece"]
"""One chain of a plan: its segments, departure, the SoC charged to before it, its piece."""

@dataclass(frozen=True)
class Option:
    """Departures a ground point allows: ``D`` in ``[lo, hi]``, leaving with SoC ``S(D)``.

    ``phi`` None: ``S = soc``; else ``S(D) = min(1, (D - phi) / F)`` (partial charging).
    """

    lo: float
    hi: float
    soc: float
    phi: float | None = None
    pad_start: float = math.nan


@dataclass
class Piece:
    """One chain flown from a ground point, on a piece ``[a, b]`` of departures."""

    a: float
    b: float
    off: list[float]
    dur: list[float]
    energy: list[float]
    feasible: bool

    @property
    def total_s(self) -> float:
        return self.off[-1] + self.dur[-1]


@dataclass
class AirResult:
    """The brute force's answer."""

    arrival_s: float
    route: tuple[int, ...] = ()
    stops: dict[int, float] = field(default_factory=dict)
    departures: dict[int, float] = field(default_factory=dict)
    flights: list[tuple[int, float, float]] = field(default_factory=list)
    longer_bound_s: float = math.inf
    nodes: int = 0

    @property
    def delivered(self) -> bool:
        return math.isfinite(self.arrival_s)

    def delivery_s(self, request: Any) -> float:
        """Delivery time [s] (inf when nothing delivers)."""
        return self.arrival_s - float(request.release_s)

    @property
    def certified(self) -> bool:
        """True when no walk longer than the enumerated ones can arrive earlier."""
        return self.delivered and self.arrival_s <= self.longer_bound_s + 1e-9


class AirspaceBruteForce:
    """Enumerate every plan of at most ``max_legs`` legs of one request.

    Parameters
    ----------
    ctx
        Network, drone, wind and pad calendar (its ``airspace`` is not used).
    request
        The request.
    booked
        Booked flights to keep clear of.
    headway_s
        Headway ``h`` [s].
    charging
        ``"full"`` or ``"partial"`` (partial: linear charging and constant wind only).
    """

    def __init__(self, ctx: Context, request: Any, booked: Sequence[BookedFlight],
                 headway_s: float = 5.0, charging: str = "full", max_legs: int = 5,
                 max_nodes: int | None = None, levels: int | None = None) -> None:
        self.max_nodes = max_nodes
        self.ctx, self.req, self.booked, self.h = ctx, request, list(booked), headway_s
        self.net = ctx.network
        self.geom = AirGeometry(self.net, levels)
        self.drone = ctx.drone
        self.cap = self.drone.capacity_j
        self.reserve = self.drone.reserve_fraction
        self.full = float(self.drone.charging.full_soc)
        self.partial = charging == "partial"
        if self.partial:
            if not isinstance(self.drone.charging, LinearCharging):
                raise ValueError("partial charging needs linear charging")
            if not isinstance(ctx.wind, ConstantWind):
                raise ValueError("partial charging is enumerated under a constant wind only")
            self.F = self.drone.charging.full_charge_s
        wind = ctx.wind
        self.switches = list(wind.times_s[1:]) if isinstance(wind, WindSeries) else []
        self.src = self.net.index(request.source)
        self.dst = self.net.index(request.destination)
        self.max_legs = max_legs
        self._prices: dict[tuple[int, int], tuple[float, float, bool]] = {}
        self._piece_cache: dict[tuple[int, ...], list[Piece]] = {}
        self._forbidden: dict[tuple[int, float], list[tuple[float, float]]] = {}
        self.out: list[list[int]] = [[] for _ in range(self.net.n_stations)]
        for k in range(self.net.n_segments):
            self.out[int(self.net.segments.src[k])].append(k)
        self.min_dur, self.min_en = self._least_prices()
        self.to_dst = self._to_dst(self.min_dur)
        self.best = AirResult(math.inf)
        self.nodes = 0

    # ------------------------------------------------------------------ pricing
    def _price(self, t: float, k: int) -> tuple[float, float, bool]:
        key = (self.ctx.wind.state_at(t), k)
        hit = self._prices.get(key)
        if hit is None:
            d, e, ok, _ = self.ctx.segment(self.req.payload_kg, t, k)
            hit = self._prices[key] = (d, e, ok)
        return hit

    def _least_prices(self) -> tuple[list[float], list[float]]:
        """Least time and cruise energy of every segment over the wind states (inf when no
        state lets it be flown)."""
        times = [-1e18, *self.switches]
        dur, en = [], []
        for k in range(self.net.n_segments):
            ok = [(d, e) for d, e, feas in (self._price(t, k) for t in times) if feas]
            dur.append(min((d for d, _ in ok), default=math.inf))
            en.append(min((e for _, e in ok), default=math.inf))
        return dur, en

    def _to_dst(self, weight: Sequence[float]) -> list[float]:
        """Least total ``weight`` of a walk from every station to the destination."""
        dist = [math.inf] * self.net.n_stations
        dist[self.dst] = 0.0
        heap = [(0.0, self.dst)]
        seg = self.net.segments
        while heap:
            d0, v = heapq.heappop(heap)
            if d0 > dist[v]:
                continue
            for k in range(self.net.n_segments):
                if int(seg.dst[k]) == v and d0 + weight[k] < dist[int(seg.src[k])]:
                    dist[int(seg.src[k])] = d0 + weight[k]
                    heapq.heappush(heap, (d0 + weight[k], int(seg.src[k])))
        return dist

    def _longer_walks(self, weight: Sequence[float]) -> float:
        """Least ``weight`` of a walk of more than ``max_legs`` legs: its first
        ``max_legs + 1`` legs (never through the destination, where a walk ends), then at
        least the least weight to the destination."""
        best = {self.src: 0.0}
        for _ in range(self.max_legs + 1):
            nxt: dict[int, float] = {}
            for u, t in best.items():
                if u == self.dst:
                    continue
                for k in self.out[u]:
                    v = int(self.net.segments.dst[k])
                    nxt[v] = min(nxt.get(v, math.inf), t + weight[k])
            best = nxt
        tail = self._to_dst(weight)
        return min((t + tail[v] for v, t in best.items()), default=math.inf)

    def longer_bound(self) -> float:
        """No walk of more than ``max_legs`` legs arrives before this [s].

        Its flight time is at least the least over such walks; with linear charging (full
        time ``F``) it also charges at least ``E / C - (1 - reserve)`` of the battery (it
        lands with SoC >= reserve after drawing ``E``, one take-off and one landing at least),
        which takes ``F`` times as long, so the flight time plus ``F E / C`` minus
        ``F (1 - reserve)`` bounds it too.
        """
        bound = self._longer_walks(self.min_dur)
        charging = self.drone.charging
        if isinstance(charging, LinearCharging):
            rate = charging.full_charge_s / self.cap
            weight = [d + rate * e for d, e in zip(self.min_dur, self.min_en, strict=True)]
            ends = rate * (self.drone.takeoff_j + self.drone.landing_j)
            bound = max(bound, self._longer_walks(weight) + ends
                        - charging.full_charge_s * (1.0 - self.reserve))
        return self.req.release_s + bound

    # ------------------------------------------------------------------ chains
    def _pieces(self, ks: tuple[int, ...]) -> list[Piece]:
        """The chain's pieces ``[a, b]`` of departures over the whole time line (``b``
        inclusive: the next piece's start minus one ulp); one piece under a constant wind.

        Built leg by leg (cached per chain): the pieces of ``ks[:-1]`` are cut where the
        last leg's departure ``D + off`` crosses a wind change ``T``, at ``D = T - off``.
        """
        hit = self._piece_cache.get(ks)
        if hit is not None:
            return hit
        if len(ks) == 1:
            base = [Piece(-math.inf, math.inf, [], [], [], True)]
        else:
            base = self._pieces(ks[:-1])
        out = []
        for p in base:
            off = p.total_s if p.off else 0.0
            cuts = [p.a, *sorted(T - off for T in self.switches if p.a < T - off <= p.b)]
            ends = [math.nextafter(c, -math.inf) for c in cuts[1:]] + [p.b]
            for a, b in zip(cuts, ends, strict=True):
                if math.isinf(a) and math.isinf(b):
                    sample = 0.0
                elif math.isinf(a):
                    sample = b - 1.0
                elif math.isinf(b):
                    sample = a + 1.0
                else:
                    sample = (a + b) / 2.0
                d, e, ok = self._price(sample + off, ks[-1])
                out.append(Piece(a, b, [*p.off, off], [*p.dur, d], [*p.energy, e],
                                 p.feasible and ok))
        self._piece_cache[ks] = out
        return out

    def _safe(self, ks: Sequence[int], p: Piece, D: float) -> bool:
        return not any(
            leg_meets(self.geom, k, D + p.off[j], D + p.off[j] + p.dur[j], self.booked,
                      self.h, FEASIBLE_TOL_S)
            for j, k in enumerate(ks)
        )

    def _ends(self, ks: Sequence[int], p: Piece) -> tuple[list[float], list[float]]:
        """Left and right ends (in ``D``) of the chain's forbidden departure intervals."""
        lefts, rights = [], []
        for j, k in enumerate(ks):
            key = (k, p.dur[j])
            if key not in self._forbidden:
                self._forbidden[key] = forbidden_intervals(self.geom, k, p.dur[j], self.booked,
                                                           self.h)
            for lo, hi in self._forbidden[key]:
                lefts.append(lo - p.off[j])
                rights.append(hi - p.off[j])
        return lefts, rights

    def _energy(self, p: Piece) -> float:
        """Energy of a chain: its legs, one take-off and one landing [J]."""
        return sum(p.energy) + self.drone.takeoff_j + self.drone.landing_j

    def _soc_at(self, opt: Option, D: float) -> float:
        if opt.phi is None:
            return opt.soc
        return min(1.0, (D - opt.phi) / self.F)

    def _earliest(self, ks: Sequence[int], p: Piece, lo: float, hi: float,
                  rights: list[float]) -> float | None:
        for D in sorted({lo, *(r for r in rights if lo < r <= hi)}):
            if self._safe(ks, p, D):
                return D
        return None

    def _latest(self, ks: Sequence[int], p: Piece, lo: float, hi: float,
                lefts: list[float]) -> float | None:
        for D in sorted({hi, *(x for x in lefts if lo <= x < hi)}, reverse=True):
            if self._safe(ks, p, D):
                return D
        return None

    def _candidates(self, ks: Sequence[int], opt: Option, end: int) -> list[tuple[float, Piece]]:
        """Departures of the chain from ``opt`` worth trying (module docstring)."""
        out = []
        for p in self._pieces(tuple(ks)):
            if not p.feasible or p.b < opt.lo or p.a > opt.hi:
                continue
            lo, hi = max(opt.lo, p.a), min(opt.hi, p.b)
            need = self.reserve + self._energy(p) / self.cap
            if opt.phi is None:
                if opt.soc < need - SOC_SLACK:
                    continue
            else:
                # Charge to the exact need: the slack absorbs rounding, it buys no time.
                if need > 1.0 + SOC_SLACK:
                    continue
                lo = max(lo, opt.phi + self.F * min(need, 1.0))
            if lo > hi:
                continue
            lefts, rights = self._ends(ks, p)
            found = {self._earliest(ks, p, lo, hi, rights)}
            if self.partial and end != self.dst:
                for gs in self._gap_starts(end):
                    x = gs - p.total_s
                    if x >= lo:
                        found.add(self._latest(ks, p, lo, min(x, hi), lefts))
                    if x <= hi:
                        found.add(self._earliest(ks, p, max(lo, x), hi, rights))
            out.extend((D, p) for D in found if D is not None)
        return out

    # ------------------------------------------------------------------ stops
    def _gaps(self, station: int, t: float) -> list[tuple[float, float]]:
        """Free gaps ``[max(t, a), b)`` of every pad with ``b > t``."""
        gaps = []
        for pad in range(self.ctx.pads.pad_count(station)):
            starts, ends = self.ctx.pads.busy(station, pad)
            edges = [-math.inf, *ends]
            for a, b in zip(edges, [*starts, math.inf], strict=True):
                g0 = max(t, a)
                if b > g0:
                    gaps.append((g0, b))
        return gaps

    def _gap_starts(self, station: int) -> list[float]:
        return sorted({g0 for g0, _ in self._gaps(station, -math.inf) if math.isfinite(g0)})

    def _stop_options(self, station: int, t: float, soc: float) -> list[Option]:
        opts = []
        for g0, g1 in self._gaps(station, t):
            if self.partial:
                opts.append(Option(g0, g1, soc, g0 - self.F * soc, g0))
            else:
                c = self.drone.charging.charge_time_s(soc, self.full) if soc < self.full else 0.0
                if g0 + c <= g1:
                    opts.append(Option(g0 + c, g1, self.full, None, g0))
        return opts

    # ------------------------------------------------------------------ search
    def run(self) -> AirResult:
        """The earliest arrival over every enumerated plan (inf when none delivers)."""
        start = Option(float(self.req.release_s), math.inf, 1.0)
        self._ground(self.src, [start], 0, [])
        self.best.longer_bound_s = self.longer_bound()
        self.best.nodes = self.nodes
        return self.best

    def _ground(self, station: int, opts: list[Option], used: int,
                history: list[Step]) -> None:
        if used >= self.max_legs:
            return
        lo = min((o.lo for o in opts), default=math.inf)
        stack: list[list[int]] = [[k] for k in self.out[station]]
        while stack:
            ks = stack.pop()
            self.nodes += 1
            if self.max_nodes is not None and self.nodes > self.max_nodes:
                raise BudgetExceeded(f"more than {self.max_nodes} chains enumerated")
            end = int(self.net.segments.dst[ks[-1]])
            flown = sum(self.min_dur[k] for k in ks)
            if lo + flown + self.to_dst[end] >= self.best.arrival_s:
                continue
            if end != self.dst and used + len(ks) < self.max_legs:
                stack.extend([*ks, k] for k in self.out[end])
            if end != self.dst and self.ctx.pads.pad_count(end) < 1:
                continue
            for opt in opts:
                for D, p in self._candidates(ks, opt, end):
                    arrive = D + p.total_s
                    if arrive + self.to_dst[end] >= self.best.arrival_s:
                        continue
                    soc = self._soc_at(opt, D) - self._energy(p) / self.cap
                    target = self._soc_at(opt, D) if history else None
                    step = [*history, (list(ks), D, target, p)]
                    if end == self.dst:
                        self._record(step, arrive)
                    else:
                        self._ground(end, self._stop_options(end, arrive, soc),
                                     used + len(ks), step)

    def _record(self, steps: list[Step], arrive: float) -> None:
        seg = self.net.segments
        route = [self.src]
        stops: dict[int, float] = {}
        departures: dict[int, float] = {}
        flights = []
        for i, (ks, D, target, p) in enumerate(steps):
            pos = len(route) - 1
            departures[pos] = D
            if i:
                stops[pos] = target if target is not None else self.full
            off, dur = p.off, p.dur
            for j, k in enumerate(ks):
                route.append(int(seg.dst[k]))
                flights.append((k, D + off[j], D + off[j] + dur[j]))
        self.best = AirResult(arrive, tuple(route), stops, departures, flights)


def brute_force(ctx: Context, request: Any, booked: Sequence[BookedFlight],
                headway_s: float = 5.0, charging: str = "full", max_legs: int = 5,
                max_nodes: int | None = None, levels: int | None = None) -> AirResult:
    """The earliest delivery of ``request`` clear of ``booked`` (see the module docstring;
    ``levels``: the flight levels flown, see :class:`AirGeometry`).

    Raises
    ------
    BudgetExceeded
        When more than ``max_nodes`` chains would be enumerated.
    """
    return AirspaceBruteForce(ctx, request, booked, headway_s, charging, max_legs,
                              max_nodes, levels).run()
