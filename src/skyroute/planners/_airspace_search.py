"""A safe-interval search: the fastest plan around booked flights, booked pads and a changing
wind, waiting only on the ground.

The search of ``optimal`` (:mod:`skyroute.planners.optimal`) extended as a safe-interval path
planner (Phillips and Likhachev, SIPP, ICRA 2011; docs/optimal.md, "Around booked flights").
A label says: at node ``v`` the drone can leave at any time ``tau`` in the window
``[t0, t1]`` with state of charge ``s0 + (tau - t0) * slope``.

* A drone in the air cannot wait: an airborne label's window is the set of arrival times its
  flight can still choose between, because the last take-off could be shifted inside one safe
  interval. Its next leg departs exactly at one of them.
* A landed label can depart at any time in its window: the source's window starts at the
  release and never closes (a ground delay); a stop's window is what one free interval of one
  pad allows after the charge (charging and holding on the pad until the air is free).
* Flying segment ``k`` from a window: the window is cut into wind states (one price each),
  then by the reserve, then by the safe departures of ``k``
  (:func:`skyroute.model.airspace.iter_safe_departures`), one label per piece. Each such move
  is queued under a key no larger than any of its labels' and cut only when that key comes
  up, one piece at a time (most moves never are).
* A landing is made at the earliest arrival of a piece when the state of charge does not
  grow with time; a landing while the state of charge grows (a partial charge still running)
  arrives at the start of each pad interval it can use (more charge, same pad start).

Label A dominates B at the same node (and route position) when A's window contains B's and its
charge is at least B's throughout, and A is airborne if B is. Labels are expanded in order of
``t0`` plus an admissible bound (the straight line at the fastest speed of any wind state
still to come, and the charging its least energy needs; in a constant wind also the network
potentials of :mod:`skyroute.planners._airspace_keys`); the first goal expanded is optimal.
A stop's later pad windows are made one at a time, when the one before is expanded or
dominated.
Windows end ``WIND_EDGE_S`` before a wind change, so the search is exact to that margin.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
from bisect import bisect_right
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from skyroute.errors import ValidationError
from skyroute.model.airspace import iter_safe_departures
from skyroute.model.evaluate import SOC_TOLERANCE, Context
from skyroute.model.request import Request
from skyroute.model.wind import WindSeries
from skyroute.planners._airspace_keys import SearchKey, search_key_of
from skyroute.planners._bounds import (
    EPS_S,
    EPS_T,
    GAP_MARGIN_S,
    Bounds,
    Charging,
    SearchBudgetExceeded,
    lower_bounds,
)

WIND_EDGE_S = 1e-6
"""A window in one wind state ends this much before the next state begins [s]."""


@dataclass(slots=True)
class _Label:
    node: int
    pos: int  # route position in a fixed-route search, -1 otherwise
    t0: float
    t1: float
    s0: float
    slope: float  # d(SoC)/dt over the window [1/s]
    landed: bool
    parent: _Label | None
    dep0: float  # the parent's departure for this label's t0 (stops: for its landing) [s]
    stop: bool = False
    arrive: float = math.nan  # stops: the landing time
    goal: bool = False
    dead: bool = False
    later: Iterator[tuple[float, float]] | None = None  # stops: the station's next windows

    def soc(self, tau: float) -> float:
        return self.s0 + (tau - self.t0) * self.slope if self.slope else self.s0


@dataclass(slots=True)
class _Move:
    """One leg ``k`` to ``v`` from ``lab``, departing in ``window`` (flight time ``dt``,
    energy ``e`` as a fraction of the battery), made into labels only when its key comes up:
    first cut by the leg's safe departures (``more``, None until then), then one safe piece
    at a time."""

    lab: _Label
    k: int
    v: int
    lands: bool
    dt: float
    e: float
    window: tuple[float, float]
    more: Iterator[tuple[float, float]] | None = None


def _dominates(a: _Label, b: _Label) -> bool:
    if a.landed and not b.landed:
        return False
    if a.t0 > b.t0 + EPS_T or a.t1 < b.t1 - EPS_T:
        return False
    return a.soc(b.t0) >= b.soc(b.t0) - EPS_S and (
        math.isinf(b.t1) or a.soc(b.t1) >= b.soc(b.t1) - EPS_S
    )


def _gaps(
    busy: tuple[Sequence[float], Sequence[float]], t_s: float
) -> Iterator[tuple[float, float]]:
    """Free intervals ``[start, end)`` of one pad that end after ``t_s``, in time order."""
    starts, ends = busy
    k = bisect_right(ends, t_s)
    gap_start = ends[k - 1] if k else -math.inf
    for i in range(k, len(starts)):
        if starts[i] > t_s:
            yield gap_start, starts[i]
        gap_start = ends[i]
    yield gap_start, math.inf


def _pad_windows(
    busy: tuple[Sequence[float], Sequence[float]], arrive_s: float, charge_s: float
) -> Iterator[tuple[float, float]]:
    """Departure windows of one pad for a drone landing at ``arrive_s`` needing ``charge_s``."""
    for gs, ge in _gaps(busy, arrive_s):
        ready = max(arrive_s, gs) + charge_s
        close = ge - GAP_MARGIN_S if math.isfinite(ge) else math.inf
        if ready <= close:
            yield ready, close


def _merged(
    streams: Sequence[Iterator[tuple[float, float]]],
) -> Iterator[tuple[float, float]]:
    """The union of sorted interval streams, as sorted disjoint closed intervals."""
    cur: tuple[float, float] | None = None
    for lo, hi in heapq.merge(*streams):
        if cur is not None and lo <= cur[1]:
            cur = (cur[0], max(cur[1], hi))
            continue
        if cur is not None:
            yield cur
        cur = (lo, hi)
    if cur is not None:
        yield cur


def wind_pieces(ctx: Context, t0: float, t1: float) -> list[tuple[float, float]]:
    """``[t0, t1]`` cut where the wind changes; each piece ends just before the change."""
    wind = ctx.wind
    if not isinstance(wind, WindSeries):
        return [(t0, t1)]
    pieces = []
    cur = t0
    for change in wind.times_s:
        if change <= cur:
            continue
        if change > t1:
            break
        if change - WIND_EDGE_S >= cur:
            pieces.append((cur, change - WIND_EDGE_S))
        cur = change
    pieces.append((cur, t1))
    return pieces


def search_bounds(ctx: Context, request: Request, dst: int) -> Bounds:
    """Lower bounds valid in every wind state from the release on (element-wise minimum)."""
    wind = ctx.wind
    if not isinstance(wind, WindSeries):
        return lower_bounds(ctx, request, dst)
    first = wind.state_at(request.release_s)
    times = [request.release_s, *wind.times_s[first + 1 :]]
    found = [lower_bounds(ctx, dataclasses.replace(request, release_s=t), dst) for t in times]
    return Bounds(
        time_s=np.minimum.reduce([b.time_s for b in found]),
        energy_soc=np.minimum.reduce([b.energy_soc for b in found]),
    )


@dataclass(slots=True)
class AirspaceSearch:
    """One request's search (see the module docstring).

    Parameters
    ----------
    ctx, request, src, dst
        What is planned.
    charging
        ``"full"`` or ``"partial"`` (stops of a fixed route charge to their given targets).
    route
        A fixed route (station indices) to schedule, or None to search every walk.
    targets
        Fixed route: stop position -> charge target.
    """

    ctx: Context
    request: Request
    src: int
    dst: int
    charging: Charging
    route: Sequence[int] | None = None
    targets: Mapping[int, float] = field(default_factory=dict)
    bounds: Bounds = field(init=False)
    key_at: SearchKey = field(init=False)
    full_soc: float = field(init=False)
    labels: dict[tuple[int, int], list[_Label]] = field(default_factory=dict, init=False)
    heap: list[tuple[float, int, _Label | _Move]] = field(default_factory=list, init=False)
    counter: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if self.ctx.hover_while_waiting:
            raise ValidationError(
                "hover_while_waiting: got True, expected False: a drone keeping clear of "
                "booked flights waits landed"
            )
        self.bounds = search_bounds(self.ctx, self.request, self.dst)
        self.full_soc = self.ctx.drone.charging.full_soc
        self.key_at = search_key_of(
            self.ctx, self.request, self.dst, self.charging, self.bounds, self.route is None
        )

    @property
    def rate(self) -> float:
        return 1.0 / self.ctx.drone.charging.min_seconds_per_soc

    def key(self, lab: _Label) -> float:
        return lab.t0 if lab.goal else self.key_at(lab.node, lab.t0, lab.s0, lab.landed)


    def push(self, lab: _Label) -> None:
        """Queue ``lab`` unless another label dominates it; a stop's later windows are still
        made, one at a time, when its first one is dominated."""
        if not self.admit(lab):
            self.next_window(lab)

    def admit(self, lab: _Label) -> bool:
        """Queue ``lab``; False when a label of its bucket dominates it (not queued)."""
        key = self.key(lab)
        if not math.isfinite(key):
            return True  # no plan goes on from it, nor from its later windows
        bucket = self.labels.setdefault((-1, -1) if lab.goal else (lab.node, lab.pos), [])
        for other in bucket:
            if not other.dead and _dominates(other, lab):
                return False
        for other in bucket:
            if not other.dead and _dominates(lab, other):
                other.dead = True
        bucket[:] = [o for o in bucket if not o.dead]
        bucket.append(lab)
        self.counter += 1
        heapq.heappush(self.heap, (key, self.counter, lab))
        return True

    def run(self, max_expansions: int | None = None) -> _Label | None:
        """The optimal goal label, or None when no plan exists."""
        release = float(self.request.release_s)
        pos = 0 if self.route is not None else -1
        self.push(_Label(self.src, pos, release, math.inf, 1.0, 0.0, True, None, math.nan))
        budget = max_expansions
        while self.heap:
            _, _, item = heapq.heappop(self.heap)
            if isinstance(item, _Move):
                self.resume(item)
                continue
            lab = item
            if lab.dead:
                self.next_window(lab)
                continue
            if lab.goal:
                return lab
            if budget is not None:
                budget -= 1
                if budget < 0:
                    raise SearchBudgetExceeded(max_expansions or 0)
            self.expand(lab)
        return None

    def moves(self, lab: _Label) -> list[tuple[int, bool]]:
        """``(segment, lands)`` of every leg the label may fly next."""
        net = self.ctx.network
        if self.route is not None:
            k = net.segment_index(self.route[lab.pos], self.route[lab.pos + 1])
            last = lab.pos + 1 == len(self.route) - 1
            return [(k, last or (lab.pos + 1) in self.targets)] if k >= 0 else []
        out = []
        for k in range(int(net.segments.indptr[lab.node]), int(net.segments.indptr[lab.node + 1])):
            v = int(net.segments.dst[k])
            if v == self.dst:
                out.append((k, True))
                continue
            out.append((k, False))
            if net.pads[v] >= 1:
                out.append((k, True))
        return out

    def next_window(self, lab: _Label) -> None:
        """A stop's next window, made only once its current one is expanded or dominated (its
        key is no smaller); the one after it too while they are dominated."""
        while lab.later is not None:
            nxt = next(lab.later, None)
            if nxt is None:
                return
            lab = dataclasses.replace(lab, t0=nxt[0], t1=nxt[1], dead=False)
            if self.admit(lab):
                return

    def is_goal(self, v: int, pos: int) -> bool:
        return v == self.dst and (self.route is None or pos == len(self.route) - 1)

    def move_key(self, move: _Move) -> float:
        """A key no larger than that of any label ``move`` makes: departing at or after the
        window's start, with the charge then (a landing: after the least charge it needs;
        charging to a target, stop labels do not gain charge in their window)."""
        lab, v, lands = move.lab, move.v, move.lands
        lo = move.window[0]
        t = lo + move.dt
        s = (lab.s0 + (lo - lab.t0) * lab.slope if lab.slope else lab.s0) - move.e
        if self.route is None:
            if v == self.dst:
                return t
            if not lands or self.charging == "partial":
                # a partial charge from s at the fastest rate keeps the key at least this
                return self.key_at(v, t, s, lands)
            target = self.full_soc
        else:
            pos = lab.pos + 1
            if pos == len(self.route) - 1 and v == self.dst:
                return t
            if not lands:
                return self.key_at(v, t, s, False)
            target = self.targets.get(pos, self.full_soc)
        if target <= s:
            return self.key_at(v, t, s, True)
        return self.key_at(v, t + self.ctx.drone.charging.charge_time_s(s, target), target, True)

    def queue(self, move: _Move) -> None:
        key = self.move_key(move)
        if math.isfinite(key):
            self.counter += 1
            heapq.heappush(self.heap, (key, self.counter, move))

    def resume(self, move: _Move) -> None:
        """The labels of ``move``'s next safe piece; the move queued again for the rest."""
        if move.more is None:
            air = self.ctx.airspace
            assert air is not None  # moves of a search without bookings are never cut
            lo, hi = move.window
            move.more = iter_safe_departures(air, move.k, move.dt, lo, hi)
            first = next(move.more, None)
            if first is None:
                return
            move.window = first
        a, b = move.window
        lab = move.lab
        self.arrive(lab, move.k, move.v, move.lands, move.dt, a, b, lab.soc(a) - move.e)
        nxt = next(move.more, None)
        if nxt is not None:
            move.window = nxt
            self.queue(move)

    def expand(self, lab: _Label) -> None:
        self.next_window(lab)
        ctx, drone = self.ctx, self.ctx.drone
        cut = ctx.airspace_busy
        payload = self.request.payload_kg
        pieces = wind_pieces(ctx, lab.t0, lab.t1)
        dst = ctx.network.segments.dst
        for k, lands in self.moves(lab):
            v = int(dst[k])
            for p0, p1 in pieces:
                dt, base, feasible, _ = ctx.segment(payload, p0, k)
                if not feasible or not math.isfinite(base):
                    continue
                e = base + (drone.takeoff_j if lab.landed else 0.0)
                e = (e + (drone.landing_j if lands else 0.0)) / drone.capacity_j
                short = drone.reserve_fraction + e - lab.soc(p0)
                lo = p0
                if short > SOC_TOLERANCE:  # the evaluator's slack on the reserve
                    if not lab.slope:
                        continue
                    lo = p0 + short / lab.slope
                    if lo > p1 + EPS_T:
                        continue
                    lo = min(lo, p1)
                # the labels are made when the move's key comes up (most never are)
                self.queue(_Move(lab, k, v, lands, dt, e, (lo, p1), None if cut else iter(())))

    def arrive(
        self, lab: _Label, k: int, v: int, lands: bool, dt: float, a: float, b: float, sa: float
    ) -> None:
        """Labels at ``v`` for the departures ``[a, b]`` of ``lab`` (SoC ``sa`` at ``a``)."""
        pos = lab.pos + 1 if self.route is not None else -1
        if self.is_goal(v, pos):
            self.push(_Label(v, pos, a + dt, a + dt, sa, 0.0, True, lab, a, goal=True))
        elif not lands:
            self.push(_Label(v, pos, a + dt, b + dt, sa, lab.slope, False, lab, a))
        else:
            self.land(lab, v, pos, a, a + dt, b + dt, sa)

    def land(
        self, parent: _Label, v: int, pos: int, dep: float, a0: float, a1: float, sa0: float
    ) -> None:
        """Stop labels for landing in ``[a0, a1]`` (departing from ``parent`` at ``dep`` for
        ``a0``): one per free pad interval while charging, else the merged windows."""
        pads = self.ctx.pads
        charging = self.ctx.drone.charging
        full = charging.full_soc
        if self.route is None and self.charging == "partial":
            for pad in range(pads.pad_count(v)):
                for gs, ge in _gaps(pads.busy(v, pad), a0):
                    arrive = min(max(a0, gs), a1) if parent.slope else a0
                    soc = sa0 + (arrive - a0) * parent.slope
                    close = ge - GAP_MARGIN_S if math.isfinite(ge) else math.inf
                    left = dep + (arrive - a0)
                    self.partial_stop(parent, v, pos, left, arrive, soc, max(arrive, gs), close)
            return
        # Departing with the same charge whatever the pad: the stop's windows merged over the
        # pads, each next one made only when the one before is expanded.
        target = self.targets.get(pos, full) if self.route is not None else full
        goal_soc = max(target, sa0)
        charge = charging.charge_time_s(sa0, goal_soc) if goal_soc > sa0 else 0.0
        windows = _merged(
            [_pad_windows(pads.busy(v, pad), a0, charge) for pad in range(pads.pad_count(v))]
        )
        first = next(windows, None)
        if first is not None:
            self.push(
                _Label(
                    v,
                    pos,
                    first[0],
                    first[1],
                    goal_soc,
                    0.0,
                    True,
                    parent,
                    dep,
                    True,
                    a0,
                    later=windows,
                )
            )

    def partial_stop(
        self,
        parent: _Label,
        v: int,
        pos: int,
        dep: float,
        arrive: float,
        soc: float,
        begin: float,
        close: float,
    ) -> None:
        """A charging window from ``begin`` and, once full, a holding window until ``close``
        (landing at ``arrive``, departing from ``parent`` at ``dep``)."""
        if begin > close:
            return
        full = self.ctx.drone.charging.full_soc
        rate = self.rate
        at_full = begin + max(full - soc, 0.0) / rate
        if at_full > begin:
            self.push(
                _Label(
                    v, pos, begin, min(at_full, close), soc, rate, True, parent, dep, True, arrive
                )
            )
        if at_full < close:
            self.push(_Label(v, pos, at_full, close, full, 0.0, True, parent, dep, True, arrive))

    def decisions(self, goal: _Label) -> tuple[list[int], dict[int, float], dict[int, float]]:
        """``(route, stop targets, requested departures)`` of the goal's plan."""
        chain: list[tuple[_Label, float]] = []  # label, its departure time
        lab: _Label | None = goal
        tau = goal.t0
        while lab is not None:
            chain.append((lab, tau))
            # the parent's departure, exact where it is a window's start (a wind change)
            tau = lab.dep0 if lab.stop or lab.goal else lab.dep0 + (tau - lab.t0)
            lab = lab.parent
        chain.reverse()
        route: list[int] = []
        stops: dict[int, float] = {}
        departures: dict[int, float] = {}
        full = self.ctx.drone.charging.full_soc
        for pos, (lab, dep) in enumerate(chain):
            route.append(lab.node)
            if pos == 0:
                departures[0] = dep
            elif lab.stop:
                stops[pos] = min(lab.soc(dep), full) if lab.slope else lab.s0
                departures[pos] = dep
        return route, stops, departures
