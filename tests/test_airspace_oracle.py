"""``optimal`` around booked flights against an independent brute force.

The brute force and the conflict checker (``tests/oracle/airspace_bruteforce.py``) are written
from docs/model.md ("Airspace: booked flights never meet") alone. Hand-made cases have answers
worked out by hand in their comments. The randomized family draws seeded networks of 4-7
stations, busy pads, booked flights (rounds of head-on, same-direction, crossing and station
flights timed against the best plan around the flights booked so far, and some at random) and
constant or changing winds, and asks that ``optimal``'s plan is proven, meets no booked flight
and no reserved pad, and delivers as soon as the brute force (to ``TOL_RANDOM``; exactly
equal when the brute force certifies that no longer walk can do better, else no later), or
both find no delivery. The seed's planners' plans are checked against the same rules.
The brute force's enumeration is bounded by a count of chains (``MAX_NODES``), not a clock.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
from collections.abc import Callable, Sequence

import numpy as np
import pytest
from oracle.airspace_bruteforce import (
    AirGeometry,
    AirResult,
    BookedFlight,
    BudgetExceeded,
    brute_force,
    pair_conflicts,
    plan_conflicts,
)

from skyroute.model.airspace import MemoryAirspaceCalendar
from skyroute.model.charging import LinearCharging
from skyroute.model.drones import DroneSpec, get_drone
from skyroute.model.evaluate import Context
from skyroute.model.geo import LocalProjection
from skyroute.model.levels import levelled
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar
from skyroute.model.plan import Flight, Plan
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, Wind, WindSeries
from skyroute.planners import get_planner, planner_names
from skyroute.planners.optimal import OptimalPlanner

H = 5.0
"""Headway [s]."""
TOL = 1e-6
"""Agreement of delivery times in the hand-made cases [s]."""
TOL_RANDOM = 1e-5
"""Agreement of delivery times in the random family [s]. The model's conflict checks carry a
1e-6 s tolerance, so a departure at the left end of a forbidden interval may be taken up to
that much early; a partial charge upstream then shifts the arrival by as much again."""


@functools.cache
def projection() -> LocalProjection:
    """One local projection for every test network (building one takes tens of ms)."""
    return LocalProjection(151.2, -33.87)


def build_network(xy: Sequence[tuple[float, float]], pads: Sequence[int], *,
                  los_m: float, altitudes: Sequence[float] | None = None,
                  pairs: Sequence[tuple[int, int]] | None = None) -> Network:
    """Stations at projected ``xy`` [m] (ids ``S0, S1, ...``)."""
    proj = projection()
    x = np.array([p[0] for p in xy], dtype=float)
    y = np.array([p[1] for p in xy], dtype=float)
    lon, lat = proj.inverse(x, y)
    ids = [f"S{i}" for i in range(len(xy))]
    return Network.build(
        name="air", ids=ids, names=ids, lon=lon, lat=lat,
        altitude_m=np.asarray(altitudes if altitudes is not None else [30.0] * len(xy)),
        pads=np.asarray(pads), los_range_m=los_m, clearance_m=5.0, projection=proj,
        explicit_pairs=None if pairs is None else np.asarray(pairs, dtype=np.int64),
    )


def segment(net: Network, u: int, v: int) -> int:
    k = net.segment_index(u, v)
    assert k >= 0
    return k


@dataclasses.dataclass
class Case:
    """One instance: the library's context and the same data for the brute force."""

    net: Network
    drone: DroneSpec
    wind: Wind
    pads: MemoryPadCalendar
    booked: list[BookedFlight]
    request: Request
    levels: int | None = None
    """Flight levels flown (``net`` carries them; the brute force is told the count)."""

    def context(self) -> Context:
        air = MemoryAirspaceCalendar.for_network(self.net, headway_s=H)
        by_owner: dict[str, list[tuple[int, float, float]]] = {}
        for b in self.booked:
            by_owner.setdefault(b.owner, []).append((b.segment, b.depart_s, b.arrive_s))
        for owner, legs in by_owner.items():
            air.book(owner, legs)
        return Context(self.net, self.drone, self.wind, calendar=self.pads.copy(), airspace=air)

    def oracle(self, charging: str = "full", max_legs: int = 5,
               max_nodes: int | None = None) -> AirResult:
        ctx = Context(self.net, self.drone, self.wind, calendar=self.pads.copy())
        return brute_force(ctx, self.request, self.booked, H, charging, max_legs, max_nodes,
                           self.levels)

    def library(self, charging: str = "full") -> Plan:
        return OptimalPlanner(charging=charging).plan(self.context(), self.request)


