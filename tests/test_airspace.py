"""The airspace calendar: which departures meet a booked flight, and plans that keep clear.

Expected intervals are worked out by hand from the rules of docs/model.md ("Airspace: booked
flights never meet") with the flight times read off the segment prices.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import line_network

from skyroute.errors import ValidationError
from skyroute.model.airspace import (
    DEFAULT_HEADWAY_S,
    MemoryAirspaceCalendar,
    forbidden_departures,
    leg_conflicts,
    safe_departures,
)
from skyroute.model.crossings import find_crossings
from skyroute.model.evaluate import Context, evaluate
from skyroute.model.geo import LocalProjection
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar, earliest_stay
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, WindSeries
from skyroute.planners import get_planner
from skyroute.planners.deconflict import Deconflicted
from skyroute.planners.optimal import OptimalPlanner
from skyroute.simulation.conflicts import fleet_conflicts
from skyroute.simulation.simulator import Background, simulate
from skyroute.simulation.workload import generate_requests

H = DEFAULT_HEADWAY_S


def x_network(arm_m: float = 1000.0, pads: int = 1) -> Network:
    """W-E and S-N crossing at the centre, plus the four sides W-S, S-E, E-N, N-W."""
    proj = LocalProjection(151.2, -33.87)
    x = np.array([-arm_m, arm_m, 0.0, 0.0])
    y = np.array([0.0, 0.0, -arm_m, arm_m])
    lon, lat = proj.inverse(x, y)
    ids = ["W", "E", "S", "N"]
    pairs = np.array([[0, 1], [2, 3], [0, 2], [2, 1], [1, 3], [3, 0]])
    return Network.build(
        projection=proj,
        name="x",
        ids=ids,
        names=ids,
        lon=lon,
        lat=lat,
        altitude_m=np.zeros(4),
        pads=np.full(4, pads),
        los_range_m=3 * arm_m,
        clearance_m=5.0,
        explicit_pairs=pairs,
    )


def seg(net: Network, a: str, b: str) -> int:
    return net.segment_index(net.index(a), net.index(b))


def duration(ctx: Context, k: int) -> float:
    return ctx.segment(0.5, 0.0, k)[0]


@pytest.fixture
def xnet() -> Network:
    return x_network()


def test_crossings_are_found_once_with_their_fractions(xnet) -> None:
    cr = find_crossings(xnet)
    assert cr.n_points == 1  # only W-E x S-N; the sides meet at stations
    for a, b in (("W", "E"), ("E", "W"), ("S", "N"), ("N", "S")):
        ((point, f),) = cr.of(seg(xnet, a, b))
        assert point == 0
        assert f == pytest.approx(0.5)
    assert cr.of(seg(xnet, "W", "S")) == []


def test_head_on_forbids_the_whole_occupation_plus_headway(xnet, m200) -> None:
    ctx = Context(xnet, m200)
    k, back = seg(xnet, "W", "E"), seg(xnet, "E", "W")
    d = duration(ctx, back)
    air = MemoryAirspaceCalendar.for_network(xnet)
    air.book("a", [(k, 0.0, 100.0)])
    # opposite leg [0, 100]: forbids (0 - d - h, 100 + h) (the crossing at the middle too)
    (span,) = forbidden_departures(air, back, d, -1e4, 1e4)
    assert span == pytest.approx((-d - H, 100.0 + H))
    assert leg_conflicts(air, back, 100.0 + H, 100.0 + H + d) == []
    met = leg_conflicts(air, back, 100.0 + H - 0.01, 100.0 + H - 0.01 + d)
    # it leaves E just under h after the booked leg landed there: both the corridor and E
    assert {c.kind for c in met} == {"head-on", "station"}
    assert {c.owner for c in met} == {"a"}


def test_same_direction_followers_keep_the_headway(xnet, m200) -> None:
    ctx = Context(xnet, m200)
    k = seg(xnet, "W", "E")
    d = duration(ctx, k)
    air = MemoryAirspaceCalendar.for_network(xnet)
    air.book("a", [(k, 0.0, d)])
    assert forbidden_departures(air, k, d, -1e4, 1e4) == [pytest.approx((-H, H))]
    # a slower follower (longer leg) must also not close up at the far end
    slow = d + 20.0
    (span,) = forbidden_departures(air, k, slow, -1e4, 1e4)
    assert span == pytest.approx((-H - 20.0, H))
    assert safe_departures(air, k, d, -100.0, 100.0) == [
        pytest.approx((-100.0, -H)),
        pytest.approx((H, 100.0)),
    ]


def test_station_and_crossing_passes(xnet, m200) -> None:
    ctx = Context(xnet, m200)
    we, sn, se = seg(xnet, "W", "E"), seg(xnet, "S", "N"), seg(xnet, "S", "E")
    d_we, d_sn, d_se = duration(ctx, we), duration(ctx, sn), duration(ctx, se)
    air = MemoryAirspaceCalendar.for_network(xnet)
    air.book("a", [(we, 0.0, d_we)])  # passes the centre at d_we / 2 and E at d_we
    # S->N passes the centre at tau + d_sn / 2: forbidden (d_we/2 - h - d_sn/2, ... + h)
    centre = d_we / 2 - d_sn / 2
    assert forbidden_departures(air, sn, d_sn, -1e4, 1e4) == [
        pytest.approx((centre - H, centre + H))
    ]
    assert {c.kind for c in leg_conflicts(air, sn, centre, centre + d_sn)} == {"crossing"}
    # S->E lands at E at tau + d_se: forbidden around d_we - d_se
    at_e = d_we - d_se
    assert forbidden_departures(air, se, d_se, -1e4, 1e4) == [pytest.approx((at_e - H, at_e + H))]
    (c,) = leg_conflicts(air, se, at_e, at_e + d_se)
    assert (c.kind, c.resource) == ("station", "station E")


def test_booking_refuses_a_conflict_and_release_frees_it(xnet) -> None:
    air = MemoryAirspaceCalendar.for_network(xnet)
    k = seg(xnet, "W", "E")
    air.book("a", [(k, 0.0, 100.0)])
    with pytest.raises(ValidationError, match="'b' would meet 'a'"):
        air.book("b", [(k, 2.0, 102.0)])
    copy = air.copy()
    assert air.release("a") == 1
    assert air.is_empty()
    assert not copy.is_empty()
    air.book("b", [(k, 2.0, 102.0)])
    with pytest.raises(ValidationError, match="segment"):
        air.book("c", [(99, 0.0, 1.0)])
    with pytest.raises(ValidationError, match="arrive >= depart"):
        air.book("c", [(k, 5.0, 1.0)])
    with pytest.raises(ValidationError, match="headway_s"):
        MemoryAirspaceCalendar.for_network(xnet, headway_s=0.0)


def test_earliest_stay_needs_a_pad_for_the_charge_and_the_hold() -> None:
    cal = MemoryPadCalendar.for_network([1])
    cal.reserve(0, 0, 100.0, 200.0)
    assert earliest_stay(cal, 0, 10.0, 50.0, -math.inf) == (10.0, 0)
    assert earliest_stay(cal, 0, 10.0, 50.0, 100.0) == (10.0, 0)  # holds until the next one
    assert earliest_stay(cal, 0, 10.0, 50.0, 100.5) == (200.0, 0)  # the hold does not fit
    assert earliest_stay(cal, 0, 60.0, 50.0, 0.0) == (200.0, 0)  # the charge does not fit
    two = MemoryPadCalendar.for_network([2])
    two.reserve(0, 0, 0.0, 500.0)
    assert earliest_stay(two, 0, 10.0, 50.0, 300.0) == (10.0, 1)


def test_evaluator_takes_ground_delays_and_holds_and_checks_the_air(m200) -> None:
    net = line_network(1500.0, n=3)
    ctx = Context(net, m200)
    req = Request("r", "L0", "L2", 0.0, 0.5)
    plan = evaluate(ctx, req, [0, 1, 2], {1: 1.0}, departures={0: 30.0, 1: 5000.0})
    assert plan.delivered
    first, stop, last = plan.legs
    assert first.depart_s == 30.0
    assert plan.ground_delay_s == 30.0
    assert stop.depart_s == 5000.0
    assert stop.hold_s == pytest.approx(5000.0 - stop.charge_start_s - stop.charge_s)
    assert last.depart_s == 5000.0
    bad = evaluate(ctx, req, [0, 1, 2], {}, departures={1: 100.0})
    assert bad.reason.startswith("bad departure position 1")
    free = evaluate(ctx, req, [0, 1, 2], {1: 1.0}, departures={0: 30.0})
    t2 = free.flights[1].depart_s
    air = MemoryAirspaceCalendar.for_network(net)
    air.book("other", [(net.segment_index(2, 1), t2 + 10.0, t2 + 60.0)])  # head-on on L1-L2
    met = evaluate(Context(net, m200, airspace=air), req, [0, 1, 2], {1: 1.0}, departures={0: 30.0})
    assert met.reason.startswith("airspace: L1->L2")
    assert "booked flight other" in met.reason


def test_optimal_waits_on_the_ground_for_a_head_on_flight(m200) -> None:
    net = line_network(1500.0, n=2)
    ctx = Context(net, m200)
    k, back = net.segment_index(0, 1), net.segment_index(1, 0)
    d = duration(ctx, k)
    air = MemoryAirspaceCalendar.for_network(net)
    air.book("other", [(back, 50.0, 50.0 + d)])
    plan = OptimalPlanner().plan(
        Context(net, m200, airspace=air), Request("r", "L0", "L1", 0.0, 0.5)
    )
    assert plan.delivered
    assert plan.proven_optimal
    # the opposite leg occupies [50, 50 + d]: take off h after it leaves the corridor
    assert plan.flights[0].depart_s == pytest.approx(50.0 + d + H)
    assert plan.delivery_time_s == pytest.approx(50.0 + d + H + d)


def test_optimal_flies_around_a_busy_crossing_or_waits(xnet, m200) -> None:
    ctx = Context(xnet, m200)
    we, sn = seg(xnet, "W", "E"), seg(xnet, "S", "N")
    d_we, d_sn = duration(ctx, we), duration(ctx, sn)
    air = MemoryAirspaceCalendar.for_network(xnet)
    # a stream of W->E flights every 2h + 1 s keeps the centre busy for a while
    for i in range(40):
        t = i * (2 * H + 1.0)
        air.book(f"b{i}", [(we, t, t + d_we)])
    plan = OptimalPlanner().plan(
        Context(xnet, m200, airspace=air), Request("r", "S", "N", 0.0, 0.5)
    )
    assert plan.delivered
    assert plan.proven_optimal
    assert fleet_conflicts_with(air, xnet, plan) == []
    # the direct leg would pass the centre inside the stream; the plan is not slower than
    # flying around by the sides with a stop-free walk S->E->N or S->W->N if that is faster
    direct_wait = 40 * (2 * H + 1.0) + d_we / 2 - d_sn / 2 + H
    assert plan.delivery_time_s <= direct_wait + d_sn + 1e-6


def fleet_conflicts_with(air: MemoryAirspaceCalendar, net: Network, plan) -> list:
    found = []
    for f in plan.flights:
        k = net.segment_index(net.index(f.origin), net.index(f.target))
        found += leg_conflicts(air, k, f.depart_s, f.arrive_s)
    return found


def test_a_changing_wind_is_waited_out_on_the_ground(m200) -> None:
    """A wind the drone cannot fly against blows until 600 s; the exact plan waits for calm."""
    net = line_network(3000.0, n=2)
    storm = WindSeries((0.0, 600.0), (40.0, 0.0), (0.0, 0.0))  # 40 m/s from the north
    req = Request("r", "L0", "L1", 0.0, 0.5)  # flying north, into the wind
    plan = OptimalPlanner().plan(Context(net, m200, storm), req)
    assert plan.delivered
    assert plan.proven_optimal
    assert plan.flights[0].depart_s == pytest.approx(600.0)
    calm = OptimalPlanner().plan(Context(net, m200, ConstantWind(0.0, 0.0)), req)
    assert plan.delivery_time_s == pytest.approx(600.0 + calm.delivery_time_s)


def test_without_bookings_the_search_matches_the_compiled_engine(sydney, m200) -> None:
    from skyroute.model.pads import add_background_traffic
    from skyroute.planners._airspace_search import AirspaceSearch

    net = sydney.scaled(30)
    for seed in range(12):
        rng = np.random.default_rng(seed)
        cal = MemoryPadCalendar.for_network(net.pads)
        add_background_traffic(cal, seed=seed, utilisation=0.5, horizon_s=(0.0, 86400.0))
        wind = ConstantWind(float(rng.uniform(0, 10)), float(rng.uniform(0, 360)))
        a, b = (int(v) for v in rng.choice(np.flatnonzero(net.pads > 0), 2, replace=False))
        req = Request(f"r{seed}", net.ids[a], net.ids[b], float(rng.uniform(0, 7200)), 0.5)
        for charging in ("full", "partial"):
            ctx = Context(net, m200, wind, cal)
            ref = OptimalPlanner(charging=charging).plan(ctx, req)
            goal = AirspaceSearch(ctx, req, a, b, charging).run()
            got = math.inf if goal is None else goal.t0 - req.release_s
            assert got == pytest.approx(ref.delivery_time_s, abs=1e-6), (seed, charging)


def test_deconflicted_seed_planner_keeps_its_route_and_stops(sydney, m200) -> None:
    net = sydney.scaled(20)
    ctx = Context(net, m200, ConstantWind(6.0, 45.0))
    req = Request("r", "S01", "S20", 0.0, 0.5)
    free = get_planner("dijkstra").plan(ctx, req)
    air = MemoryAirspaceCalendar.for_network(net)
    f = free.flights[0]
    k = net.segment_index(net.index(f.target), net.index(f.origin))
    air.book("other", [(k, f.depart_s + 1.0, f.arrive_s + 1.0)])  # head-on on the first leg
    busy = ctx.with_calendar(ctx.pads, air)
    plan = Deconflicted(get_planner("dijkstra")).plan(busy, req)
    assert plan.delivered
    assert plan.route == free.route
    assert [s.station for s in plan.stops] == [s.station for s in free.stops]
    assert plan.ground_delay_s > 0
    assert fleet_conflicts_with(air, net, plan) == []
    plain = get_planner("dijkstra").plan(busy, req)
    assert plain.reason.startswith("airspace:")


@pytest.mark.parametrize("scale", [10.0, 30.0])
def test_deconflicted_fleets_never_meet(sydney, m200, scale) -> None:
    net = sydney.scaled(scale)
    reqs = generate_requests(net, m200, 80, 5, requests_per_day=400.0)
    names = ("optimal", "los", "dijkstra", "exhaustive")
    planners = {n: get_planner(n) for n in names}
    wind = ConstantWind(6.0, 45.0)
    free = simulate(net, m200, wind, reqs, planners, background=Background(0.2, 1))
    held = simulate(net, m200, wind, reqs, planners, background=Background(0.2, 1), headway_s=H)
    assert sum(len(fleet_conflicts(p, net, H)) for p in free.values()) > 0
    for name in names:
        assert fleet_conflicts(held[name], net, H) == [], name
        assert [p.delivered for p in held[name]] == [p.delivered for p in free[name]], name
