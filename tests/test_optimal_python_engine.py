"""The Python reference engine of the exact planner against brute force and the compiled one.

The instances are the oracle cross-check's (``tests/test_oracle_crosscheck.py``): 6 to 9
stations, busy pads, legs that need 40 to 80 % of the battery, so most deliveries need one or
more stops and many a wait for a pad. The cross-check runs the planner with its default
engine (compiled); here the reference engine is held to the same answers, with full and
with partial charging.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import line_network
from oracle.bruteforce import brute_force_optimal
from plan_check import check_plan
from test_oracle_crosscheck import (
    MAX_LEGS,
    MAX_LEGS_CAP,
    _optimal_instance,
    assert_plan_resimulates,
    plan_route_stops,
)

from skyroute.errors import ValidationError
from skyroute.model.charging import ExponentialCharging
from skyroute.model.evaluate import Context, evaluate
from skyroute.model.geo import LocalProjection
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, WindSeries
from skyroute.planners import get_planner

SEEDS = range(40)


@pytest.mark.parametrize("seed", SEEDS)
def test_python_engine_full_charging_equals_bruteforce(seed: int) -> None:
    inst = _optimal_instance(seed)
    plan = get_planner("optimal", charging="full", engine="python").plan(inst.ctx(), inst.request)
    assert_plan_resimulates(inst, plan)
    legs = max(MAX_LEGS, len(plan.flights) if plan.delivered else 0)
    if legs > MAX_LEGS_CAP:
        pytest.skip("optimum too long to enumerate")
    brute = brute_force_optimal(inst.world, inst.request, legs)
    where = (inst.describe(), brute, plan.route, plan.reason)
    assert plan.delivered == (brute is not None), where
    if brute is None:
        assert plan.reason == (
            "no route: no walk with any stops reaches the destination on this battery"
        )
        return
    assert plan.delivery_time_s == pytest.approx(brute.delivery_time_s, abs=1e-6), where
    assert plan.arrival_s == pytest.approx(plan.extra["label_arrival_s"], abs=1e-6), where
    _, stops = plan_route_stops(inst, plan)
    full = inst.drone.charging.full_soc
    assert all(s == pytest.approx(full) for s in stops.values()), (where, stops)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("charging", ["full", "partial"])
def test_python_engine_equals_compiled_engine(seed: int, charging: str) -> None:
    """Same arrival, same walk and the same charge targets as the compiled engine."""
    inst = _optimal_instance(seed)
    ref = get_planner("optimal", charging=charging, engine="python").plan(inst.ctx(), inst.request)
    fast = get_planner("optimal", charging=charging, engine="numba").plan(
        inst.ctx(), inst.request
    )
    assert_plan_resimulates(inst, ref)
    where = (inst.describe(), ref.route, fast.route, ref.reason)
    assert ref.status == fast.status, where
    assert ref.reason == fast.reason, where
    assert ref.proven_optimal == fast.proven_optimal, where
    if not fast.delivered:
        return
    assert ref.delivery_time_s == pytest.approx(fast.delivery_time_s, abs=1e-6), where
    assert ref.extra["label_arrival_s"] == pytest.approx(
        fast.extra["label_arrival_s"], abs=1e-6
    ), where
    assert ref.arrival_s == pytest.approx(ref.extra["label_arrival_s"], abs=1e-6), where
    assert ref.energy_j == pytest.approx(fast.energy_j, rel=1e-9), where


# ----------------------------------------------- hand-made cases for the reference engine
def _plans(ctx, req, charging: str = "full", **options):
    """The reference engine's plan and the compiled engine's, for the same request."""
    ref = get_planner("optimal", charging=charging, engine="python", **options).plan(ctx, req)
    fast = get_planner("optimal", charging=charging, engine="numba", **options).plan(ctx, req)
    return ref, fast


@pytest.mark.parametrize("charging", ["full", "partial"])
def test_pad_free_for_less_than_the_margin_is_skipped_not_the_other_pads(charging, m100) -> None:
    """L1 has two pads; pad 0 is free on arrival but taken half a microsecond later (less
    than the search's gap margin), pad 1 is free all day. The stop must use pad 1 at once;
    a search that gives up on the station at the first unusable gap finds no route."""
    net = line_network(6000.0, n=3, pads=2)
    req = Request("r", "L0", "L2", 0.0, 0.5)
    free = evaluate(Context(net, m100), req, [0, 1, 2], {1: 1.0})
    arrive = free.stops[0].arrive_s
    cal = MemoryPadCalendar.for_network(net.pads)
    cal.reserve(1, 0, arrive + 0.5e-6, 50_000.0)
    ctx = Context(net, m100, calendar=cal)
    ref, fast = _plans(ctx, req, charging)
    check_plan(ctx, ref)
    assert ref.delivered, ref.reason
    assert ref.route == ("L0", "L1", "L2")
    assert [s.station for s in ref.stops] == ["L1"]
    assert ref.stops[0].wait_s == pytest.approx(0.0, abs=1e-6)
    assert ref.delivery_time_s == pytest.approx(fast.delivery_time_s, abs=1e-6)


def _side_headwind_network():
    """S, E, D due east of each other (S-E 1 km, E-D 2 km, no S-D segment) and A, B north
    and south of the middle: S's first segment (to E) flies into the wind."""
    proj = LocalProjection(151.2, -33.87)
    x = np.array([0.0, 1000.0, 1500.0, 1500.0, 3000.0])
    y = np.array([0.0, 0.0, 1500.0, -1500.0, 0.0])
    lon, lat = proj.inverse(x, y)
    return Network.build(name="headwind", ids=["S", "E", "A", "B", "D"], names=list("SEABD"),
                         lon=lon, lat=lat, altitude_m=np.zeros(5), pads=np.ones(5, dtype=int),
                         los_range_m=2200.0, projection=proj)


@pytest.mark.parametrize("series", [False, True])
def test_an_unflyable_segment_does_not_end_the_scan_of_a_node(series, m100) -> None:
    """An easterly over the airspeed limit makes S -> E and E -> D unflyable; S -> A -> D
    (or via B) still flies. With a constant wind the price is infinite, with a wind series
    the leg is priced at departure and reported infeasible: both must be skipped, and the
    node's later segments still scanned."""
    net = _side_headwind_network()
    first = int(net.segments.indptr[0])
    assert int(net.segments.dst[first]) == net.index("E")  # S's first segment goes to E
    drone = dataclasses.replace(m100, max_airspeed_mps=14.8)
    constant = ConstantWind(5.0, 90.0)
    wind = WindSeries((0.0, 1e6), (5.0, 5.0), (90.0, 90.0)) if series else constant
    req = Request("r", "S", "D", 0.0, 0.0)
    ctx = Context(net, drone, wind)
    ref = get_planner("optimal", engine="python").plan(ctx, req)
    fast = get_planner("optimal", engine="numba").plan(Context(net, drone, constant), req)
    check_plan(ctx, ref)
    assert fast.delivered, fast.reason
    assert ref.delivered, ref.reason
    assert ref.route in (("S", "A", "D"), ("S", "B", "D"))
    assert ref.delivery_time_s == pytest.approx(fast.delivery_time_s, abs=1e-6)


def test_search_budget_counts_expansions_and_names_its_budget(m100) -> None:
    """L0 -> L1 is one leg: expanding the start label finds it, so one expansion is enough.
    L0 -> L2 needs two (the start, then L1), so a budget of one fails and says so."""
    near = Context(line_network(2000.0, n=2), m100)
    one_leg = Request("r", "L0", "L1", 0.0, 0.0)
    plan = get_planner("optimal", engine="python", max_expansions=1).plan(near, one_leg)
    assert plan.delivered, plan.reason
    assert plan.proven_optimal
    ctx = Context(line_network(2000.0, n=3), m100)
    req = Request("r", "L0", "L2", 0.0, 0.0)
    unlimited = get_planner("optimal", engine="python").plan(ctx, req)
    assert unlimited.delivered
    assert unlimited.n_stops == 0
    two = get_planner("optimal", engine="python", max_expansions=2).plan(ctx, req)
    assert two.delivered
    assert two.delivery_time_s == pytest.approx(unlimited.delivery_time_s, abs=1e-9)
    short = get_planner("optimal", engine="python", max_expansions=1).plan(ctx, req)
    assert not short.delivered
    assert short.reason == "search budget: more than 1 labels expanded; no plan proven optimal"
    assert short.proven_optimal is False


def test_touch_and_go_when_the_battery_is_above_the_charge_target(m100) -> None:
    """Exponential charging to 85 %: after a short first leg the battery is still above
    85 %, so landing at L1 to "charge to full" charges nothing (a zero-length stop). The
    reference engine must handle that label and agree with the compiled engine."""
    drone = dataclasses.replace(m100, charging=ExponentialCharging(tau_s=900.0, full_soc=0.85))
    ctx = Context(line_network(1000.0, n=3), drone)
    req = Request("r", "L0", "L2", 0.0, 0.0)
    first = evaluate(ctx, req, [0, 1, 2])
    assert first.flights[0].soc_after > 0.85  # the premise: above the target after one leg
    ref, fast = _plans(ctx, req)
    assert ref.delivered, ref.reason
    assert ref.delivery_time_s == pytest.approx(fast.delivery_time_s, abs=1e-6)


# ------------------------------------------------------- options, dispatch, failed plans
def test_options_are_checked_with_exact_messages() -> None:
    cases = [
        ({"charging": "some"}, "charging: got 'some', expected 'full' or 'partial'"),
        ({"engine": "gpu"}, "engine: got 'gpu', expected 'auto', 'python' or 'numba'"),
        ({"max_expansions": 0}, "max_expansions: got 0, expected None or an integer >= 1"),
        ({"threads": 0}, "threads: got 0, expected None or an integer >= 1"),
    ]
    for options, message in cases:
        with pytest.raises(ValidationError) as info:
            get_planner("optimal", **options)
        assert str(info.value) == message
    for ok in ({"max_expansions": 1}, {"threads": 1}, {"charging": "partial"},
               {"engine": "python"}, {"engine": "numba"}):
        get_planner("optimal", **ok)


def test_partial_charging_needs_a_linear_curve(m100) -> None:
    drone = dataclasses.replace(m100, charging=ExponentialCharging(tau_s=900.0))
    ctx = Context(line_network(2000.0, n=3), drone)
    req = Request("r", "L0", "L2", 0.0, 0.0)
    for engine in ("auto", "python", "numba"):
        with pytest.raises(ValidationError) as info:
            get_planner("optimal", charging="partial", engine=engine).plan(ctx, req)
        assert str(info.value) == (
            "charging: 'partial' needs a linear charging model, got ExponentialCharging"
        )
    assert get_planner("optimal", charging="full").plan(ctx, req).delivered


class _Spy:
    """Stands in for one engine's search: records its calls, returns or raises as told."""

    def __init__(self, result=None, error: Exception | None = None) -> None:
        self.calls: list[tuple] = []
        self.result, self.error = result, error

    def __call__(self, *args):
        self.calls.append(args)
        if self.error is not None:
            raise self.error
        return self.result


@pytest.fixture
def engines(monkeypatch):
    """Both engines replaced by spies that find nothing."""
    from skyroute.planners import _optimal_numba, optimal

    spies = {"python": _Spy(), "numba": _Spy()}
    monkeypatch.setattr(optimal, "search_python", spies["python"])
    monkeypatch.setattr(_optimal_numba, "search", spies["numba"])
    return spies


def _custom_curve_drone(m100):
    @dataclasses.dataclass(frozen=True)
    class Custom:
        full_soc: float = 1.0
        min_seconds_per_soc: float = 2400.0

        def charge_time_s(self, soc_from: float, soc_to: float) -> float:
            return max(soc_to - soc_from, 0.0) * 2400.0

        def to_dict(self) -> dict:
            return {"model": "custom"}

    return dataclasses.replace(m100, charging=Custom())


@pytest.mark.parametrize(
    ("engine", "wind", "curve", "expected"),
    [
        ("auto", "constant", "linear", "numba"),
        ("auto", "constant", "exponential", "numba"),
        ("auto", "series", "linear", "python"),
        ("auto", "constant", "custom", "python"),
        ("python", "constant", "linear", "python"),
        ("numba", "constant", "linear", "numba"),
    ],
)
def test_engine_dispatch(engines, engine, wind, curve, expected, m100) -> None:
    drone = {
        "linear": m100,
        "exponential": dataclasses.replace(m100, charging=ExponentialCharging(tau_s=900.0)),
        "custom": _custom_curve_drone(m100),
    }[curve]
    weather = ConstantWind(3.0, 90.0) if wind == "constant" else WindSeries(
        (0.0, 1e6), (3.0, 3.0), (90.0, 90.0))
    net = line_network(2000.0, n=3)
    ctx = Context(net, drone, weather)
    req = Request("r", "L0", "L2", 0.0, 0.0)
    plan = get_planner("optimal", engine=engine, max_expansions=50).plan(ctx, req)
    other = "python" if expected == "numba" else "numba"
    assert len(engines[expected].calls) == 1
    assert engines[other].calls == []
    args = engines[expected].calls[0]
    assert args[:6] == (ctx, req, 0, 2, "full", 50)
    assert plan.status == "unsuccessful"
    assert plan.reason == "no route: no walk with any stops reaches the destination on this battery"
    assert plan.request == req
    assert plan.planner == "optimal"


def test_threads_reach_the_compiled_engine(engines, m100) -> None:
    from skyroute.planners.batch import available_workers

    ctx = Context(line_network(2000.0, n=3), m100)
    req = Request("r", "L0", "L2", 0.0, 0.0)
    get_planner("optimal", engine="numba", threads=3).plan(ctx, req)
    get_planner("optimal", engine="numba").plan(ctx, req)
    assert [call[6] for call in engines["numba"].calls] == [3, available_workers()]


@pytest.mark.parametrize("engine", ["python", "numba"])
def test_budget_exceeded_in_either_engine_gives_an_unproven_failure(
    engine, monkeypatch, m100
) -> None:
    from skyroute.planners import _optimal_numba, optimal
    from skyroute.planners._bounds import SearchBudgetExceeded

    spy = _Spy(error=SearchBudgetExceeded(7))
    if engine == "python":
        monkeypatch.setattr(optimal, "search_python", spy)
    else:
        monkeypatch.setattr(_optimal_numba, "search", spy)
    ctx = Context(line_network(2000.0, n=3), m100)
    req = Request("r", "L0", "L2", 0.0, 0.0)
    plan = get_planner("optimal", engine=engine, charging="partial").plan(ctx, req)
    assert len(spy.calls) == 1
    assert spy.calls[0][4] == "partial"
    assert plan.status == "unsuccessful"
    assert plan.reason == "search budget: more than 7 labels expanded; no plan proven optimal"
    assert plan.request == req
    assert plan.planner == "optimal"
    assert plan.proven_optimal is False