def plan_problems(case: Case, plan: Plan) -> list[str]:
    """What is wrong with a delivered plan under the model: conflicts with booked flights,
    reserved pads, waits in the air, a start before the release."""
    out = plan_conflicts(case.net, plan.flights, case.booked, H, levels=case.levels)
    legs = plan.legs
    if plan.flights and plan.flights[0].depart_s < case.request.release_s - 1e-9:
        out.append("takes off before the release")
    for a, b in itertools.pairwise(legs):
        if isinstance(a, Flight) and isinstance(b, Flight) and abs(b.depart_s - a.arrive_s) > 1e-6:
            out.append(f"waits {b.depart_s - a.arrive_s:.3f} s in the air at {a.target}")
    for s in plan.stops:
        st = case.net.index(s.station)
        if s.pad < 0:
            if s.depart_s - s.arrive_s > 1e-6:
                out.append(f"waits at {s.station} without a pad")
            continue
        starts, ends = case.pads.busy(st, s.pad)
        for r0, r1 in zip(starts, ends, strict=True):
            if r0 < s.depart_s - 1e-9 and s.charge_start_s < r1 - 1e-9:
                out.append(f"pad {s.pad} at {s.station} is reserved over [{r0}, {r1})")
    return out


M100 = get_drone("m100")
QUICK = dataclasses.replace(M100, charging=LinearCharging(full_charge_s=60.0))
"""The M100 charging from empty in one minute (hand-made holds: any charge ends early)."""


def line(n: int = 3, pads: int = 1) -> Network:
    """``S0 - S1 - ...`` due north, 1000 m apart, only neighbours linked (100 s at 10 m/s)."""
    return build_network([(0.0, 1000.0 * i) for i in range(n)], [pads] * n, los_m=1100.0)


def flight_s(net: Network, u: int, v: int) -> float:
    """Flight time at the M100's 10 m/s ground speed in still air [s]."""
    return float(net.length_m[segment(net, u, v)]) / 10.0


def check(case: Case, expected_s: float, charging: str = "full") -> None:
    """Both the brute force and ``optimal`` deliver in ``expected_s``; the plan is clean."""
    brute = case.oracle(charging)
    assert brute.delivery_s(case.request) == pytest.approx(expected_s, abs=TOL)
    plan = case.library(charging)
    assert plan.delivered, plan.reason
    assert plan.proven_optimal is True
    assert plan.delivery_time_s == pytest.approx(expected_s, abs=TOL)
    assert plan_problems(case, plan) == []


def test_head_on_on_the_only_corridor_forces_a_ground_delay() -> None:
    # S0 -> S1 takes d = 100 s. A booked S1 -> S0 flies [50, 150]; head-on forbids departures
    # in (50 - d - h, 150 + h) = (-55, 155) (the station passes forbid sub-intervals of it).
    # So the drone waits on the ground until 155 s and lands at 255 s.
    net = line(2)
    d = flight_s(net, 0, 1)
    assert d == pytest.approx(100.0, abs=1e-6)
    case = Case(net, M100, ConstantWind(), MemoryPadCalendar.for_network(net.pads),
                [BookedFlight("b", segment(net, 1, 0), 50.0, 150.0)],
                Request("r", "S0", "S1", 0.0, 0.0))
    check(case, 155.0 + d)
    plan = case.library()
    assert plan.ground_delay_s == pytest.approx(155.0, abs=TOL)


def test_same_direction_overtaking_and_headway() -> None:
    # A booked S0 -> S1 slower flight [10, 210] (200 s). Ours lasts 100 s: same direction
    # forbids (10 - h - 0, 10 + h + (200 - 100)) = (5, 115); release 6 s: depart at 115 s
    # (entering 105 s after it, leaving 5 s after it, so never closer than 5 s).
    net = line(2)
    case = Case(net, M100, ConstantWind(), MemoryPadCalendar.for_network(net.pads),
                [BookedFlight("b", segment(net, 0, 1), 10.0, 210.0)],
                Request("r", "S0", "S1", 6.0, 0.0))
    check(case, 115.0 + 100.0 - 6.0)


