"""The one evaluator on hand-computed cases."""

from __future__ import annotations

import math

import pytest
from conftest import line_network

from skyroute.model.evaluate import Context, evaluate
from skyroute.model.pads import MemoryPadCalendar
from skyroute.model.pricing import price_segments
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind


def _segment_energy(drone, length, payload, heading=math.pi / 2, speed=0.0, frm=0.0):
    return float(price_segments(drone, [length], [heading], [0.0], payload, speed, frm).energy_j[0])


def test_fly_through_and_stop_costs(m100) -> None:
    net = line_network(2000.0, n=3)
    ctx = Context(net, m100)
    req = Request("r", "L0", "L2", 100.0, 0.5)
    e_seg = _segment_energy(m100, 2000.0, 0.5)
    through = evaluate(ctx, req, [0, 1, 2])
    assert through.delivered
    assert through.energy_j == pytest.approx(2 * e_seg + m100.takeoff_j + m100.landing_j)
    assert through.delivery_time_s == pytest.approx(400.0)  # 4 km at 10 m/s ground speed
    stopped = evaluate(ctx, req, [0, 1, 2], {1: 1.0})
    soc_at_stop = 1.0 - (e_seg + m100.takeoff_j + m100.landing_j) / m100.capacity_j
    charge = (1.0 - soc_at_stop) * 2400.0
    assert stopped.delivery_time_s == pytest.approx(400.0 + charge)
    assert stopped.energy_j == pytest.approx(2 * e_seg + 2 * (m100.takeoff_j + m100.landing_j))
    assert [type(leg).__name__ for leg in stopped.legs] == ["Flight", "Stop", "Flight"]
    assert stopped.stops[0].soc_after == 1.0


def test_reserve_is_enforced(m100) -> None:
    # 6 km legs: two of them without a stop exceed the usable 80 % of 129.96 Wh.
    net = line_network(6000.0, n=3)
    ctx = Context(net, m100)
    req = Request("r", "L0", "L2", 0.0, 0.5)
    plan = evaluate(ctx, req, [0, 1, 2])
    assert not plan.delivered
    assert plan.reason.startswith("battery depletion: L1->L2")
    assert math.isinf(plan.delivery_time_s)
    assert evaluate(ctx, req, [0, 1, 2], {1: 1.0}).delivered


def test_busy_pad_wait(m100) -> None:
    net = line_network(6000.0, n=3)
    cal = MemoryPadCalendar.for_network(net.pads)
    cal.reserve(1, 0, 0.0, 5000.0)
    ctx = Context(net, m100, calendar=cal)
    plan = evaluate(ctx, Request("r", "L0", "L2", 0.0, 0.0), [0, 1, 2], {1: 1.0})
    stop = plan.stops[0]
    assert stop.arrive_s == pytest.approx(600.0)
    assert stop.wait_s == pytest.approx(4400.0)
    assert stop.depart_s == pytest.approx(5000.0 + stop.charge_s)


def test_hover_wait_drains_the_battery(m100) -> None:
    net = line_network(3000.0, n=3)
    cal = MemoryPadCalendar.for_network(net.pads)
    cal.reserve(1, 0, 0.0, 400.0)
    landed = evaluate(
        Context(net, m100, calendar=cal), Request("r", "L0", "L2", 0.0, 0.0), [0, 1, 2], {1: 1.0}
    )
    hover = evaluate(
        Context(net, m100, calendar=cal, hover_while_waiting=True),
        Request("r", "L0", "L2", 0.0, 0.0),
        [0, 1, 2],
        {1: 1.0},
    )
    wait = landed.stops[0].wait_s
    assert wait == pytest.approx(100.0)
    hover_j = float(m100.energy_model.hover_power_w(m100.empty_mass_kg)) * wait
    assert hover.stops[0].wait_energy_j == pytest.approx(hover_j)
    assert hover.energy_j == pytest.approx(landed.energy_j + hover_j)
    assert hover.stops[0].charge_s == pytest.approx(
        landed.stops[0].charge_s + hover_j / m100.capacity_j * 2400.0
    )


