"""The exact planner: both engines agree, and no planner ever beats it."""

from __future__ import annotations

import numpy as np
import pytest
from plan_check import check_plan

from skyroute.errors import ValidationError
from skyroute.model.evaluate import Context
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
from skyroute.model.request import Request
from skyroute.model.synthetic import synthetic_network
from skyroute.model.wind import ConstantWind, WindSeries
from skyroute.planners import get_planner, planner_names

OTHERS = [n for n in planner_names() if n != "optimal"]


def _state(net, drone, seed: int, utilisation: float = 0.5):
    rng = np.random.default_rng(seed)
    cal = MemoryPadCalendar.for_network(net.pads)
    add_background_traffic(
        cal, seed=seed, utilisation=utilisation, horizon_s=(0.0, 24 * 3600.0), mean_charge_s=1800.0
    )
    wind = ConstantWind(float(rng.uniform(0, 10)), float(rng.uniform(0, 360)))
    with_pads = np.flatnonzero(net.pads > 0)
    a, b = (int(v) for v in rng.choice(with_pads, 2, replace=False))
    payload = float(rng.choice(drone.payload_levels_kg))
    req = Request(f"r{seed}", net.ids[a], net.ids[b], float(rng.uniform(0, 7200)), payload)
    return Context(net, drone, wind, cal), req


@pytest.mark.parametrize("seed", range(60))
def test_optimal_is_never_slower_than_any_planner(seed, sydney, m200) -> None:
    ctx, req = _state(sydney.scaled(50), m200, seed)
    full = get_planner("optimal", charging="full").plan(ctx, req)
    partial = get_planner("optimal", charging="partial").plan(ctx, req)
    check_plan(ctx, full)
    check_plan(ctx, partial)
    for name in OTHERS:
        other = get_planner(name).plan(ctx, req)
        if other.delivered:
            assert full.delivered, name
            assert full.delivery_time_s <= other.delivery_time_s + 1e-6, name
    if full.delivered:
        assert partial.delivered
        assert partial.delivery_time_s <= full.delivery_time_s + 1e-6
    # the evaluator's plan reproduces the search's own arrival time
    for plan in (full, partial):
        if plan.delivered:
            assert plan.arrival_s == pytest.approx(plan.extra["label_arrival_s"], abs=1e-6)


@pytest.mark.parametrize("seed", range(40))
@pytest.mark.parametrize("charging", ["full", "partial"])
def test_numba_engine_equals_python_reference(seed, charging, m100) -> None:
    net = synthetic_network(120, seed, los_range_m=900.0, target_out_degree=10.0).scaled(4.0)
    ctx, req = _state(net, m100, seed, utilisation=0.6)
    ref = get_planner("optimal", charging=charging, engine="python").plan(ctx, req)
    fast = get_planner("optimal", charging=charging, engine="numba").plan(
        Context(net, m100, ctx.wind, ctx.calendar), req
    )
    assert ref.status == fast.status
    if ref.delivered:
        assert fast.delivery_time_s == pytest.approx(ref.delivery_time_s, abs=1e-6)


def test_air_speed_policy_and_other_energy_models(sydney, m100) -> None:
    from skyroute.flightdata.fitted_model import default_fitted_model

    drone = m100.with_speed("air", 12.0).with_energy_model(default_fitted_model())
    ctx, req = _state(sydney.scaled(8), drone, 3)
    a = get_planner("optimal", engine="python").plan(ctx, req)
    b = get_planner("optimal", engine="numba").plan(
        Context(ctx.network, drone, ctx.wind, ctx.calendar), req
    )
    # a delivery with a stop, so that the engines have something to agree on
    assert a.delivered, a.reason
    assert a.n_stops >= 1
    assert b.delivered, b.reason
    # (the independent validator prices the Liu model only: not this fitted model)
    assert a.delivery_time_s == pytest.approx(b.delivery_time_s, abs=1e-6)
    for plan in (a, b):
        assert plan.arrival_s == pytest.approx(plan.extra["label_arrival_s"], abs=1e-6)


def test_revisits_a_node_when_that_is_faster(m100) -> None:
    """A detour to a free pad and back: S -> A (busy) is the only way on, but B next to A is
    free; the optimal walk is S -> A -> B (charge) -> A -> D."""
    from skyroute.model.geo import LocalProjection
    from skyroute.model.network import Network

    proj = LocalProjection(151.2, -33.87)
    # S, A, D in a line 5 km apart; B 1 km beside A. S-D and B-D are out of range.
    x = np.array([0.0, 5000.0, 5000.0, 10000.0])
    y = np.array([0.0, 0.0, 1000.0, 0.0])
    lon, lat = proj.inverse(x, y)
    net = Network.build(
        name="detour",
        ids=["S", "A", "B", "D"],
        names=list("SABD"),
        lon=lon,
        lat=lat,
        altitude_m=np.zeros(4),
        pads=np.array([1, 1, 1, 1]),
        los_range_m=5050.0,
        projection=proj,
    )
    assert net.segment_index(2, 3) < 0
    assert net.segment_index(0, 2) < 0
    cal = MemoryPadCalendar.for_network(net.pads)
    cal.reserve(1, 0, 0.0, 50_000.0)  # A's only pad is taken all day
    ctx = Context(net, m100, calendar=cal)
    plan = get_planner("optimal").plan(ctx, Request("r", "S", "D", 0.0, 0.0))
    assert plan.delivered
    assert plan.route == ("S", "A", "B", "A", "D")
    assert [s.station for s in plan.stops] == ["B"]
    check_plan(ctx, plan)
    for name in OTHERS:  # loopless planners must wait for A's pad or fail
        other = get_planner(name).plan(ctx, Request("r", "S", "D", 0.0, 0.0))
        assert not other.delivered or other.delivery_time_s > plan.delivery_time_s