def test_crossing_at_the_same_altitude_band() -> None:
    # S0 (-500, 0) -> S1 (500, 0) crosses S2 (0, -500) -> S3 (0, 500) at the origin, half-way
    # along both. Booked S2 -> S3 over [0, 100] passes it at 50 s; ours passes it at tau + 50:
    # forbidden (50 - h - 50, 50 + h - 50) = (-5, 5), so we take off at 5 s and land at 105 s.
    xy = [(-500.0, 0.0), (500.0, 0.0), (0.0, -500.0), (0.0, 500.0)]
    net = build_network(xy, [1, 1, 1, 1], los_m=1100.0, pairs=[(0, 1), (2, 3)])
    geom = AirGeometry(net)
    assert len(geom.crossing_points) == 1
    case = Case(net, M100, ConstantWind(), MemoryPadCalendar.for_network(net.pads),
                [BookedFlight("b", segment(net, 2, 3), 0.0, 100.0)],
                Request("r", "S0", "S1", 0.0, 0.0))
    check(case, 105.0)
    # Rooftops 10 m and 60 m: the bands [10, 10] and [60, 60] never meet, no crossing.
    high = build_network(xy, [1, 1, 1, 1], los_m=1100.0, pairs=[(0, 1), (2, 3)],
                         altitudes=[10.0, 10.0, 60.0, 60.0])
    assert AirGeometry(high).crossing_points == []
    check(dataclasses.replace(case, net=high, pads=MemoryPadCalendar.for_network(high.pads)),
          100.0)


def test_station_flown_through() -> None:
    # S0 (0, 0) - S1 (0, 1000) - S2 (0, 2000) and S3 (1000, 1000) linked to S1 only. We fly
    # S0 -> S1 -> S2 without landing (S1 has no pad), passing S1 at tau + 100. A booked
    # S3 -> S1 over [0, 102] passes S1 at 102: forbidden (102 - h - 100, 102 + h - 100) =
    # (-3, 7). Take-off at 7 s, S1 at 107 s (5 s after it), landing at 207 s.
    net = build_network([(0.0, 0.0), (0.0, 1000.0), (0.0, 2000.0), (1000.0, 1000.0)],
                        [1, 0, 1, 1], los_m=1100.0)
    case = Case(net, M100, ConstantWind(), MemoryPadCalendar.for_network(net.pads),
                [BookedFlight("b", segment(net, 3, 1), 0.0, 102.0)],
                Request("r", "S0", "S2", 0.0, 0.0))
    check(case, 207.0)


def test_hold_on_a_pad() -> None:
    # Line S0 - S1 - S2, 100 s a leg, a one-minute full charge (QUICK). Booked: S1 -> S0 over
    # [150, 250] (forbids S0 -> S1 departures in (150 - 100 - 5, 250 + 5) = (45, 255)) and
    # S2 -> S1 over [150, 250] (forbids S1 -> S2 departures in (45, 255)). Flying through S1
    # needs tau and tau + 100 both outside (45, 255): tau >= 255, arrival 455 s. Stopping:
    # off at 0 s, S1 at 100 s (50 s before the booked flight passes it), the pad is reserved
    # [0, 120): charge from 120 s for under 60 s, hold to 255 s, off at 255 s (S1's passes at
    # 150 and 250 s are >= 5 s away), arrival 355 s.
    net = line(3)
    pads = MemoryPadCalendar.for_network(net.pads)
    pads.reserve(1, 0, 0.0, 120.0, "other")
    case = Case(net, QUICK, ConstantWind(), pads,
                [BookedFlight("b", segment(net, 1, 0), 150.0, 250.0),
                 BookedFlight("c", segment(net, 2, 1), 150.0, 250.0)],
                Request("r", "S0", "S2", 0.0, 0.0))
    check(case, 355.0)
    plan = case.library()
    (stop,) = plan.stops
    assert stop.station == "S1"
    assert stop.charge_start_s == pytest.approx(120.0, abs=TOL)
    assert stop.depart_s == pytest.approx(255.0, abs=TOL)
    assert stop.hold_s > 0.0
    check(case, 355.0, charging="partial")
    # The pad also reserved over [250, 400): a hold until 255 s no longer fits the gap
    # [120, 250), and the next gap gives off at about 408 s; flying through after a ground
    # delay to 255 s (S0 passed 5 s after the booked flight, S1 at 355 s) lands at 455 s.
    pads.reserve(1, 0, 250.0, 400.0, "other")
    check(dataclasses.replace(case, pads=pads), 455.0)