def test_wind_at_departure_time_is_used(m100) -> None:
    from skyroute.model.wind import WindSeries

    net = line_network(2000.0, n=3)
    calm_then_gale = WindSeries((0.0, 150.0), (0.0, 10.0), (0.0, 0.0))
    plan = evaluate(
        Context(net, m100, calm_then_gale), Request("r", "L0", "L2", 0.0, 0.0), [0, 1, 2]
    )
    first, second = plan.flights
    assert first.energy_j == pytest.approx(_segment_energy(m100, 2000.0, 0.0) + m100.takeoff_j)
    assert second.energy_j == pytest.approx(
        _segment_energy(m100, 2000.0, 0.0, speed=10.0, frm=0.0) + m100.landing_j
    )
    assert second.relative_wind_deg == pytest.approx(180.0)


def test_no_segment_and_no_pad(m100) -> None:
    net = line_network(2000.0, n=3)
    ctx = Context(net, m100)
    assert evaluate(ctx, Request("r", "L0", "L2", 0.0, 0.0), [0, 2]).reason.startswith("no segment")
    net0 = line_network(2000.0, n=3, pads=0)
    plan = evaluate(Context(net0, m100), Request("r", "L0", "L2", 0.0, 0.0), [0, 1, 2], {1: 1.0})
    assert plan.reason.startswith("no pad")


def test_totals_from_legs(sydney, m200) -> None:
    net = sydney.scaled(20)
    ctx = Context(net, m200, ConstantWind(6.0, 200.0))
    route = [net.index(s) for s in ("S01", "S04", "S05", "S09", "S14")]
    plan = evaluate(ctx, Request("r", "S01", "S14", 50.0, 0.5), route, {2: 1.0})
    assert plan.delivered
    assert plan.energy_j == pytest.approx(sum(f.energy_j for f in plan.flights))
    assert plan.arrival_s == pytest.approx(plan.flights[-1].arrive_s)
    # legs chain in time
    t = 50.0
    for leg in plan.legs:
        start = leg.depart_s if leg.kind == "flight" else leg.arrive_s
        assert start == pytest.approx(t)
        t = leg.arrive_s if leg.kind == "flight" else leg.depart_s


# --- every field of the plans, and the caches (each pins mutants that survived) -------------


def test_delivered_plan_fields_and_legs(m100) -> None:
    from skyroute.model.plan import Flight

    net = line_network(2000.0, n=3)
    ctx = Context(net, m100)
    req = Request("r", "L0", "L2", 100.0, 0.5)
    plan = evaluate(ctx, req, [0, 1, 2], {1: 1.0})
    assert (plan.request, plan.planner, plan.status, plan.reason) == (req, "", "delivered", "")
    assert evaluate(ctx, req, [0, 1, 2], planner="p").planner == "p"
    assert plan.route == ("L0", "L1", "L2")
    first, stop, second = plan.legs
    assert isinstance(first, Flight)
    assert (first.origin, first.target, first.length_m, first.soc_before) == (
        "L0", "L1", pytest.approx(2000.0), 1.0)
    assert (second.origin, second.target, second.soc_before) == ("L1", "L2", 1.0)
    assert (stop.station, stop.pad, stop.soc_before, stop.soc_after) == (
        "L1", 0, first.soc_after, 1.0)
    assert stop.charge_start_s == stop.arrive_s == first.arrive_s


def test_a_stop_below_the_current_charge_is_a_touch_and_go(m100) -> None:
    from skyroute.model.plan import Stop

    net = line_network(2000.0, n=3)
    plan = evaluate(Context(net, m100), Request("r", "L0", "L2", 0.0, 0.0), [0, 1, 2], {1: 0.2})
    arrive = plan.flights[0].arrive_s
    soc = plan.flights[0].soc_after
    assert plan.stops[0] == Stop("L1", arrive, 0.0, 0.0, arrive, -1, soc, soc,
                                 charge_start_s=arrive)


