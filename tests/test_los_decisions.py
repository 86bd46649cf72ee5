"""LOS decisions on hand-made networks: each case changes the route or the reason if one step
of Algorithm 1 is wrong (stops carried into the look-ahead, the take-off and landing in the
reach test, the charge level it assumes, skipping a neighbour that cannot be used)."""

from __future__ import annotations

import dataclasses
import math

import pytest
from conftest import line_network
from conftest import points_network as _network

from skyroute.model.charging import ExponentialCharging
from skyroute.model.evaluate import Context
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar
from skyroute.model.pricing import price_segments
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, WindSeries
from skyroute.planners import get_planner


def _cruise_j_per_m(drone) -> float:
    return float(price_segments(drone, [1000.0], [math.pi / 2], [0.0], 0.0, 0.0, 0.0)
                 .energy_j[0]) / 1000.0


def _stops(plan) -> list[str]:
    return [s.station for s in plan.stops]


@pytest.mark.parametrize("wind", [ConstantWind(), WindSeries((0.0,), (0.0,), (0.0,))])
def test_after_a_stop_the_rest_is_flown_through(m100, wind) -> None:
    # 3 km legs: three in a row break the reserve, two from a full battery do not
    net = line_network(3000.0, n=4)
    req = Request("r", "L0", "L3", 0.0, 0.0)
    plan = get_planner("los").plan(Context(net, m100, wind), req)
    assert plan.delivered
    assert plan.route == ("L0", "L1", "L2", "L3")
    assert _stops(plan) == ["L1"]


def test_the_shortest_path_through_station_zero_is_tried(m100) -> None:
    # station index 0 is the middle of the line, the next hop from the source
    net = _network([(0.0, 3000.0), (0.0, 0.0), (0.0, 6000.0)], 4500.0)
    plan = get_planner("los").plan(Context(net, m100), Request("r", "A1", "A2", 0.0, 0.0))
    assert plan.route == ("A1", "A0", "A2")
    assert _stops(plan) == []


def test_reach_counts_take_off_and_landing(m100) -> None:
    # the first hop is reachable on cruise plus one of take-off or landing, not both
    e = m100.usable_j - m100.takeoff_j - m100.landing_j / 2.0
    net = line_network(e / _cruise_j_per_m(m100), n=3)
    req = Request("r", "L0", "L2", 0.0, 0.0)
    plan = get_planner("los").plan(Context(net, m100), req)
    assert (plan.request, plan.planner, plan.status) == (req, "los", "unsuccessful")
    assert plan.reason == "no route: no unvisited neighbour of L0 is reachable on the battery"


def test_reach_assumes_a_full_battery_at_the_source_and_full_soc_after_a_stop(m100) -> None:
    # Charging to "full" reaches 0.9. A 75 %-of-capacity hop is reachable from the source
    # (arrives at 0.25 >= the 0.2 reserve) but not from a stop (0.9 - 0.75 < 0.2).
    drone = dataclasses.replace(m100, charging=ExponentialCharging(tau_s=1000.0, full_soc=0.9))
    e = 0.75 * drone.capacity_j - drone.takeoff_j - drone.landing_j
    net = line_network(e / _cruise_j_per_m(drone), n=4)
    plan = get_planner("los").plan(Context(net, drone), Request("r", "L0", "L3", 0.0, 0.0))
    assert plan.reason == "no route: no unvisited neighbour of L1 is reachable on the battery"


def _fork(m100, ctx_kwargs=None, drone=None, cal_busy=False):
    # the source has two neighbours: A1 to the north (lower index) and A2 to the east, on the
    # way to A4; three 3 km legs in a row break the reserve
    net = _network([(0.0, 0.0), (0.0, 3000.0), (3000.0, 0.0), (6000.0, 0.0), (9000.0, 0.0)],
                   4500.0)
    cal = MemoryPadCalendar.for_network(net.pads)
    if cal_busy:
        cal.reserve(1, 0, 0.0, 1e6)
    ctx = Context(net, drone or m100, calendar=cal, **(ctx_kwargs or {}))
    return get_planner("los").plan(ctx, Request("r", "A0", "A4", 0.0, 0.0))


def test_a_neighbour_the_wind_closes_is_skipped_not_the_end(m100) -> None:
    # a north wind the airspeed limit cannot fly into closes A0 -> A1
    drone = dataclasses.replace(m100, max_airspeed_mps=15.0)
    plan = _fork(m100, {"wind": ConstantWind(8.0, 0.0)}, drone=drone)
    assert plan.delivered
    assert plan.route[:2] == ("A0", "A2")
    assert "A2" in _stops(plan)


def test_a_neighbour_whose_stop_is_impossible_is_skipped_not_the_end(m100) -> None:
    # A1's pad is busy for days: hovering there for it would drain the battery
    plan = _fork(m100, {"hover_while_waiting": True}, cal_busy=True)
    assert plan.delivered
    assert plan.route[:2] == ("A0", "A2")
    assert "A2" in _stops(plan)


