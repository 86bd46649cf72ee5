"""The seed's claim checks on constructed outcomes whose verdicts are known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skyroute.model.plan import Flight, Plan, Stop
from skyroute.model.request import Request
from skyroute.simulation.claims import (
    Outcomes,
    WindSample,
    below_each,
    claim_energy_bf_below_flagships,
    claim_energy_bf_low_counts,
    claim_exhaustive_fastest,
    claim_exhaustive_lowest_energy,
    claim_flagships_below_los,
    claim_flagships_identical,
    claim_los_faster_than_others,
    claim_optimal_fastest,
    claim_wind,
    fastest_of,
    low_counts_only,
    outcomes_from_plans,
    seed_claims,
    wind_extremes,
    wind_sample,
)

NAN = math.nan
SEED = ("los", "dijkstra", "floyd_warshall", "bellman_ford", "energy_bellman_ford", "exhaustive")


def outcomes(times: dict[str, list[float]], energy: dict[str, list[float]] | None = None,
             nodes: list[int] | None = None, routes: dict[str, list[tuple[str, ...]]] | None = None
             ) -> Outcomes:
    n = len(next(iter(times.values())))
    energy = energy or {k: [50.0] * n for k in times}
    routes = routes or {k: [("A", "B")] * n for k in times}
    return Outcomes(
        {k: np.array(v, dtype=float) for k, v in times.items()},
        {k: np.array(v, dtype=float) for k, v in energy.items()},
        np.array(nodes if nodes is not None else [1] * n, dtype=np.int64),
        routes,
    )


def test_verdict_rules() -> None:
    assert fastest_of({"a": 1.0, "b": 2.0}, "a")
    assert fastest_of({"a": 1.0, "b": 1.0}, "a")  # a tie is still the least
    assert not fastest_of({"a": 1.5, "b": 1.0}, "a")
    assert below_each({"a": 1.0, "b": 2.0, "c": 3.0}, "a")
    assert not below_each({"a": 1.0, "b": 1.0}, "a")  # strictly below
    assert not below_each({"a": 1.0}, "a")  # nobody to beat
    # faster at 1-2 nodes, slower from 3 on: the claim
    assert low_counts_only([(1, 1.0, 2.0), (2, 1.0, 2.0), (3, 3.0, 2.0), (4, 3.0, 2.0)])
    assert not low_counts_only([(1, 3.0, 2.0), (2, 1.0, 2.0)])  # the other way round
    assert not low_counts_only([(1, 1.0, 2.0), (2, 1.0, 2.0)])  # faster everywhere
    assert not low_counts_only([(1, 1.0, 2.0), (2, 3.0, 2.0), (3, 1.0, 2.0)])  # alternating
    assert low_counts_only([(0, 2.0, 2.0), (1, 1.0, 2.0), (2, 3.0, 2.0)])  # level bin set aside
    assert wind_extremes([1.0, 3.0, 2.0, 1.5])  # least tailwind, most quartering
    assert wind_extremes([2.0, 2.5, 3.0, 1.0])  # least headwind
    assert not wind_extremes([1.0, 2.0, 3.0, 4.0])  # rising to the headwind
    assert not wind_extremes([1.0, NAN, 3.0, 4.0])


def test_exhaustive_fastest_on_common_requests_only() -> None:
    # Request 2 is a disaster for exhaustive but LOS failed on it: it must not count.
    t = {k: [1.0, 1.0, 5.0] for k in SEED}
    t["exhaustive"] = [0.5, 0.5, 50.0]
    t["los"] = [0.8, 0.8, NAN]
    c = claim_exhaustive_fastest(outcomes(t))
    assert c.verdict == "confirmed"
    assert "2 requests" in c.evidence
    t["exhaustive"] = [0.9, 1.2, 0.1]
    assert claim_exhaustive_fastest(outcomes(t)).verdict == "contradicted"


def test_los_faster_than_every_other_method() -> None:
    t = {k: [1.0, 1.0] for k in SEED}
    t["los"] = [0.9, 0.9]
    t["exhaustive"] = [0.1, 0.1]  # exhaustive is set aside by this claim
    assert claim_los_faster_than_others(outcomes(t)).verdict == "confirmed"
    t["energy_bellman_ford"] = [0.8, 0.9]
    c = claim_los_faster_than_others(outcomes(t))
    assert c.verdict == "contradicted"
    assert "energy_bellman_ford 0.850 h" in c.evidence


def test_flagships_identical_needs_same_routes_and_times() -> None:
    t = {k: [1.0, NAN] for k in ("dijkstra", "floyd_warshall", "bellman_ford")}
    assert claim_flagships_identical(outcomes(t)).verdict == "confirmed"
    r = {k: [("A", "B"), ()] for k in t}
    r["bellman_ford"] = [("A", "C", "B"), ()]
    c = claim_flagships_identical(outcomes(t, routes=r))
    assert c.verdict == "contradicted"
    assert "1 of 2" in c.evidence


def test_energy_bf_per_node_bin() -> None:
    nodes = [0] * 10 + [1] * 10 + [3] * 10
    dij = [1.0] * 30
    ebf = [0.5] * 10 + [0.9] * 10 + [1.4] * 10
    c = claim_energy_bf_low_counts(outcomes({"energy_bellman_ford": ebf, "dijkstra": dij},
                                            nodes=nodes))
    assert c.verdict == "confirmed"
    assert "3 nodes: 1.400 vs 1.000 h (n=10)" in c.evidence
    # slower in every bin: contradicted
    c = claim_energy_bf_low_counts(outcomes({"energy_bellman_ford": [2.0] * 30, "dijkstra": dij},
                                            nodes=nodes))
    assert c.verdict == "contradicted"
    # a bin with fewer than 10 common requests does not count
    small = [0] * 10 + [1] * 10 + [3] * 9 + [1]
    c = claim_energy_bf_low_counts(outcomes({"energy_bellman_ford": ebf, "dijkstra": dij},
                                            nodes=small))
    assert c.verdict == "contradicted"  # only bins 0 and 1 remain, both faster
    assert "too few" in c.evidence


def test_energy_claims() -> None:
    t = {k: [1.0, 1.0] for k in SEED}
    e = {k: [60.0, 60.0] for k in SEED}
    e["los"] = [62.0, 62.0]
    e["energy_bellman_ford"] = [58.0, 58.0]
    e["exhaustive"] = [55.0, 55.0]
    o = outcomes(t, e)
    assert claim_flagships_below_los(o).verdict == "confirmed"
    assert claim_energy_bf_below_flagships(o).verdict == "confirmed"
    assert claim_exhaustive_lowest_energy(o).verdict == "confirmed"
    e["dijkstra"] = [63.0, 63.0]
    e["exhaustive"] = [59.0, 57.0]  # mean 58, level with energy-BF: still the least
    o = outcomes(t, e)
    assert claim_flagships_below_los(o).verdict == "contradicted"
    assert claim_energy_bf_below_flagships(o).verdict == "confirmed"
    assert claim_exhaustive_lowest_energy(o).verdict == "confirmed"
    e["exhaustive"] = [59.0, 59.0]
    assert claim_exhaustive_lowest_energy(outcomes(t, e)).verdict == "contradicted"


def test_wind_claim_from_energy_per_km() -> None:
    alpha = np.array([10.0, -20.0, 60.0, -80.0, 100.0, 120.0, 170.0, -179.0])
    cross = WindSample(alpha, np.array([1.0, 1.0, 2.0, 2.0, 2.0, 2.0, 1.5, 1.5]))
    assert claim_wind(cross).verdict == "confirmed"
    head = WindSample(alpha, np.array([1.0, 1.0, 1.5, 1.5, 2.0, 2.0, 3.0, 3.0]))
    c = claim_wind(head)
    assert c.verdict == "contradicted"
    assert "135-180 deg: 3.00 %/km (n=2)" in c.evidence
    missing = WindSample(alpha[:4], np.ones(4))
    assert claim_wind(missing).verdict == "not checked"


def test_optimal_against_each() -> None:
    t = {"optimal": [1.0, 2.0, NAN], "los": [1.5, 2.0, 9.0], "dijkstra": [1.0, 2.5, 3.0]}
    c = claim_optimal_fastest(outcomes(t))
    assert c.verdict == "confirmed"
    assert "los 1.750 vs optimal 1.500 h (n=2; optimal faster on 1, level on 1, slower on 0)" \
        in c.evidence
    t["dijkstra"] = [0.5, 2.0, 3.0]
    assert claim_optimal_fastest(outcomes(t)).verdict == "contradicted"


def test_missing_planners_are_not_checked() -> None:
    o = outcomes({"los": [1.0], "optimal": [1.0]})
    verdicts = {c.key: c.verdict for c in seed_claims(o, WindSample(np.zeros(0), np.zeros(0)))}
    assert verdicts["time.exhaustive_fastest"] == "not checked"
    assert verdicts["time.flagships_identical"] == "not checked"
    assert verdicts["energy.flagships_below_los"] == "not checked"
    assert verdicts["beyond.optimal_fastest"] == "confirmed"
    assert len(verdicts) == 9


def _plan(rid: str, planner: str, hours: float | None, energy_j: float = 1000.0,
          legs: tuple = ()) -> Plan:
    req = Request(rid, "A", "B", 0.0, 0.5)
    if hours is None:
        return Plan(req, planner, "unsuccessful", "no route: test")
    return Plan(req, planner, "delivered", "", legs, ("A", "B"), hours * 3600.0, energy_j)


def test_outcomes_from_plans_and_wind_sample() -> None:
    legs = (Flight("A", "B", 0.0, 100.0, 1000.0, 500.0, 1.0, 0.95, 170.0),
            Flight("B", "C", 100.0, 200.0, 1000.0, 500.0, 0.95, 0.9, -90.0))
    plans = {"los": [_plan("q1", "los", 1.0, legs=legs), _plan("q2", "los", None)],
             "optimal": [_plan("q1", "optimal", 0.5, legs=legs), _plan("q2", "optimal", 2.0)]}
    o = outcomes_from_plans(plans, {"q1": 2, "q2": 0}, capacity_j=10_000.0)
    assert o.time_h["los"][0] == 1.0
    assert math.isnan(o.time_h["los"][1])
    assert o.energy_pct["optimal"][0] == pytest.approx(10.0)
    assert list(o.nodes) == [2, 0]
    assert o.common(["los", "optimal"]).tolist() == [True, False]
    w = wind_sample(plans, 10_000.0)
    # 10 % of a battery over 2 km; plans without legs have no mean wind and are left out
    assert w.energy_pct_per_km.tolist() == pytest.approx([5.0, 5.0])
    # the legs' mean absolute relative wind, (170 + 90) / 2, not their circular mean
    assert w.abs_relative_wind_deg.tolist() == pytest.approx([130.0, 130.0])
    with pytest.raises(ValueError, match="request order"):
        outcomes_from_plans({"a": plans["los"], "b": plans["optimal"][::-1]}, {"q1": 1, "q2": 1},
                            1.0)


def test_flown_through_is_read_from_the_legs() -> None:
    f = Flight("A", "C", 0.0, 10.0, 100.0, 1.0, 1.0, 0.9, 0.0)
    g = Flight("C", "D", 10.0, 30.0, 100.0, 1.0, 0.9, 0.8, 0.0)
    s = Stop("D", 30.0, 5.0, 60.0, 95.0, 0, 0.8, 1.0, charge_start_s=35.0)
    h = Flight("D", "B", 95.0, 100.0, 100.0, 1.0, 1.0, 0.9, 0.0)
    p = _plan("q", "x", 1.0, legs=(f, g, s, h))
    assert p.flown_through == 1  # C flown through, D a stop
    assert p.flight_s == pytest.approx(35.0)
    assert _plan("q", "x", 1.0, legs=(f, g, h)).flown_through == 2


# ------------------------------------------------------------ what each claim reports
from skyroute.simulation.claims import (  # noqa: E402
    MIN_BIN_REQUESTS,
    WIND_GROUPS_DEG,
    node_bins,
    wind_group_means,
)
from skyroute.simulation.seed_text import paraphrase  # noqa: E402


def test_claim_fields_and_where_it_is_made() -> None:
    t = {k: [1.0, 1.0] for k in SEED}
    c = claim_exhaustive_fastest(outcomes(t))
    assert (c.key, c.topic) == ("time.exhaustive_fastest", "delivery time")
    assert c.text == paraphrase("time.exhaustive_fastest").text
    assert c.where == paraphrase("time.exhaustive_fastest").where
    assert MIN_BIN_REQUESTS == 10
    assert WIND_GROUPS_DEG == ((0.0, 45.0), (45.0, 90.0), (90.0, 135.0), (135.0, 180.0))


def test_exhaustive_fastest_evidence_lists_the_means_in_increasing_order_and_the_ties() -> None:
    t = {"los": [0.8, 0.8], "dijkstra": [0.5, 0.5], "exhaustive": [0.4, 0.6],
         "bellman_ford": [1.0, 3.0]}
    c = claim_exhaustive_fastest(outcomes(t))
    assert c.verdict == "confirmed"
    # ties keep the order of the seed's planners (dijkstra before exhaustive)
    assert c.evidence == ("dijkstra 0.500 h, exhaustive 0.500 h, los 0.800 h, bellman_ford "
                          "2.000 h (mean over the 2 requests all delivered); tied with dijkstra")
    t["dijkstra"] = [0.7, 0.7]
    c = claim_exhaustive_fastest(outcomes(t))
    assert c.evidence == ("exhaustive 0.500 h, dijkstra 0.700 h, los 0.800 h, bellman_ford "
                          "2.000 h (mean over the 2 requests all delivered)")


def test_claims_not_checked_say_why() -> None:
    only_ex = outcomes({"exhaustive": [1.0]})
    assert claim_exhaustive_fastest(only_ex).evidence == (
        "needs exhaustive and another seed planner")
    assert claim_exhaustive_lowest_energy(only_ex).evidence == (
        "needs exhaustive and another seed planner")
    # optimal is not one of the seed's planners
    assert claim_exhaustive_fastest(outcomes({"exhaustive": [1.0], "optimal": [1.0]})
                                    ).verdict == "not checked"
    apart = outcomes({"exhaustive": [1.0, NAN], "los": [NAN, 1.0]})
    for claim in (claim_exhaustive_fastest, claim_exhaustive_lowest_energy):
        c = claim(apart)
        assert (c.verdict, c.evidence) == ("not checked", "no request delivered by every planner")
    c = claim_los_faster_than_others(outcomes({"los": [1.0, NAN], "dijkstra": [NAN, 1.0]}))
    assert (c.verdict, c.evidence) == ("not checked", "no request delivered by every planner")
    c = claim_los_faster_than_others(outcomes({"los": [1.0], "exhaustive": [0.5]}))
    assert (c.verdict, c.evidence) == ("not checked",
                                       "needs los and another of the seed's methods")
    c = claim_los_faster_than_others(outcomes({"dijkstra": [1.0], "bellman_ford": [0.5]}))
    assert c.verdict == "not checked"
    c = claim_flagships_identical(outcomes({"dijkstra": [1.0], "los": [1.0]}))
    assert (c.verdict, c.evidence) == ("not checked", "needs at least two of the flagships")
    c = claim_energy_bf_low_counts(outcomes({"energy_bellman_ford": [1.0], "los": [1.0]}))
    assert (c.verdict, c.evidence) == ("not checked", "needs energy_bellman_ford and dijkstra")
    c = claim_flagships_below_los(outcomes({"dijkstra": [1.0]}))
    assert (c.verdict, c.evidence) == ("not checked", "needs dijkstra and los")
    c = claim_energy_bf_below_flagships(outcomes({"dijkstra": [1.0, NAN],
                                                  "energy_bellman_ford": [NAN, 1.0]}))
    assert (c.verdict, c.evidence) == ("not checked", "no request delivered by both")
    c = claim_optimal_fastest(outcomes({"optimal": [1.0]}))
    assert (c.verdict, c.evidence) == ("not checked", "needs optimal and another planner")
    c = claim_optimal_fastest(outcomes({"los": [1.0], "dijkstra": [1.0]}))
    assert c.verdict == "not checked"


def test_los_evidence() -> None:
    t = {"los": [0.5, 1.5], "dijkstra": [2.0, 2.0], "exhaustive": [0.1, 0.1]}
    c = claim_los_faster_than_others(outcomes(t))
    assert c.evidence == "los 1.000 h, dijkstra 2.000 h (mean over the 2 requests all delivered)"
    t["dijkstra"] = [1.0, 1.0]  # level is not faster
    assert claim_los_faster_than_others(outcomes(t)).verdict == "contradicted"


def test_flagships_identical_evidence() -> None:
    t = {k: [1.0, NAN, 2.0] for k in FLAG}
    c = claim_flagships_identical(outcomes(t))
    assert (c.verdict, c.evidence) == ("confirmed",
                                       "same routes and delivery times on all 3 requests")
    t["bellman_ford"] = [1.0, 2.0, 2.5]  # differs on two requests
    t["floyd_warshall"] = [1.0, NAN, 2.5]  # and on the third too: counted once per request
    c = claim_flagships_identical(outcomes(t))
    assert (c.verdict, c.evidence) == ("contradicted", "routes or times differ on 2 of 3 requests")
    t = {"dijkstra": [NAN], "bellman_ford": [1.0]}
    assert claim_flagships_identical(outcomes(t)).evidence == (
        "routes or times differ on 1 of 1 requests")


def test_energy_bf_evidence_per_bin() -> None:
    nodes = [0] * 10 + [2] * 10 + [-1] * 3
    dij = [1.0] * 23
    ebf = [0.5] * 10 + [1.5] * 10 + [0.1] * 3  # requests without a path (-1) do not count
    c = claim_energy_bf_low_counts(outcomes({"energy_bellman_ford": ebf, "dijkstra": dij},
                                            nodes=nodes))
    assert c.verdict == "confirmed"
    assert c.evidence == ("energy-BF vs Dijkstra per bin (10+ common requests count): 0 nodes: "
                          "0.500 vs 1.000 h (n=10); 2 nodes: 1.500 vs 1.000 h (n=10)")
    few = [0] * 10 + [2] * 9 + [3] * 4
    c = claim_energy_bf_low_counts(outcomes({"energy_bellman_ford": ebf, "dijkstra": dij},
                                            nodes=few))
    assert c.verdict == "not checked"
    assert c.evidence == (
        "fewer than two bins with 10 requests: 0 nodes: 0.500 vs 1.000 h (n=10); 2 nodes: "
        "1.500 vs 1.000 h (n=9, too few); 3 nodes: 0.450 vs 1.000 h (n=4, too few)")


def test_node_bins() -> None:
    o = outcomes({"a": [1.0, 2.0, NAN, 4.0, 5.0], "b": [2.0, 2.0, 1.0, NAN, 1.0]},
                 energy={"a": [10.0, 20.0, 30.0, 40.0, 50.0], "b": [1.0, 2.0, 3.0, 4.0, 5.0]},
                 nodes=[1, 1, 0, 3, -1])
    assert node_bins(o, "a", "b") == [(1, 1.5, 2.0, 2)]
    assert node_bins(o, "a", "b", energy=True) == [(1, 15.0, 1.5, 2)]
    o2 = outcomes({"a": [1.0, 2.0, 3.0], "b": [1.0, 1.0, 1.0]}, nodes=[2, 0, 2])
    assert node_bins(o2, "a", "b") == [(0, 2.0, 1.0, 1), (2, 2.0, 1.0, 2)]


def test_energy_pair_evidence() -> None:
    t = {"dijkstra": [1.0, 1.0, NAN], "los": [1.0, 1.0, 1.0]}
    e = {"dijkstra": [60.0, 60.0, 1.0], "los": [62.0, 62.0, 99.0]}
    c = claim_flagships_below_los(outcomes(t, e))
    assert c.topic == "energy"
    assert c.verdict == "confirmed"
    # (60 - 62) / 62 = -3.2 %
    assert c.evidence == ("dijkstra 60.0 % vs los 62.0 % of a battery (dijkstra -3.2 % relative "
                          "to los; mean over the 2 requests both delivered)")
    e = {"dijkstra": [62.0, 62.0, 1.0], "los": [62.0, 62.0, 1.0]}
    assert claim_flagships_below_los(outcomes(t, e)).verdict == "contradicted"  # level
    e = {"dijkstra": [1.0, 1.0, 1.0], "los": [0.0, 0.0, 0.0]}
    c = claim_flagships_below_los(outcomes(t, e))
    assert c.evidence.startswith("dijkstra 1.0 % vs los 0.0 % of a battery (dijkstra +nan % ")
    t = {"energy_bellman_ford": [1.0], "dijkstra": [1.0]}
    c = claim_energy_bf_below_flagships(outcomes(t, {"energy_bellman_ford": [50.0],
                                                     "dijkstra": [40.0]}))
    assert c.verdict == "contradicted"
    assert c.evidence == ("energy_bellman_ford 50.0 % vs dijkstra 40.0 % of a battery "
                          "(energy_bellman_ford +25.0 % relative to dijkstra; mean over the 1 "
                          "requests both delivered)")


def test_exhaustive_lowest_energy_evidence() -> None:
    t = {"exhaustive": [1.0, 1.0], "los": [1.0, 1.0]}
    c = claim_exhaustive_lowest_energy(outcomes(t, {"exhaustive": [40.0, 50.0],
                                                    "los": [60.0, 60.0]}))
    assert c.topic == "energy"
    assert c.evidence == ("exhaustive 45.000 %, los 60.000 % of a battery (mean over the 2 "
                          "requests all delivered)")


def test_wind_bins_include_their_lower_edge_and_the_last_its_upper() -> None:
    alpha = np.array([0.0, 45.0, 90.0, 135.0, 180.0, 44.9, -45.0])
    per_km = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
    got = wind_group_means(WindSample(alpha, per_km))
    # 0 and 44.9 -> bin 1; 45 and -45 (absolute) -> bin 2; 90 -> 3; 135 and 180 -> 4
    assert got == [(3.5, 2), (4.5, 2), (3.0, 1), (4.5, 2)]
    empty = wind_group_means(WindSample(np.zeros(0), np.zeros(0)))
    assert [n for _, n in empty] == [0, 0, 0, 0]
    assert all(math.isnan(m) for m, _ in empty)


def test_wind_claim_evidence() -> None:
    alpha = np.array([10.0, 60.0, 100.0, 170.0])
    c = claim_wind(WindSample(alpha, np.array([1.0, 2.5, 2.0, 1.5])))
    assert (c.key, c.topic, c.verdict) == ("wind.crosswind_costliest", "wind", "confirmed")
    assert c.evidence == (
        "energy per flown km over all delivered plans, by the mean absolute relative wind of "
        "their legs (0 tailwind, 180 headwind): 0-45 deg: 1.00 %/km (n=1); 45-90 deg: 2.50 "
        "%/km (n=1); 90-135 deg: 2.00 %/km (n=1); 135-180 deg: 1.50 %/km (n=1)")
    c = claim_wind(WindSample(alpha[:3], np.ones(3)), key="wind.crosswind_costliest_cmu")
    assert c.key == "wind.crosswind_costliest_cmu"
    assert c.text == paraphrase("wind.crosswind_costliest_cmu").text
    assert c.evidence == ("a wind bin has no plan: 0-45 deg: 1.00 %/km (n=1); 45-90 deg: 1.00 "
                          "%/km (n=1); 90-135 deg: 1.00 %/km (n=1); 135-180 deg: nan %/km (n=0)")


def test_wind_extremes_edges() -> None:
    assert not wind_extremes([1.0, 2.0, 3.0])  # three bins
    assert not wind_extremes([1.0, 2.0, 3.0, 0.5, 9.0])
    assert not wind_extremes([2.0, 1.0, 3.0, 2.5])  # least at a quartering wind
    assert not wind_extremes([3.0, 2.0, 2.5, 1.0])  # most with the wind
    assert wind_extremes([1.0, 2.0, 3.0, 1.5])  # most at the quartering headwind
    assert not wind_extremes([1.0, 2.0, 3.0, math.inf])


def test_verdict_rule_edges() -> None:
    assert not fastest_of({"a": 1.0}, "a")  # nobody to beat
    assert not fastest_of({"a": 2.0, "b": 1.0, "c": 3.0}, "a")
    assert fastest_of({"a": 1.0, "b": 1.0, "c": 3.0}, "a")
    assert not below_each({"a": 1.0, "b": 2.0, "c": 1.0}, "a")
    assert not low_counts_only([(1, 1.0, 2.0)])  # one bin: no split
    assert not low_counts_only([])
    assert low_counts_only([(2, 3.0, 2.0), (1, 1.0, 2.0)])  # sorted by node count first
    # a relative difference of 1e-10 is level; 1e-8 is not
    assert not low_counts_only([(1, 1.0, 1.0 + 1e-10), (2, 3.0, 2.0)])
    assert low_counts_only([(1, 1.0, 1.0 + 1e-8), (2, 3.0, 2.0)])
    assert low_counts_only([(0, 0.0, 0.0), (1, 1.0, 2.0), (2, 3.0, 2.0)])  # zeros are level


def test_optimal_fastest_evidence_and_tolerance() -> None:
    t = {"optimal": [1.0, 2.0], "los": [1.0, 2.0 - 1e-10], "dijkstra": [NAN, NAN]}
    c = claim_optimal_fastest(outcomes(t))
    assert c.verdict == "confirmed"  # slower by 1e-10 h: within the tolerance
    assert c.evidence == (
        "los 1.500 vs optimal 1.500 h (n=2; optimal faster on 0, level on 2, slower on 0); "
        "dijkstra: no common request")
    t["los"] = [1.0, 1.9]
    c = claim_optimal_fastest(outcomes(t))
    assert c.verdict == "contradicted"
    assert c.evidence.startswith(
        "los 1.450 vs optimal 1.500 h (n=2; optimal faster on 0, level on 1, slower on 1)")


def test_outcomes_means_and_planners() -> None:
    o = outcomes({"b": [1.0, 3.0, NAN], "a": [2.0, 4.0, 6.0]},
                 energy={"b": [10.0, 30.0, NAN], "a": [20.0, 40.0, 60.0]})
    assert o.planners == ["b", "a"]
    assert o.means(["a", "b"]) == ({"a": 3.0, "b": 2.0}, 2)
    assert o.means(["a", "b"], energy=True) == ({"a": 30.0, "b": 20.0}, 2)
    assert o.means(["a"]) == ({"a": 4.0}, 3)
    none = outcomes({"a": [NAN], "b": [1.0]})
    means, n = none.means(["a", "b"])
    assert n == 0
    assert math.isnan(means["a"])
    assert math.isnan(means["b"])


def test_outcomes_carry_distance_transit_compute_and_reasons() -> None:
    stop = Stop("B", 100.0, 600.0, 1200.0, 1900.0, 0, 0.5, 1.0)
    legs = (Flight("A", "B", 0.0, 100.0, 1500.0, 10.0, 1.0, 0.5, 0.0), stop,
            Flight("B", "C", 1900.0, 2000.0, 500.0, 10.0, 1.0, 0.5, 0.0))
    ok = Plan(Request("q1", "A", "C", 0.0, 0.0), "x", "delivered", "", legs, ("A", "B", "C"),
              2000.0, 20.0, compute_ms=3.5)
    bad = Plan(Request("q2", "A", "C", 0.0, 0.0), "x", "unsuccessful", "stranded: at B",
               compute_ms=7.0)
    o = outcomes_from_plans({"x": [ok, bad]}, {"q1": 1, "q2": 1}, capacity_j=200.0)
    assert o.flown_km["x"][0] == pytest.approx(2.0)
    assert o.transit_h["x"][0] == pytest.approx(0.5)  # (600 s wait + 1200 s charge) / 3600
    assert math.isnan(o.flown_km["x"][1])
    assert math.isnan(o.transit_h["x"][1])
    assert o.compute_ms["x"].tolist() == [3.5, 7.0]
    assert o.reasons["x"] == ["", "stranded: at B"]
    assert o.routes["x"] == [("A", "B", "C"), ()]
    assert o.energy_pct["x"][0] == pytest.approx(10.0)
    assert math.isnan(o.energy_pct["x"][1])
    assert o.time_h["x"][0] == pytest.approx(2000.0 / 3600.0)
    assert o.nodes.dtype == np.int64
    empty = outcomes_from_plans({}, {}, 1.0)
    assert empty.planners == []
    assert empty.nodes.tolist() == []


def test_wind_sample_skips_plans_that_do_not_fly() -> None:
    leg = Flight("A", "B", 0.0, 100.0, 2000.0, 10.0, 1.0, 0.5, -60.0)
    flies = Plan(Request("q1", "A", "B", 0.0, 0.0), "x", "delivered", "", (leg,), ("A", "B"),
                 100.0, 50.0)
    zero = Flight("A", "A", 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 30.0)
    still = Plan(Request("q2", "A", "B", 0.0, 0.0), "x", "delivered", "", (zero,), ("A",),
                 0.0, 0.0)
    failed = Plan(Request("q3", "A", "B", 0.0, 0.0), "x", "unsuccessful", "no route: x",
                  (leg,))
    w = wind_sample({"x": [flies, still, failed]}, capacity_j=500.0)
    assert w.abs_relative_wind_deg.tolist() == [60.0]
    assert w.energy_pct_per_km.tolist() == pytest.approx([5.0])  # 10 % over 2 km
    assert w.abs_relative_wind_deg.dtype == np.float64
    empty = wind_sample({}, 1.0)
    assert empty.abs_relative_wind_deg.dtype == np.float64
    assert empty.energy_pct_per_km.shape == (0,)


FLAG = ("dijkstra", "floyd_warshall", "bellman_ford")


def test_level_bins_are_level_relative_to_their_size() -> None:
    # 1e-7 apart at 1000 h is level (1e-10 relative); 1e-10 apart at 0.001 h is not (1e-7)
    assert not low_counts_only([(1, 1000.0, 1000.0 + 1e-7), (2, 3000.0, 2000.0)])
    assert low_counts_only([(1, 0.001, 0.001 + 1e-10), (2, 3.0, 2.0)])


def test_every_claim_names_its_key_topic_and_text() -> None:
    t = {k: [1.0, 2.0] for k in (*SEED, "optimal")}
    o = outcomes(t, nodes=[1, 2])
    wind = WindSample(np.array([10.0, 60.0, 100.0, 170.0]), np.ones(4))
    got = [(c.key, c.topic) for c in seed_claims(o, wind)]
    assert got == [
        ("time.exhaustive_fastest", "delivery time"),
        ("time.los_faster", "delivery time"),
        ("time.flagships_identical", "delivery time"),
        ("time.energy_bf_low_counts", "delivery time"),
        ("energy.flagships_below_los", "energy"),
        ("energy.energy_bf_below_flagships", "energy"),
        ("energy.exhaustive_lowest", "energy"),
        ("wind.crosswind_costliest", "wind"),
        ("beyond.optimal_fastest", "beyond the seed"),
    ]
    for c in seed_claims(o, wind):
        assert c.text == paraphrase(c.key).text
    # and so do the claims that could not be checked
    for c in seed_claims(outcomes({"x": [1.0]}), WindSample(np.zeros(0), np.zeros(0))):
        assert c.verdict == "not checked"
        assert c.text == paraphrase(c.key).text
        assert c.topic in ("delivery time", "energy", "wind", "beyond the seed")
        assert c.evidence


def test_unchecked_claims_keep_their_key_topic_and_text() -> None:
    apart = outcomes({"exhaustive": [1.0, NAN], "los": [NAN, 1.0], "dijkstra": [NAN, 1.0],
                      "energy_bellman_ford": [1.0, NAN]})
    for claim, key, topic in (
        (claim_exhaustive_fastest, "time.exhaustive_fastest", "delivery time"),
        (claim_los_faster_than_others, "time.los_faster", "delivery time"),
        (claim_exhaustive_lowest_energy, "energy.exhaustive_lowest", "energy"),
    ):
        c = claim(apart)
        assert c.verdict == "not checked"
        assert (c.key, c.topic, c.text) == (key, topic, paraphrase(key).text)
        assert c.evidence.startswith("no request delivered by ")
    c = claim_flagships_below_los(outcomes({"dijkstra": [1.0, NAN], "los": [NAN, 1.0]}))
    assert c.verdict == "not checked"
    assert (c.key, c.topic, c.text) == ("energy.flagships_below_los", "energy",
                                        paraphrase("energy.flagships_below_los").text)


def test_checked_energy_bf_claim_keeps_its_key_topic_and_text() -> None:
    nodes = [0] * 10 + [2] * 10
    c = claim_energy_bf_low_counts(outcomes(
        {"energy_bellman_ford": [0.5] * 10 + [1.5] * 10, "dijkstra": [1.0] * 20}, nodes=nodes))
    assert c.verdict == "confirmed"
    assert (c.key, c.topic, c.text) == ("time.energy_bf_low_counts", "delivery time",
                                        paraphrase("time.energy_bf_low_counts").text)


def test_several_ties_are_all_named() -> None:
    t = {"los": [1.0], "dijkstra": [0.5], "floyd_warshall": [0.5], "exhaustive": [0.5]}
    c = claim_exhaustive_fastest(outcomes(t))
    assert c.evidence.endswith("; tied with dijkstra, floyd_warshall")


def test_outcomes_keep_no_route_or_reason_where_they_do_not_apply() -> None:
    # an unsuccessful plan that carries a partial route, a delivered one that carries a note
    req = Request("q1", "A", "B", 0.0, 0.0)
    failed = Plan(req, "x", "unsuccessful", "stranded: at C", route=("A", "C"))
    noted = Plan(req, "y", "delivered", "note", route=("A", "B"), delivery_time_s=10.0,
                 energy_j=1.0)
    o = outcomes_from_plans({"x": [failed], "y": [noted]}, {"q1": 0}, 1.0)
    assert o.routes["x"] == [()]
    assert o.reasons["y"] == [""]
    assert o.reasons["x"] == ["stranded: at C"]
    assert outcomes_from_plans({}, {}, 1.0).nodes.dtype == np.int64


def test_a_plan_that_flies_less_than_a_metre_still_counts_for_the_wind() -> None:
    leg = Flight("A", "B", 0.0, 1.0, 0.5, 10.0, 1.0, 0.5, 90.0)
    p = Plan(Request("q", "A", "B", 0.0, 0.0), "x", "delivered", "", (leg,), ("A", "B"), 1.0,
             5.0)
    w = wind_sample({"x": [p]}, capacity_j=100.0)
    assert w.abs_relative_wind_deg.tolist() == [90.0]
    assert w.energy_pct_per_km.tolist() == pytest.approx([10_000.0])  # 5 % over 0.5 m


def test_optimal_against_each_goes_on_past_a_planner_without_common_requests() -> None:
    t = {"optimal": [1.0, 2.0], "dijkstra": [NAN, NAN], "los": [0.5, 1.0]}
    c = claim_optimal_fastest(outcomes(t))
    assert c.verdict == "contradicted"  # slower than los, which comes after dijkstra
    assert c.evidence.startswith("dijkstra: no common request; los 0.750 vs optimal 1.500 h")
    # one planner beaten is enough to contradict, whatever the last one shows
    t = {"optimal": [1.0, 2.0], "los": [0.5, 1.0], "dijkstra": [3.0, 3.0]}
    assert claim_optimal_fastest(outcomes(t)).verdict == "contradicted"


def test_optimal_counts_at_the_tolerance_are_level() -> None:
    # d = optimal - other = -1e-9 and +1e-9 h exactly: both within the tolerance
    t = {"optimal": [0.0, 1e-9], "los": [1e-9, 0.0]}
    c = claim_optimal_fastest(outcomes(t))
    assert "(n=2; optimal faster on 0, level on 2, slower on 0)" in c.evidence