def test_failed_plans_keep_request_planner_legs_and_route(m100) -> None:
    from skyroute.model.evaluate import unsuccessful

    net = line_network(6000.0, n=3)
    ctx = Context(net, m100)
    req = Request("r", "L0", "L2", 0.0, 0.5)
    plan = unsuccessful(req, "p", "why")
    assert (plan.request, plan.planner, plan.status, plan.reason, plan.legs, plan.route) == (
        req, "p", "unsuccessful", "why", (), ())
    depleted = evaluate(ctx, req, [0, 1, 2], planner="p")
    assert (depleted.request, depleted.planner, depleted.status) == (req, "p", "unsuccessful")
    assert depleted.route == ("L0", "L1", "L2")
    assert [(f.origin, f.target) for f in depleted.legs] == [("L0", "L1"), ("L1", "L2")]
    no_seg = evaluate(ctx, req, [0, 2], planner="p")
    assert (no_seg.request, no_seg.planner, no_seg.route) == (req, "p", ("L0", "L2"))
    assert no_seg.reason == "no segment: L0->L2 is not a line-of-sight segment"
    net0 = line_network(2000.0, n=3, pads=0)
    no_pad = evaluate(Context(net0, m100), req, [0, 1, 2], {1: 1.0}, planner="p")
    assert (no_pad.request, no_pad.planner, no_pad.route) == (req, "p", ("L0", "L1", "L2"))
    assert no_pad.reason == "no pad: station L1 has no recharging pad"
    assert len(no_pad.legs) == 1


def test_wind_failure_keeps_request_and_planner(m100) -> None:
    net = line_network(2000.0, n=3)
    # a crosswind stronger than the commanded airspeed
    ctx = Context(net, m100.with_speed("air", 8.0), ConstantWind(12.0, 90.0))
    req = Request("r", "L0", "L2", 0.0, 0.0)
    plan = evaluate(ctx, req, [0, 1, 2], planner="p")
    assert (plan.request, plan.planner, plan.status) == (req, "p", "unsuccessful")
    assert plan.reason == "wind: the commanded speed cannot be held on L0->L1"


@pytest.mark.parametrize("route", [[0, 1, 2, 3], [1, 2, 3], [0, 1, 2], [3]])
def test_a_route_must_run_from_source_to_destination(m100, route) -> None:
    net = line_network(2000.0, n=4)
    req = Request("r", "L1", "L3", 0.0, 0.0)
    plan = evaluate(Context(net, m100), req, route, planner="p")
    if route == [1, 2, 3]:
        assert plan.delivered
        return
    assert (plan.request, plan.planner, plan.status, plan.legs) == (req, "p", "unsuccessful", ())
    assert plan.reason == "no route: the route must run from source to destination"
    assert plan.route == tuple(f"L{i}" for i in route)


@pytest.mark.parametrize("pos", [0, 2, 3, -1])
def test_stops_only_at_intermediate_positions(m100, pos) -> None:
    net = line_network(2000.0, n=3)
    req = Request("r", "L0", "L2", 0.0, 0.0)
    plan = evaluate(Context(net, m100), req, [0, 1, 2], {pos: 1.0}, planner="p")
    assert (plan.request, plan.planner, plan.status, plan.legs) == (req, "p", "unsuccessful", ())
    assert plan.reason == (
        f"bad stop position {pos}: stops are made only at intermediate route positions")
    assert plan.route == ("L0", "L1", "L2")


def test_arriving_exactly_at_the_reserve_is_allowed(m100) -> None:
    import dataclasses

    net = line_network(2000.0, n=2)
    e = _segment_energy(m100, 2000.0, 0.0) + m100.takeoff_j + m100.landing_j
    # a battery whose usable part is exactly this leg
    drone = dataclasses.replace(m100, battery_wh=e / (1.0 - m100.reserve_fraction) / 3600.0)
    plan = evaluate(Context(net, drone), Request("r", "L0", "L1", 0.0, 0.0), [0, 1])
    assert plan.flights[0].soc_after == pytest.approx(drone.reserve_fraction, abs=1e-12)
    assert plan.delivered


