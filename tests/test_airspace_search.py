"""The safe-interval search's own pieces: the calendar's index of safe departures against the
windowed computation, the network potentials of its key, and hand-made cases for the stop
windows it makes one at a time (answers worked out by hand, checked against the brute force of
``tests/oracle/airspace_bruteforce.py``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracle.airspace_bruteforce import BookedFlight
from test_airspace_oracle import QUICK, TOL, Case, build_network, plan_problems, segment

from skyroute.model.airspace import (
    MemoryAirspaceCalendar,
    forbidden_departures,
    safe_departures,
)
from skyroute.model.evaluate import Context
from skyroute.model.pads import MemoryPadCalendar
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind


def test_a_dominated_first_stop_window_keeps_the_later_ones() -> None:
    # Line S0 - S1 - S2 - S3 (1, 1 and 7 km legs, only neighbours linked), the QUICK M100
    # (60 s from empty to full). S1 -> S3 needs more than one battery, so every plan stops at
    # S2. S2's pad is reserved over [300, 1000) and no departure S2 -> S3 is safe in
    # (145, 355) (a booked flight leaves S2 for S3 at 150 s and takes 200 s longer than ours:
    # same direction), so every plan leaves S2 after charging in the pad's second free
    # interval [1000, inf).
    # A: S0 -> S1 -> S2 without a stop lands at 200 s with 1 - to - e01 - e12 - la and charges
    #    to full from 1000 s, taking 60 (to + e01 + e12 + la).
    # B: stopping at S1 (100 s, charged to full) lands at S2 later with more charge: it charges
    #    from 1000 s for 60 (to + e12 + la) only. So B delivers 60 e01 earlier, at
    #    1000 + 60 (to + e12 + la) + d23.
    # In the first free interval of S2's pad A's stop window [200 + 60 (...), 300) covers B's
    # (B lands later, and charging from 200 s A is ready first): A's first window dominates
    # B's, but not B's second one, which must still be made.
    xy = [(0.0, 0.0), (0.0, 1000.0), (0.0, 2000.0), (0.0, 9000.0)]
    net = build_network(xy, [1, 1, 1, 1], los_m=7100.0, pairs=[(0, 1), (1, 2), (2, 3)])
    probe = Context(net, QUICK, ConstantWind())
    cap = QUICK.capacity_j
    to, la = QUICK.takeoff_j / cap, QUICK.landing_j / cap
    leg = {(u, v): probe.segment(0.0, 0.0, segment(net, u, v)) for u, v in
           ((0, 1), (1, 2), (2, 3))}
    e01, e12, e23 = (leg[p][1] / cap for p in ((0, 1), (1, 2), (2, 3)))
    d01, d12, d23 = (leg[p][0] for p in ((0, 1), (1, 2), (2, 3)))
    usable = 1.0 - QUICK.reserve_fraction
    assert to + e12 + e23 + la > usable  # S1 -> S3 needs a stop (at S2)
    assert to + e23 + la <= usable  # S2 -> S3 does not
    assert to + e01 + e12 + la <= usable  # S0 -> S2 does not either
    assert (d01, d12) == pytest.approx((100.0, 100.0))
    pads = MemoryPadCalendar.for_network(net.pads)
    pads.reserve(2, 0, 300.0, 1000.0, "other")
    case = Case(net, QUICK, ConstantWind(), pads,
                [BookedFlight("b", segment(net, 2, 3), 150.0, 150.0 + d23 + 200.0)],
                Request("r", "S0", "S3", 0.0, 0.0))
    expected = 1000.0 + 60.0 * (to + e12 + la) + d23
    brute = case.oracle("full")
    assert brute.delivery_s(case.request) == pytest.approx(expected, abs=TOL)
    plan = case.library("full")
    assert plan.proven_optimal is True
    assert plan.delivery_time_s == pytest.approx(expected, abs=TOL)
    assert [s.station for s in plan.stops] == ["S1", "S2"]
    assert plan_problems(case, plan) == []


class Windowed:
    """A calendar seen only through the :class:`AirspaceCalendar` queries, so that
    :func:`safe_departures` takes its windowed path (no index of all time)."""

    def __init__(self, air: MemoryAirspaceCalendar) -> None:
        self.air = air
        self.headway_s = air.headway_s
        self.network = air.network
        self.crossings = air.crossings
        self.corridor_passes = air.corridor_passes
        self.point_passes = air.point_passes
        self.longest_pass_s = air.longest_pass_s


@pytest.fixture(scope="module")
def crowded() -> MemoryAirspaceCalendar:
    """A 60-station synthetic network with 400 random legs booked over one hour, conflicts
    allowed (so that forbidden intervals overlap, touch and nest)."""
    from skyroute.model.synthetic import synthetic_network

    net = synthetic_network(60, 3, target_out_degree=8.0)
    air = MemoryAirspaceCalendar.for_network(net)
    rng = np.random.default_rng(11)
    for i in range(400):
        k = int(rng.integers(net.n_segments))
        t0 = float(rng.choice([rng.uniform(0.0, 3600.0), round(rng.uniform(0.0, 3600.0))]))
        air.book(f"b{i}", [(k, t0, t0 + float(rng.uniform(20.0, 200.0)))], check=False)
    return air


def test_index_of_all_time_gives_the_windowed_safe_departures(crowded) -> None:
    air, net = crowded, crowded.network
    assert air.crossings.n_points > 0
    windowed = Windowed(air)
    rng = np.random.default_rng(5)
    checked = 0
    for k in range(net.n_segments):
        d = float(net.length_m[k]) / 12.0
        los, his = air.forbidden_index(k, d)
        assert los == [lo for lo, _ in forbidden_departures(air, k, d, -math.inf, math.inf)]
        assert his == [hi for _, hi in forbidden_departures(air, k, d, -math.inf, math.inf)]
        edges = [*los, *his]
        for _ in range(6):
            lo = float(rng.uniform(-300.0, 4000.0))
            if edges and rng.random() < 0.5:  # windows starting or ending on an edge
                lo = float(rng.choice(edges))
            hi = lo + float(rng.choice([0.0, rng.uniform(0.0, 600.0), math.inf]))
            assert safe_departures(air, k, d, lo, hi) == safe_departures(windowed, k, d, lo, hi)
            checked += 1
    assert checked > 1000


def test_index_follows_bookings_and_releases(crowded) -> None:
    air = crowded.copy()
    net = air.network
    k = 0
    d = float(net.length_m[k]) / 12.0
    before = safe_departures(air, k, d, 0.0, math.inf)
    air.book("late", [(k, 10_000.0, 10_000.0 + d)], check=False)
    after = safe_departures(air, k, d, 0.0, math.inf)
    assert after != before
    assert after == safe_departures(Windowed(air), k, d, 0.0, math.inf)
    air.release("late")
    assert safe_departures(air, k, d, 0.0, math.inf) == before


def test_random_family_instance_that_lost_a_later_stop_window() -> None:
    """Seed 1130 of the randomized family (outside the suite's range): the search delivered
    91 s after the brute force, and called it proven, when a stop's first window was dominated
    and its later windows were dropped with it."""
    from test_airspace_oracle import check_outcome, outcome

    check_outcome(outcome(1130, "full"))


def test_touching_forbidden_intervals_leave_their_common_end_safe(crowded) -> None:
    # Two booked legs leave station u 10 s apart (2 h) on two other corridors: a new leg from
    # u may not leave within 5 s of either, (95, 105) and (105, 115), and leaving at exactly
    # 105 s is 5 s from both, which the headway allows.
    net = crowded.network
    seg = net.segments
    u = next(v for v in range(net.n_stations) if net.out_segments(v).stop
             - net.out_segments(v).start >= 3)
    k1, k2, k3 = range(net.out_segments(u).start, net.out_segments(u).start + 3)
    air = MemoryAirspaceCalendar.for_network(net)
    air.book("a", [(k1, 100.0, 100.0 + float(net.length_m[k1]) / 12.0)])
    air.book("b", [(k2, 110.0, 110.0 + float(net.length_m[k2]) / 12.0)])
    assert len({int(seg.dst[k]) for k in (k1, k2, k3)}) == 3
    assert air.forbidden_index(k3, 60.0) == ([95.0, 105.0], [105.0, 115.0])
    expected = [(0.0, 95.0), (105.0, 105.0), (115.0, 200.0)]
    assert safe_departures(air, k3, 60.0, 0.0, 200.0) == expected
    assert safe_departures(Windowed(air), k3, 60.0, 0.0, 200.0) == expected