def test_partial_charge_fills_the_pad_gap_before_a_busy_pad() -> None:
    # Line S0 - S1 - S2 - S3, 4000 m legs (400 s), each drawing e = 43.09 % of the battery
    # with its take-off and landing (from the segment's energy). S1's pad is reserved from
    # 700 s, S2's until 3000 s; a booked flight long after makes the sky non-empty.
    # Best partial plan: land at S1 at 400 s with 1 - e, charge until the reservation at 700 s
    # (S = 1 - e + 300 / 2400), fly to S2 (land at 1100 s with S - e), wait until 3000 s and
    # charge to the reserve plus e: c = 2400 (0.2 + e - (S - e)); deliver at 3000 + c + 400
    # = 4282.61 s. Leaving S1 as soon as the battery allows (S = 0.2 + e) is 151.6 s slower
    # (the whole second charge then waits for S2's pad), charging to full takes until S1's pad
    # is free after 10000 s.
    net = line(4).scaled(4.0)
    ctx = Context(net, M100, ConstantWind())
    cap = M100.capacity_j
    e = (ctx.segment(0.0, 0.0, segment(net, 0, 1))[1] + M100.takeoff_j + M100.landing_j) / cap
    assert e == pytest.approx(0.4309, abs=1e-4)
    leave_s1 = 1.0 - e + 300.0 / 2400.0
    expected = 3000.0 + 2400.0 * (0.2 + e - (leave_s1 - e)) + 400.0
    pads = MemoryPadCalendar.for_network(net.pads)
    pads.reserve(1, 0, 700.0, 10_000.0, "other")
    pads.reserve(2, 0, 0.0, 3000.0, "other")
    case = Case(net, M100, ConstantWind(), pads,
                [BookedFlight("b", segment(net, 3, 2), 20_000.0, 20_400.0)],
                Request("r", "S0", "S3", 0.0, 0.0))
    brute = case.oracle("partial")
    assert brute.delivery_s(case.request) == pytest.approx(expected, abs=TOL)
    assert brute.departures[1] == pytest.approx(700.0, abs=TOL)
    plan = case.library("partial")
    assert plan.proven_optimal is True
    # optimal leaves S1 1e-6 s before the reservation (the checks' tolerance), so a
    # microsecond less charge there: allowed by TOL_RANDOM.
    assert plan.delivery_time_s == pytest.approx(expected, abs=TOL_RANDOM)
    assert plan_problems(case, plan) == []


WIND_CHANGE_S = 777.7777777777
"""When the headwind of :func:`wind_change_case` stops [s]."""


def wind_change_case() -> Case:
    # S0 -> S1 is 6500 m (650 s at 10 m/s). Until T = 777.7777777777 s a 9 m/s wind blows from
    # the north, straight against us: the leg would land below the reserve (SoC 0.161). From
    # T the air is calm and the leg lands above it. A leg takes the wind in force at its
    # departure, and at T that is the new one, so the drone waits on the ground until T:
    # delivery T + 650 - 10 (release) = 1417.7777777777 s. (The booked flight, far later,
    # only makes the sky non-empty.)
    net = line(2).scaled(6.5)
    return headwind_until(net, M100, WIND_CHANGE_S, "S1",
                          BookedFlight("b", segment(net, 1, 0), 5000.0, 5650.0))


def headwind_until(net: Network, drone: DroneSpec, change_s: float, destination: str,
                   booked: BookedFlight) -> Case:
    """A 9 m/s wind from the north until ``change_s``, calm after; release 10 s from S0."""
    return Case(net, drone, WindSeries((0.0, change_s), (9.0, 0.0), (0.0, 0.0)),
                MemoryPadCalendar.for_network(net.pads), [booked],
                Request("r", "S0", destination, 10.0, 0.0))