def test_hovering_wait_uses_the_loaded_mass_and_reaches_a_fixed_point(m100) -> None:
    # Hovering lengthens the charge until it no longer fits the gap after the first busy
    # period, so the charge must move past the second one.
    net = line_network(3000.0, n=3)
    req = Request("r", "L0", "L2", 0.0, 0.5)
    landed = evaluate(Context(net, m100), req, [0, 1, 2], {1: 0.65})
    arrive, soc = landed.stops[0].arrive_s, landed.stops[0].soc_before
    hover_w = float(m100.energy_model.hover_power_w(m100.empty_mass_kg + 0.5))
    first_end = arrive + 10.0
    d0 = m100.charging.charge_time_s(soc, 0.65)
    d1 = m100.charging.charge_time_s(soc - hover_w * 10.0 / m100.capacity_j, 0.65)
    assert d1 > d0 + 2.0
    second = (first_end + (d0 + d1) / 2.0, first_end + (d0 + d1) / 2.0 + 5.0)
    cal = MemoryPadCalendar.for_network(net.pads)
    cal.reserve(1, 0, 0.0, first_end)
    cal.reserve(1, 0, *second)  # the gap fits d0, not d1
    ctx = Context(net, m100, calendar=cal, hover_while_waiting=True)
    stop = evaluate(ctx, req, [0, 1, 2], {1: 0.65}).stops[0]
    assert stop.charge_start_s == second[1]
    wait = stop.charge_start_s - arrive
    assert stop.wait_energy_j == pytest.approx(hover_w * wait)
    assert stop.charge_s == pytest.approx(
        m100.charging.charge_time_s(soc - hover_w * wait / m100.capacity_j, 0.65))


def test_a_hovering_wait_below_the_reserve_names_the_wait(m100) -> None:
    net = line_network(3000.0, n=3)
    cal = MemoryPadCalendar.for_network(net.pads)
    cal.reserve(1, 0, 0.0, 5000.0)
    ctx = Context(net, m100, calendar=cal, hover_while_waiting=True)
    plan = evaluate(ctx, Request("r", "L0", "L2", 0.0, 0.0), [0, 1, 2], {1: 1.0})
    assert plan.reason.startswith("battery depletion: hovering 4700 s for a pad at L1 drains")


def test_with_calendar_keeps_the_hover_policy_and_shares_the_prices(m100, monkeypatch) -> None:
    import skyroute.model.evaluate as ev

    calls = []
    real = ev.price_segments

    def counting(*args, **kwargs):
        calls.append(len(args[1]))
        return real(*args, **kwargs)

    monkeypatch.setattr(ev, "price_segments", counting)
    net = line_network(2000.0, n=40, range_factor=1.5)
    ctx = Context(net, m100, hover_while_waiting=True)
    other = ctx.with_calendar(MemoryPadCalendar.for_network(net.pads))
    assert other.hover_while_waiting is True
    ctx.segment(0.5, 0.0, 3)
    ctx.segment(0.5, 0.0, 3)  # a priced segment is not priced again
    other.segment(0.5, 0.0, 3)  # nor in a context sharing the cache
    assert calls == [1]
    full = ctx.prices(0.5, 0.0)
    assert ctx.prices(0.5, 0.0) is full
    assert ctx.cached_prices(0.5, 0.0) is full
    ctx.segment(0.5, 0.0, 5)  # whole-network prices exist: no single pricing
    assert calls == [1, net.n_segments]


def test_single_segment_pricing_switches_to_whole_network(m100) -> None:
    net = line_network(2000.0, n=20)
    ctx = Context(net, m100)
    for k in range(net.n_segments):
        ctx.segment(0.0, 0.0, k)
    assert ctx.cached_prices(0.0, 0.0) is not None


def test_cached_prices_follow_the_wind_state(m100) -> None:
    from skyroute.model.wind import WindSeries

    net = line_network(2000.0, n=3)
    ctx = Context(net, m100, WindSeries((0.0, 100.0), (0.0, 8.0), (0.0, 90.0)))
    late = ctx.prices(0.0, 200.0)
    assert ctx.cached_prices(0.0, 150.0) is late
    assert ctx.cached_prices(0.0, 50.0) is None


