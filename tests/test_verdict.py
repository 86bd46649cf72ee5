"""The verdict's own rules on hand-made cases: the literal top-k, Algorithm 1 as printed with
its cycle guard, Figure 3(c)'s isolated pair, the presets and the recharging-regime criterion."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import points_network as _network

from skyroute.model.evaluate import Context
from skyroute.model.network import Network
from skyroute.model.plan import Flight, Plan
from skyroute.model.pricing import price_segments
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind
from skyroute.planners import get_planner
from skyroute.simulation.experiment import preset_config
from skyroute.simulation.pairs import isolated_pairs, pick_pair
from skyroute.simulation.regime import scale_demand


def _reach_m(drone) -> float:
    """Metres one battery flies from take-off to landing in still air, level, empty."""
    per_m = float(price_segments(drone, [1000.0], [0.0], [0.0], 0.0, 0.0, 0.0).energy_j[0]) / 1e3
    return (drone.usable_j - drone.takeoff_j - drone.landing_j) / per_m


# --- the literal top-k ---------------------------------------------------------------------


def _detour_network(drone) -> Network:
    # A0 -> A2 directly is the shortest path but longer than one battery flies; the detour
    # through A1 has two legs of 0.76 of a battery's reach each.
    r = _reach_m(drone)
    return _network([(0.0, 0.0), (0.75 * r, 0.1 * r), (1.5 * r, 0.0)], 2.0 * r)


def test_literal_k1_counts_the_unflyable_shortest_path_as_unsuccessful(m100) -> None:
    ctx = Context(_detour_network(m100), m100)
    req = Request("r", "A0", "A2", 0.0, 0.0)
    literal = get_planner("exhaustive", k=1, literal=True).plan(ctx, req)
    assert literal.status == "unsuccessful"
    assert "none of the 1 shortest paths can be flown" in literal.reason


def test_literal_k2_reaches_the_detour_and_the_pruned_k1_finds_it_at_once(m100) -> None:
    ctx = Context(_detour_network(m100), m100)
    req = Request("r", "A0", "A2", 0.0, 0.0)
    literal = get_planner("exhaustive", k=2, literal=True).plan(ctx, req)
    pruned = get_planner("exhaustive", k=1).plan(ctx, req)
    assert literal.route == pruned.route == ("A0", "A1", "A2")
    assert [s.station for s in pruned.stops] == ["A1"]


def test_literal_and_pruned_agree_where_every_segment_is_flyable(m100) -> None:
    r = _reach_m(m100)
    net = _network([(0.0, 0.0), (0.3 * r, 0.05 * r), (0.6 * r, 0.0)], r)
    ctx = Context(net, m100)
    req = Request("r", "A0", "A2", 0.0, 0.0)
    a = get_planner("exhaustive", k=1, literal=True).plan(ctx, req)
    b = get_planner("exhaustive", k=1).plan(ctx, req)
    assert a.route == b.route == ("A0", "A2")


# --- Algorithm 1 as printed ----------------------------------------------------------------


def _cycling_network(drone) -> Network:
    # A1 sits 300 m beside the source, a little closer to the destination A3. Recharging
    # costs far more time per metre than flying, so from A0 the short hop to A1 scores
    # best, and from A1 the short hop back to A0 does: the printed walk cycles. A2 is the
    # way forward (0.8 of a battery's reach from A0 and from A3).
    r = _reach_m(drone)
    return _network([(0.0, 0.0), (50.0, 300.0), (0.8 * r, 0.0), (1.6 * r, 0.0)], 1.0 * r)


def test_los_literal_cycle_is_stopped_by_the_guard(m100) -> None:
    ctx = Context(_cycling_network(m100), m100)
    plan = get_planner("los_literal").plan(ctx, Request("r", "A0", "A3", 0.0, 0.0))
    assert plan.status == "unsuccessful"
    assert plan.reason == "cycle: the walk A0 -> A1 -> A0 would fly A0 -> A1 a second time"


def test_los_with_the_no_revisit_rule_escapes_the_same_cycle(m100) -> None:
    ctx = Context(_cycling_network(m100), m100)
    plan = get_planner("los").plan(ctx, Request("r", "A0", "A3", 0.0, 0.0))
    assert plan.delivered
    assert plan.route == ("A0", "A1", "A2", "A3")


def test_los_literal_equals_los_when_no_node_is_revisited(m100) -> None:
    r = _reach_m(m100)
    net = _network([(0.0, 0.0), (0.6 * r, 0.0), (1.2 * r, 0.0)], 0.7 * r)
    ctx = Context(net, m100)
    req = Request("r", "A0", "A2", 0.0, 0.0)
    a = get_planner("los_literal").plan(ctx, req)
    b = get_planner("los").plan(ctx, req)
    assert a.route == b.route == ("A0", "A1", "A2")
    assert a.delivery_time_s == b.delivery_time_s


# --- Figure 3(c)'s isolated pair -----------------------------------------------------------


def _plan(rid: str, planner: str, route: tuple[str, ...], km: float, winds: list[float],
          energy_j: float = 1000.0, stops: int = 0) -> Plan:
    per = km * 1000.0 / len(winds)
    legs = tuple(
        Flight(route[min(i, len(route) - 2)], route[min(i + 1, len(route) - 1)], 0.0, 1.0, per,
               1.0, 1.0, 0.9, w)
        for i, w in enumerate(winds)
    )
    if stops:
        from skyroute.model.plan import Stop

        stop = Stop(station=route[1], arrive_s=1.0, wait_s=0.0, charge_s=1.0, depart_s=2.0,
                    pad=0, soc_before=0.5, soc_after=1.0)
        legs = (legs[0], *(stop for _ in range(stops)), *legs[1:])
    req = Request(rid, route[0], route[-1], 0.0, 0.5)
    return Plan(req, planner, "delivered", "", legs, route, 3600.0, energy_j)


def test_pair_needs_same_stops_similar_length_and_a_wind_gap() -> None:
    a, b = ("S", "X", "D"), ("S", "Y", "D")
    plans = {
        "p": [
            _plan("q1", "p", a, 10.0, [0.0, 0.0]),
            _plan("q2", "p", a, 10.0, [0.0, 10.0]),
            _plan("q3", "p", a, 10.0, [0.0, 0.0]),
            _plan("q4", "p", a, 10.0, [0.0, 0.0], stops=1),
        ],
        "r": [
            _plan("q1", "r", b, 10.2, [2.0, 4.0]),             # wind gap 3 < 5
            _plan("q2", "r", b, 10.3, [150.0, 170.0], 2000.0),  # gap 155: the pick
            _plan("q3", "r", b, 11.0, [180.0, 180.0]),          # 9 % longer
            _plan("q4", "r", b, 10.0, [180.0, 180.0]),          # one stop fewer
        ],
    }
    pairs = isolated_pairs(plans)
    assert [(p.head.request.id, p.head.planner, p.tail.planner) for p in pairs] == [
        ("q2", "r", "p")
    ]
    best = pick_pair(pairs)
    assert best is not None
    assert best.wind_gap_deg == pytest.approx(155.0)
    assert best.head_costs_more


def test_no_isolated_pair_when_routes_only_differ_in_length() -> None:
    a, b = ("S", "X", "D"), ("S", "Y", "D")
    plans = {
        "p": [_plan("q1", "p", a, 10.0, [0.0, 0.0])],
        "r": [_plan("q1", "r", b, 12.0, [180.0, 180.0])],
    }
    assert isolated_pairs(plans) == []
    assert pick_pair([]) is None


# --- presets and the recharging criterion ----------------------------------------------------


def test_paper_x50_is_the_scale_alone() -> None:
    paper, x50 = preset_config("paper"), preset_config("paper-x50")
    assert x50.distance_scale == 50.0
    assert x50.reserve_pct == paper.reserve_pct == 0.0
    assert not x50.recharging
    assert x50.k_check == ()
    assert x50.wind_check_model is None


def test_paper_runs_two_regimes_with_the_checks_and_a_north_wind() -> None:
    paper = preset_config("paper")
    assert paper.distance_scale == 10.0
    assert paper.recharging
    assert paper.recharging_scale is None
    assert paper.requests == 2000
    assert paper.k_check == (1, 10, 100)
    assert paper.wind_from_deg == 0.0
    assert paper.wind_check_model is not None
    assert Path(paper.wind_check_model).is_file()


def test_scale_demand_counts_pairs_by_hand(m100) -> None:
    # three stations on a line 1 km apart (4 ordered pairs of 1 km, 2 of 2 km); at `scale`
    # a 2 km pair's cruise, take-off and landing use exactly one battery (capacity)
    net = _network([(0.0, 0.0), (1000.0, 0.0), (2000.0, 0.0)], 1500.0)
    per_m = float(price_segments(m100, [1000.0], [0.0], [0.0], 0.0, 0.0, 0.0).energy_j[0]) / 1e3
    scale = (m100.capacity_j - m100.takeoff_j - m100.landing_j) / per_m / 2000.0
    d = scale_demand(net, m100, ConstantWind(), (0.0,), scale)
    assert d.farthest_km == pytest.approx(2.0 * scale, rel=1e-6)
    assert d.above_share == 0.0
    # at 2.2 x that scale the 2 km pairs need 2.2 - 1.2 (take-off + landing) / capacity
    # batteries (above 1.9), the 1 km pairs about 1.1 (below)
    d = scale_demand(net, m100, ConstantWind(), (0.0,), 2.2 * scale)
    assert d.above_share == pytest.approx(2 / 6)
    km = np.array([1.0] * 4 + [2.0] * 2) * 2.2 * scale
    assert d.first_groups_share == pytest.approx(float(np.mean(km <= 30.0)))


# --- the k claim, the qualifier and the wind curve ------------------------------------------


def test_k_claim_confirmed_only_when_a_smaller_k_delivers_fewer() -> None:
    from skyroute.simulation.checks import KOutcome
    from skyroute.simulation.claims_extra import claim_k

    rows = [KOutcome(1, True, 10, 7, 1.0), KOutcome(100, True, 10, 10, 0.9),
            KOutcome(1, False, 10, 10, 1.0), KOutcome(100, False, 10, 10, 0.9)]
    assert claim_k(rows, literal=True).verdict == "confirmed"
    assert claim_k(rows, literal=False).verdict == "contradicted"
    assert claim_k(rows[:1], literal=True).verdict == "not checked"


def test_qualifier_words() -> None:
    from skyroute.simulation.verdicts import qualifier

    assert qualifier("confirmed", "contradicted") == (
        "holds only where a trip needs at most about one battery")
    assert qualifier("contradicted", "confirmed") == "holds only where trips need recharging"
    assert qualifier("confirmed", "confirmed") == "holds in both regimes"
    assert qualifier("contradicted", "contradicted") == "holds in neither regime"
    assert qualifier("not checked", "not checked") == "not checked"


def test_liu_wind_curve_uses_the_seeds_relative_wind(m200) -> None:
    from skyroute.simulation.checks import liu_wind_power

    # a 1 km leg heading east: tailwind is the wind from the west (compass 270), headwind
    # from the east (90), crosswind from the north (0)
    direct = [
        float(price_segments(m200, [1000.0], [0.0], [0.0], 0.0, 6.0, f).energy_j[0])
        for f in (270.0, 0.0, 90.0)
    ]
    assert liu_wind_power(m200, 6.0, 0.0, (0.0, 90.0, 180.0)) == pytest.approx(direct)


def test_los_literal_says_no_route_when_no_path_reaches_the_destination(m100) -> None:
    # two pairs of stations 20 km apart: the walk would shuttle A0 -> A1 -> A0 until the guard
    net = _network([(0.0, 0.0), (300.0, 0.0), (20000.0, 0.0), (20300.0, 0.0)], 500.0)
    plan = get_planner("los_literal").plan(Context(net, m100), Request("r", "A0", "A3", 0.0, 0.0))
    assert plan.status == "unsuccessful"
    assert plan.reason == "no route: no path links A0 to A3"