def test_bad_options() -> None:
    with pytest.raises(ValidationError, match="charging"):
        get_planner("optimal", charging="some")
    with pytest.raises(ValidationError, match="engine"):
        get_planner("optimal", engine="gpu")


def test_airspeed_limit_does_not_cut_the_python_bound(m100) -> None:
    """A headwind leg over the airspeed limit: the straight line is infeasible, a zig-zag is
    not, and both engines must find the zig-zag."""
    import dataclasses

    from skyroute.model.geo import LocalProjection
    from skyroute.model.network import Network

    proj = LocalProjection(151.2, -33.87)
    x = np.array([0.0, 1500.0, 1500.0, 3000.0])
    y = np.array([0.0, 1500.0, -1500.0, 0.0])
    lon, lat = proj.inverse(x, y)
    net = Network.build(name="zigzag", ids=["S", "A", "B", "D"], names=list("SABD"), lon=lon,
                        lat=lat, altitude_m=np.zeros(4), pads=np.ones(4, dtype=int),
                        los_range_m=2200.0, projection=proj)
    drone = dataclasses.replace(m100, max_airspeed_mps=14.8)
    ctx = Context(net, drone, ConstantWind(5.0, 90.0))  # from the east: S->D is a headwind
    req = Request("r", "S", "D", 0.0, 0.0)
    py = get_planner("optimal", engine="python").plan(ctx, req)
    nb = get_planner("optimal", engine="numba").plan(ctx, req)
    assert py.delivered
    assert nb.delivered
    assert py.delivery_time_s == pytest.approx(nb.delivery_time_s, abs=1e-6)


def test_wind_series_prices_legs_at_their_departure(m100) -> None:
    from conftest import line_network

    net = line_network(3000.0, n=3)
    series = WindSeries((0.0, 100.0), (0.0, 10.0), (0.0, 0.0))  # calm, then a northerly gale
    ctx = Context(net, m100, series)
    req = Request("r", "L0", "L2", 0.0, 0.5)
    plan = get_planner("optimal").plan(ctx, req)
    check_plan(ctx, plan)
    assert plan.delivered
    for name in OTHERS:
        other = get_planner(name).plan(ctx, req)
        if other.delivered:
            assert plan.delivery_time_s <= other.delivery_time_s + 1e-6, name


def test_custom_charging_curve_uses_the_reference_engine(sydney, m200, monkeypatch) -> None:
    """A charging curve the compiled engine does not know is planned by the Python engine, and
    its answer is held to what that engine does not compute itself: the evaluator's arrival
    (charged by the curve), the other planners, and, for a custom curve that is linear, the
    compiled engine with the built-in linear curve."""
    import dataclasses

    from skyroute.model.charging import LinearCharging
    from skyroute.planners import _optimal_numba

    @dataclasses.dataclass(frozen=True)
    class SlowTail:
        """Linear to ``knee``, then half as fast (``knee`` 1: linear)."""

        knee: float = 0.8
        full_charge_s: float = 2400.0

        @property
        def full_soc(self) -> float:
            return 1.0

        @property
        def min_seconds_per_soc(self) -> float:
            return self.full_charge_s

        def charge_time_s(self, soc_from: float, soc_to: float) -> float:
            def t(s: float) -> float:
                return (s + max(s - self.knee, 0.0)) * self.full_charge_s
            return max(t(soc_to) - t(soc_from), 0.0)

        def to_dict(self) -> dict:
            return {"model": "slow-tail"}

    def no_compiled_engine(*args, **kwargs):
        raise AssertionError("the compiled engine was asked to plan a custom charging curve")

    drone = dataclasses.replace(m200, charging=SlowTail())
    ctx, req = _state(sydney.scaled(50), drone, 3)
    with monkeypatch.context() as m:
        m.setattr(_optimal_numba, "search", no_compiled_engine)
        auto = get_planner("optimal").plan(ctx, req)
        as_linear = dataclasses.replace(m200, charging=SlowTail(knee=1.0))
        custom_linear = get_planner("optimal").plan(
            Context(ctx.network, as_linear, ctx.wind, ctx.calendar), req)
    assert auto.delivered, auto.reason
    assert auto.n_stops >= 2
    # (the independent validator knows linear and exponential charging only: not this curve)
    # the search charged its labels by the curve: its arrival is the evaluated one
    assert auto.arrival_s == pytest.approx(auto.extra["label_arrival_s"], abs=1e-6)
    tail = SlowTail()
    for stop in auto.stops:  # each stop charges from below the knee or within the tail
        assert stop.charge_s == pytest.approx(
            tail.charge_time_s(stop.soc_before, stop.soc_after), abs=1e-6)
    for name in OTHERS:
        other = get_planner(name).plan(ctx, req)
        if other.delivered:
            assert auto.delivery_time_s <= other.delivery_time_s + 1e-6, name
    # the built-in linear curve, planned by the compiled engine
    linear = dataclasses.replace(m200, charging=LinearCharging(2400.0))
    base = get_planner("optimal", engine="numba").plan(
        Context(ctx.network, linear, ctx.wind, ctx.calendar), req)
    assert custom_linear.delivered
    assert custom_linear.delivery_time_s == pytest.approx(base.delivery_time_s, abs=1e-6)
    # every stop charges to full through the slow tail, so the optimum is later
    assert auto.delivery_time_s > base.delivery_time_s + 60.0