def test_assigning_the_wind_clears_prices_and_memo(m100) -> None:
    net = line_network(2000.0, n=3)
    ctx = Context(net, m100)
    calm = ctx.prices(0.0, 0.0)
    assert ctx.memo("k", lambda: 1) == 1
    ctx.wind = ConstantWind(8.0, 0.0)
    assert ctx.cached_prices(0.0, 0.0) is None
    assert ctx.memo("k", lambda: 2) == 2
    assert not (ctx.prices(0.0, 0.0).energy_j == calm.energy_j).all()


# --- core rules, each seen failing with its bug put back (docs/testing.md, "rules") ---------


def test_a_pad_wait_counts_in_the_delivery_time(m100) -> None:
    # 6 km legs at 10 m/s: 600 s each. L1's only pad is busy until 5000 s, so the drone lands
    # at 700 s, waits 4300 s, charges back to full (linear, 2400 s for a full charge) and
    # flies the last leg from 5000 s + charge.
    net = line_network(6000.0, n=3)
    cal = MemoryPadCalendar.for_network(net.pads)
    cal.reserve(1, 0, 0.0, 5000.0)
    req = Request("r", "L0", "L2", 100.0, 0.0)
    plan = evaluate(Context(net, m100, calendar=cal), req, [0, 1, 2], {1: 1.0})
    charge = (_segment_energy(m100, 6000.0, 0.0) + m100.takeoff_j + m100.landing_j) / (
        m100.capacity_j) * 2400.0
    assert plan.delivered
    assert plan.stops[0].wait_s == pytest.approx(4300.0)
    assert plan.flights[1].depart_s == pytest.approx(5000.0 + charge)
    assert plan.arrival_s == pytest.approx(5600.0 + charge)
    assert plan.delivery_time_s == pytest.approx(600.0 + 4300.0 + charge + 600.0)


@pytest.mark.parametrize(("below", "delivered"), [(1e-11, True), (1e-7, False)])
def test_the_reserve_check_has_a_rounding_slack_only(m100, below, delivered) -> None:
    # A battery whose usable part falls short of the leg by `below` of its capacity: an
    # arrival a rounding error under the reserve is accepted, one 1e-7 under it is not.
    import dataclasses

    net = line_network(2000.0, n=2)
    e = _segment_energy(m100, 2000.0, 0.0) + m100.takeoff_j + m100.landing_j
    usable = 1.0 - m100.reserve_fraction
    drone = dataclasses.replace(m100, battery_wh=e / (usable + below) / 3600.0)
    plan = evaluate(Context(net, drone), Request("r", "L0", "L1", 0.0, 0.0), [0, 1])
    assert plan.flights[0].soc_after == pytest.approx(m100.reserve_fraction - below, abs=1e-12)
    assert plan.flights[0].soc_after < m100.reserve_fraction
    assert plan.delivered is delivered
    if not delivered:
        assert plan.reason == ("battery depletion: L0->L1 arrives at SoC 0.200, below the "
                               "reserve 0.200")


def test_single_segment_prices_follow_the_wind_state(m100) -> None:
    # 40 stations: few segments asked for, so each is priced on its own. Calm until 100 s,
    # then a northerly of 8 m/s: the northbound L0->L1 priced after 100 s is a headwind leg
    # and must not reuse the calm price cached before.
    from skyroute.model.wind import WindSeries

    net = line_network(2000.0, n=40)
    ctx = Context(net, m100, WindSeries((0.0, 100.0), (0.0, 8.0), (0.0, 0.0)))
    k = net.segment_index(0, 1)
    calm = ctx.segment(0.0, 0.0, k)
    windy = ctx.segment(0.0, 200.0, k)
    assert ctx.cached_prices(0.0, 200.0) is None  # priced one segment at a time
    assert calm[1] == pytest.approx(_segment_energy(m100, 2000.0, 0.0))
    assert windy[1] == pytest.approx(_segment_energy(m100, 2000.0, 0.0, speed=8.0, frm=0.0))
    assert windy[1] > 1.1 * calm[1]
    assert windy[3] == pytest.approx(180.0)
    # and a later request's plan is priced under its own wind
    late = evaluate(ctx, Request("b", "L0", "L1", 200.0, 0.0), [0, 1])
    assert late.energy_j == pytest.approx(windy[1] + m100.takeoff_j + m100.landing_j)