def test_optimal_waits_for_the_wind_change() -> None:
    """Once a plan rebuilt its take-off one ulp before the change, under the old wind."""
    check(wind_change_case(), WIND_CHANGE_S + 640.0)


HOLD_UNTIL_S = 3753.8027345132455
"""When the headwind of :func:`hold_for_wind_case` stops [s]."""


def hold_for_wind_case() -> Case:
    # S0 (0, 0) - S1 (0, 1000) - S2 (0, 7500), only those two links. S0 -> S1 is 100 s and
    # cheap even against the 9 m/s north wind; S1 -> S2 (6500 m, 650 s) lands below the
    # reserve until the calm at T = 3753.8027345132455 s. So: off at the release (10 s), S1 at
    # 110 s, a charge of under a minute (QUICK), hold on the pad until T, land at T + 650:
    # delivery T + 640 s.
    net = build_network([(0.0, 0.0), (0.0, 1000.0), (0.0, 7500.0)], [1, 1, 1], los_m=6600.0,
                        pairs=[(0, 1), (1, 2)])
    return headwind_until(net, QUICK, HOLD_UNTIL_S, "S2",
                          BookedFlight("b", segment(net, 2, 1), 90_000.0, 90_650.0))


@pytest.mark.parametrize(("make", "change_s", "departures"), [
    (wind_change_case, WIND_CHANGE_S, {0: WIND_CHANGE_S}),
    (hold_for_wind_case, HOLD_UNTIL_S, {0: 10.0, 1: HOLD_UNTIL_S}),
])
def test_brute_force_waits_for_the_wind_change(
    make: Callable[[], Case], change_s: float, departures: dict[int, float]
) -> None:
    case = make()
    brute = case.oracle()
    assert brute.departures == departures
    assert brute.delivery_s(case.request) == pytest.approx(change_s + 640.0, abs=TOL)


def test_optimal_holds_for_the_wind_change() -> None:
    """Once the hold ended one ulp before the wind change, under the old wind."""
    check(hold_for_wind_case(), HOLD_UNTIL_S + 640.0)


def test_checker_names_each_kind_of_conflict() -> None:
    xy = [(-500.0, 0.0), (500.0, 0.0), (0.0, -500.0), (0.0, 500.0)]
    net = build_network(xy, [1, 1, 1, 1], los_m=1100.0, pairs=[(0, 1), (2, 3)])
    geom = AirGeometry(net)
    ab, ba, cd = segment(net, 0, 1), segment(net, 1, 0), segment(net, 2, 3)
    assert any("head-on" in c for c in pair_conflicts(geom, ab, 0, 100, ba, 100 + H - 1e-3,
                                                      200, H))
    assert pair_conflicts(geom, ab, 0, 100, ba, 100 + H, 200, H) == []
    assert any("same direction" in c for c in pair_conflicts(geom, ab, 0, 100, ab, 3, 90, H))
    assert pair_conflicts(geom, ab, 0, 100, ab, 5, 105, H) == []
    assert any("crossing" in c for c in pair_conflicts(geom, ab, 0, 100, cd, 4, 104, H))
    assert pair_conflicts(geom, ab, 0, 100, cd, 5, 105, H) == []


# ---------------------------------------------------------------------- random instances
def random_network(rng: np.random.Generator) -> Network:
    """4-7 stations in general position, strongly connected, pads 0-2 (two or more with)."""
    while True:
        n = int(rng.integers(4, 8))
        half = float(rng.uniform(400.0, 800.0))
        xy = [(float(a), float(b)) for a, b in rng.uniform(-half, half, (n, 2))]
        pads = rng.integers(0, 3, n)
        if (pads >= 1).sum() < 2:
            continue
        try:
            net = build_network(xy, pads.tolist(), los_m=float(rng.uniform(0.9, 1.8)) * half,
                                altitudes=rng.uniform(20.0, 60.0, n).round(1).tolist())
        except Exception:  # stations closer than the minimum spacing: draw again
            continue
        if len(net.components()) == 1:
            return net