@pytest.mark.parametrize("hover", [False, True])
def test_the_next_hop_is_scored_at_the_real_departure_time(m100, hover) -> None:
    # From L1 (after a stop) LOS chooses between A (on the shortest path, its pad free when
    # the drone really gets there) and B (a little longer, free). A's pad is busy just before
    # and some time after the real arrival: a departure from L1 computed too early (the
    # release time or the payload dropped) or too late (the stop priced at another station)
    # makes the drone wait at A, and B then scores better. With ``hover`` the drone also waits
    # 100 s at L1, hovering with its payload, which lengthens that charge.
    net = _network([(0.0, 0.0), (0.0, 3500.0), (0.0, 7000.0), (1200.0, 7000.0),
                    (0.0, 10500.0)], 3750.0)
    req = Request("r", "A0", "A4", 1000.0, 0.5)
    from skyroute.model.evaluate import evaluate, make_stop

    free = Context(net, m100)
    leg = evaluate(free, Request("p", "A0", "A1", 1000.0, 0.5), [0, 1]).flights[0]
    cal = MemoryPadCalendar.for_network(net.pads)
    if hover:
        cal.reserve(1, 0, 0.0, leg.arrive_s + 100.0)
    at_l1 = Context(net, m100, calendar=cal.copy(), hover_while_waiting=hover)
    stop = make_stop(at_l1, 1, leg.arrive_s, leg.soc_after, 1.0, m100.empty_mass_kg + 0.5)
    assert stop.wait_s == (100.0 if hover else 0.0)
    depart_l1 = stop.depart_s
    k = net.segment_index(1, 2)
    tt, e, _, _ = free.segment(0.5, depart_l1, k)
    arrive_a = depart_l1 + tt
    charge_a = m100.charging.charge_time_s(
        1.0 - (e + m100.takeoff_j + m100.landing_j) / m100.capacity_j, 1.0)
    cal.reserve(0, 0, 1300.0, 20_000.0)  # the source's pad: no stop is made there
    cal.reserve(2, 0, arrive_a - 400.0, arrive_a - 10.0)
    cal.reserve(2, 0, arrive_a + charge_a + 50.0, arrive_a + charge_a + 50_000.0)
    plan = get_planner("los").plan(Context(net, m100, calendar=cal, hover_while_waiting=hover),
                                   req)
    assert plan.route == ("A0", "A1", "A2", "A4")
    assert plan.stops[1].wait_s == 0.0
    # without A's reservations the choice is the same; with A blocked all the time, it is B
    assert get_planner("los").plan(Context(net, m100), req).route == ("A0", "A1", "A2", "A4")
    blocked = MemoryPadCalendar.for_network(net.pads)
    blocked.reserve(2, 0, 0.0, 50_000.0)
    assert get_planner("los").plan(Context(net, m100, calendar=blocked), req).route == (
        "A0", "A1", "A3", "A4")


def _scaled_fork(scale: float) -> Network:
    # A0 has two neighbours 1 km away: A1 on the way to A4 (2 km from it in a straight line,
    # through A3) and A2 to the side (sqrt(10) km from A4); flown at `scale`
    return _network([(0.0, 0.0), (0.0, 1000.0), (1000.0, 0.0), (0.0, 2000.0), (0.0, 3000.0)],
                    1100.0).scaled(scale)


@pytest.mark.parametrize("scale", [1.0, 5.0, 50.0])
def test_time_to_go_is_the_scaled_straight_line_over_the_cruise_speed(m100, scale) -> None:
    from skyroute.planners.los import LosPlanner

    ctx = Context(_scaled_fork(scale), m100)
    req = Request("r", "A0", "A4", 0.0, 0.0)
    ett = LosPlanner().time_to_go_s(ctx, req, 2, 4, 0.0)
    assert ett == pytest.approx(math.hypot(1000.0, 3000.0) * scale / 10.0, rel=1e-6)
    assert LosPlanner().time_to_go_s(ctx, req, 1, 4, 0.0) == pytest.approx(200.0 * scale,
                                                                          rel=1e-6)


def test_the_time_to_go_term_is_flown_at_the_distance_scale(m100) -> None:
    # At scale 5 both hops from A0 take 500 s and the same recharge; A1's pad is busy until
    # 800 s, a 300 s wait. Scores: A1 500 + rt + 300 + 1000 (10 km to go at 10 m/s), A2
    # 500 + rt + 0 + 1581: A1 wins. Had the time to go been the unscaled distance (200 s and
    # 316 s), A2 would win and strand the drone (A2's only neighbour is A0).
    net = _scaled_fork(5.0)
    cal = MemoryPadCalendar.for_network(net.pads)
    cal.reserve(1, 0, 0.0, 800.0)
    plan = get_planner("los").plan(Context(net, m100, calendar=cal),
                                   Request("r", "A0", "A4", 0.0, 0.0))
    assert plan.delivered, plan.reason
    assert plan.route == ("A0", "A1", "A3", "A4")
    assert _stops(plan) == ["A1", "A3"]
    assert plan.stops[0].wait_s == pytest.approx(300.0)
