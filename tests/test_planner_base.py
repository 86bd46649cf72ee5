"""What the planners share: timing, flyable segments, recharge times, reading a path off labels."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import line_network

from skyroute.model.charging import ExponentialCharging
from skyroute.model.evaluate import Context, unsuccessful
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind, WindSeries
from skyroute.planners.base import (
    flyable,
    path_from_labels,
    recharge_times_s,
    stop_energy_j,
    timed,
    timed_planner,
)


def test_timed_stores_the_wall_time_and_keeps_name_and_doc(m100, monkeypatch) -> None:
    import skyroute.planners.base as base

    ticks = iter([10.0, 10.25])
    monkeypatch.setattr(base.time, "perf_counter", lambda: next(ticks))
    req = Request("r", "L0", "L1", 0.0, 0.0)

    me, ctx = object(), object()

    def plan(self, context, request):
        """Doc."""
        assert (self, context) == (me, ctx)  # both passed through
        return unsuccessful(request, "p", "why")

    wrapped = timed(plan)
    out = wrapped(me, ctx, req)
    assert out.compute_ms == 250.0
    assert (out.request, out.planner, out.reason) == (req, "p", "why")
    assert (wrapped.__name__, wrapped.__doc__) == ("plan", "Doc.")


def test_timed_planner_wraps_the_class_plan(monkeypatch) -> None:
    import skyroute.planners.base as base

    ticks = iter([1.0, 1.5])
    monkeypatch.setattr(base.time, "perf_counter", lambda: next(ticks))

    @timed_planner
    class P:
        def plan(self, ctx, request):
            return unsuccessful(request, "p", "why")

    out = P().plan(None, Request("r", "L0", "L1", 0.0, 0.0))
    assert out.compute_ms == 500.0
    assert P.plan.__name__ == "plan"


def test_stop_energy_and_flyable_use_the_wind_at_the_time(m100) -> None:
    net = line_network(3000.0, n=3)
    calm, gale = ConstantWind(0.0, 0.0), ConstantWind(12.0, 0.0)
    ctx = Context(net, m100, WindSeries((0.0, 100.0), (0.0, 12.0), (0.0, 0.0)))
    late = stop_energy_j(ctx, 0.5, 200.0)
    np.testing.assert_array_equal(late, stop_energy_j(Context(net, m100, gale), 0.5, 0.0))
    np.testing.assert_array_equal(
        stop_energy_j(ctx, 0.5, 0.0), stop_energy_j(Context(net, m100, calm), 0.5, 0.0))
    np.testing.assert_array_equal(flyable(ctx, 0.5, 200.0), late <= m100.usable_j)


def test_a_segment_needing_exactly_the_usable_energy_is_flyable(m100) -> None:
    net = line_network(3000.0, n=2)
    e = float(stop_energy_j(Context(net, m100), 0.0, 0.0)[0])
    drone = dataclasses.replace(m100, battery_wh=e / (1.0 - m100.reserve_fraction) / 3600.0)
    assert drone.usable_j == pytest.approx(e, rel=1e-14)
    assert flyable(Context(net, drone), 0.0, 0.0).all()
    tight = dataclasses.replace(m100, battery_wh=drone.battery_wh * (1.0 - 1e-9))
    assert not flyable(Context(net, tight), 0.0, 0.0).any()


def test_recharge_times_under_non_linear_charging(m100) -> None:
    charging = ExponentialCharging(tau_s=1000.0, full_soc=0.95)
    drone = dataclasses.replace(m100, charging=charging)
    ctx = Context(line_network(3000.0, n=2), drone)
    cap = drone.capacity_j
    energy = np.array([0.1 * cap, 0.3 * cap, np.inf])
    out = recharge_times_s(ctx, energy)
    assert out[0] == pytest.approx(-1000.0 * math.log(0.05 / 0.1))
    assert out[1] == pytest.approx(-1000.0 * math.log(0.05 / 0.3))
    assert out[2] == np.inf


def test_path_from_labels_gives_up_on_a_cycle_of_tight_edges(m100) -> None:
    # zero weights make every edge tight: walking back from L1 runs L1 -> L0 -> L1 -> ...
    # and never reaches the source L2
    net = line_network(3000.0, n=3)
    ctx = Context(net, m100)
    w = np.zeros(net.n_segments)
    assert path_from_labels(ctx, w, np.zeros(3), 2, 1) is None