def random_wind(rng: np.random.Generator, release: float, series: bool) -> Wind:
    speed, from_deg = float(rng.uniform(0.0, 6.0)), float(rng.uniform(0.0, 360.0))
    if not series:
        return ConstantWind(speed, from_deg)
    rows = int(rng.integers(2, 5))
    changes = sorted(rng.uniform(release + 20.0, release + 1500.0, rows - 1).tolist())
    times = [release - 10.0, *changes]
    return WindSeries(tuple(times), tuple(rng.uniform(0.0, 7.0, rows).tolist()),
                      tuple(rng.uniform(0.0, 360.0, rows).tolist()))


def add_bookings(rng: np.random.Generator, net: Network, req: Request,
                 flights: Sequence[tuple[int, float, float]], booked: list[BookedFlight],
                 n: int, levels: int | None = None) -> None:
    """Add up to ``n`` booked flights (one or two legs each) clear of ``booked``: head-on and
    same-direction flights on the corridors of ``flights`` (a plan's legs) timed to meet
    them, flights over their crossings and stations, and flights at random."""
    geom = AirGeometry(net, levels)
    passes = [(k, t0, t1 - t0) for k, t0, t1 in flights]
    seg = net.segments
    reverse = {(int(seg.src[k]), int(seg.dst[k])): k for k in range(net.n_segments)}
    goal = len(booked) + n
    for _ in range(4 * n):
        if len(booked) >= goal:
            break
        i = len(booked)
        kind = rng.integers(0, 4) if passes else 3
        slack = float(rng.uniform(-150.0, 300.0))
        if kind <= 1:  # on the route's corridor, head-on (0) or behind/ahead (1)
            k, t0, d = passes[int(rng.integers(len(passes)))]
            kb = reverse[(geom.dst[k], geom.src[k])] if kind == 0 else k
            db = d * float(rng.uniform(0.6, 1.6))
            legs = [(kb, t0 + slack, t0 + slack + db)]
        elif kind == 2:  # over a crossing (preferred) or a station of the route, near us
            k, t0, d = passes[int(rng.integers(len(passes)))]
            points = geom.crossings[k] if geom.crossings[k] and rng.random() < 0.75 else (
                geom.fractions(k))
            pid, f = points[int(rng.integers(len(points)))]
            others = [kb for kb in range(net.n_segments) if kb != k
                      and any(p == pid for p, _ in geom.fractions(kb))]
            if not others:
                continue
            kb = others[int(rng.integers(len(others)))]
            fb = dict(geom.fractions(kb))[pid]
            db = float(net.length_m[kb]) / float(rng.uniform(6.0, 14.0))
            start = t0 + f * d - fb * db + float(rng.uniform(-9.0, 9.0))
            legs = [(kb, start, start + db)]
        else:  # anywhere, perhaps continuing on a second segment
            kb = int(rng.integers(net.n_segments))
            start = req.release_s + float(rng.uniform(-300.0, 2500.0))
            db = float(net.length_m[kb]) / float(rng.uniform(6.0, 14.0))
            legs = [(kb, start, start + db)]
            nxt = list(range(net.out_segments(geom.dst[kb]).start,
                             net.out_segments(geom.dst[kb]).stop))
            if rng.random() < 0.4 and nxt:
                k2 = nxt[int(rng.integers(len(nxt)))]
                d2 = float(net.length_m[k2]) / float(rng.uniform(6.0, 14.0))
                legs.append((k2, start + db, start + db + d2))
        new = [BookedFlight(f"b{i}", kb, float(t0), float(t1)) for kb, t0, t1 in legs]
        if all(not pair_conflicts(geom, a.segment, a.depart_s, a.arrive_s, b.segment,
                                  b.depart_s, b.arrive_s, H + 0.01) for a in new for b in booked):
            booked.extend(new)


def random_pads(rng: np.random.Generator, net: Network, release: float) -> MemoryPadCalendar:
    pads = MemoryPadCalendar.for_network(net.pads)
    for st in range(net.n_stations):
        for pad in range(int(net.pads[st])):
            t = release + float(rng.uniform(-500.0, 800.0))
            for _ in range(int(rng.integers(0, 4))):
                length = float(rng.uniform(100.0, 1500.0))
                pads.reserve(st, pad, t, t + length, "background")
                t += length + float(rng.uniform(20.0, 900.0))
    return pads


def random_case(seed: int, *, series: bool, charge_s: float | None = None,
                levels: int | None = None) -> Case:
    """A seeded instance; segments take 20-70 % of the usable battery; ``levels``: flown on
    that many flight levels (docs/model.md, "Flight levels")."""
    rng = np.random.default_rng(seed)
    net = random_network(rng)
    drone = M100
    full = charge_s if charge_s is not None else float(rng.choice([300.0, 900.0, 2400.0]))
    drone = dataclasses.replace(drone, charging=LinearCharging(full_charge_s=full))
    payload = float(rng.uniform(0.0, drone.max_payload_kg))
    release = float(rng.uniform(0.0, 500.0))
    wind = random_wind(rng, release, series)
    probe = Context(net, drone, wind)
    energy = np.median([probe.segment(payload, release, k)[1] for k in range(net.n_segments)])
    frac = float(rng.uniform(0.2, 0.7))
    net = levelled(net.scaled(frac * drone.usable_j / float(energy)), levels)
    dst = int(rng.choice(np.flatnonzero(net.pads >= 1)))  # a destination needs a pad
    others = [v for v in range(net.n_stations) if v != dst]
    if rng.random() < 0.6:  # the station farthest from the destination, for longer trips
        others = [max(others, key=lambda v: net.straight_line_m(v, dst))]
    src = int(rng.choice(others))
    req = Request(f"r{seed}", net.ids[int(src)], net.ids[int(dst)], release, payload)
    pads = random_pads(rng, net, release)
    case = Case(net, drone, wind, pads, [], req, levels)
    # Rounds of bookings that meet the best plan around the flights booked so far.
    for _ in range(int(rng.integers(1, 4))):
        best = case.oracle(max_legs=4)
        add_bookings(rng, net, req, best.flights, case.booked, int(rng.integers(2, 6)), levels)
    add_bookings(rng, net, req, [], case.booked, int(rng.integers(0, 4)), levels)
    return case


# ---------------------------------------------------------------------- the comparison
FULL_SEEDS = range(0, 240)
"""Full charging; odd seeds fly under a wind series, even ones under a constant wind."""
PARTIAL_SEEDS = range(1000, 1060)
"""Partial charging under a constant wind."""
MAX_NODES = 40_000
"""Chains the brute force may enumerate per instance (bounds the family's run time)."""
KNOWN: dict[tuple[int, str], str] = {}
"""Disagreements found and reported, expected to fail until fixed (strict)."""


@dataclasses.dataclass
class Outcome:
    """One instance's brute force and ``optimal`` answers (``brute`` None: over budget)."""

    case: Case
    brute: AirResult | None
    plan: Plan


@functools.cache
def outcome(seed: int, charging: str) -> Outcome:
    case = random_case(seed, series=charging == "full" and seed % 2 == 1)
    try:
        brute: AirResult | None = case.oracle(charging, max_nodes=MAX_NODES)
    except BudgetExceeded:
        brute = None
    return Outcome(case, brute, case.library(charging))


def describe(o: Outcome) -> str:
    b = o.brute
    lines = [f"request {o.case.request}", f"booked {o.case.booked}"]
    if b is not None:
        lines.append(f"brute force: delivery {b.delivery_s(o.case.request)} s, route {b.route}, "
                     f"stops {b.stops}, departures {b.departures}, flights {b.flights}, "
                     f"certified {b.certified}")
    lines.append(f"optimal: {o.plan.status} {o.plan.reason} delivery {o.plan.delivery_time_s} s, "
                 f"proven {o.plan.proven_optimal}")
    lines.extend(f"  {leg}" for leg in o.plan.legs)
    return "\n".join(lines)


def check_outcome(o: Outcome) -> None:
    """``optimal`` is proven, clean, and as fast as the brute force (equal when certified)."""
    plan, brute = o.plan, o.brute
    assert plan.proven_optimal is True, describe(o)
    if plan.delivered:
        assert plan_problems(o.case, plan) == [], describe(o)
    if brute is None:
        return
    lib, ref = plan.delivery_time_s, brute.delivery_s(o.case.request)
    if brute.certified or not (plan.delivered or brute.delivered):
        assert (lib == ref == math.inf) or abs(lib - ref) <= TOL_RANDOM, describe(o)
    else:
        assert lib <= ref + TOL_RANDOM, describe(o)


def seeds(values: range, charging: str) -> list[object]:
    return [
        pytest.param(s, marks=pytest.mark.xfail(strict=True, reason=KNOWN[(s, charging)]))
        if (s, charging) in KNOWN else s
        for s in values
    ]


@pytest.mark.xdist_group("airspace-oracle")
@pytest.mark.parametrize("seed", seeds(FULL_SEEDS, "full"))
def test_random_full_charging(seed: int) -> None:
    check_outcome(outcome(seed, "full"))


@pytest.mark.xdist_group("airspace-oracle")
@pytest.mark.parametrize("seed", seeds(PARTIAL_SEEDS, "partial"))
def test_random_partial_charging(seed: int) -> None:
    check_outcome(outcome(seed, "partial"))


LEVEL_SEEDS = range(3000, 3040)
"""Full charging on 1 to 4 flight levels (``1 + seed % 4``), a wind series every other four."""


@functools.cache
def level_outcome(seed: int) -> Outcome:
    case = random_case(seed, series=(seed // 4) % 2 == 1, levels=1 + seed % 4)
    try:
        brute: AirResult | None = case.oracle("full", max_nodes=MAX_NODES)
    except BudgetExceeded:
        brute = None
    return Outcome(case, brute, case.library("full"))


@pytest.mark.xdist_group("airspace-oracle")
@pytest.mark.parametrize("seed", LEVEL_SEEDS)
def test_random_levels(seed: int) -> None:
    # the brute force assigns the sectors, corridors and crossing points of the levels itself
    check_outcome(level_outcome(seed))


@pytest.mark.xdist_group("airspace-oracle")
def test_random_levels_family_exercises_the_levels() -> None:
    # Rules that ignored the levels (one corridor for both directions, crossings by the
    # rooftop bands) would forbid some plans the levels allow: on some instances the brute
    # force told nothing of the levels delivers later, or finds conflicts in optimal's plan.
    differ = 0
    for seed in LEVEL_SEEDS:
        o = level_outcome(seed)
        if o.case.levels == 1 or o.brute is None or not o.plan.delivered:
            continue
        blind = dataclasses.replace(o.case, levels=None)
        if plan_problems(blind, o.plan):
            differ += 1
    assert differ >= 3


@pytest.mark.xdist_group("airspace-oracle")
def test_random_family_is_compared_exactly_and_exercises_waits() -> None:
    """At least 200 instances are compared exactly, and they wait on the ground, hold on
    pads and stop, so the agreement is not the trivial one of an empty sky."""
    done = [outcome(s, "full") for s in FULL_SEEDS] + [outcome(s, "partial")
                                                     for s in PARTIAL_SEEDS]
    exact = [o for o in done if o.brute is not None and o.brute.certified]
    delivered = [o.plan for o in exact if o.plan.delivered]
    assert len(exact) >= 200
    assert sum(p.ground_delay_s > 1e-6 for p in delivered) >= 60
    assert sum(p.hold_s > 1e-6 for p in delivered) >= 10
    assert sum(p.n_stops > 0 for p in delivered) >= 30
    assert sum(isinstance(o.case.wind, WindSeries) for o in exact) >= 60


@pytest.mark.xdist_group("airspace-oracle")
@pytest.mark.parametrize("seed", list(FULL_SEEDS)[::10])
def test_every_planner_keeps_clear_and_optimal_is_fastest(seed: int) -> None:
    """The seed's planners keep their routes and wait on the ground until the air is free:
    their plans meet nothing booked either, and none delivers sooner than ``optimal``."""
    o = outcome(seed, "full")
    for name in planner_names():
        plan = get_planner(name).plan(o.case.context(), o.case.request)
        if not plan.delivered:
            continue
        assert plan_problems(o.case, plan) == [], (name, describe(o))
        assert o.plan.delivered, (name, describe(o))
        assert o.plan.delivery_time_s <= plan.delivery_time_s + TOL_RANDOM, (name, describe(o))
