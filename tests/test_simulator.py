"""The simulator's bookkeeping: commit, order, background traffic, contexts and progress."""

from __future__ import annotations

import pytest
from conftest import line_network

from skyroute.model.evaluate import evaluate, unsuccessful
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
from skyroute.model.request import Request
from skyroute.model.wind import ConstantWind
from skyroute.simulation.simulator import Background, commit, simulate
from skyroute.simulation.workload import horizon_s


class _Recorder:
    """A planner that records what it is given and serves nothing."""

    name = "rec"

    def __init__(self) -> None:
        self.seen: list[tuple] = []

    def plan(self, ctx, request):
        self.seen.append((request.id, ctx, list(ctx.pads.reservations())))
        return unsuccessful(request, self.name, "recorded")


def test_commit_reserves_each_charging_stop_under_the_request_id(m100) -> None:
    from skyroute.model.evaluate import Context

    net = line_network(3000.0, n=5)
    ctx = Context(net, m100)
    req = Request("r9", "L0", "L4", 0.0, 0.0)
    # a touch-and-go at L1 (its target is below the charge on arrival), a charge at L2 and a
    # sub-second top-up at L3
    first = evaluate(ctx, req, [0, 1, 2, 3, 4], {1: 0.1, 2: 1.0, 3: 0.0})
    soc3 = first.stops[2].soc_before
    plan = evaluate(ctx, req, [0, 1, 2, 3, 4], {1: 0.1, 2: 1.0, 3: soc3 + 1e-4})
    assert plan.delivered
    touch, charge, top_up = plan.stops
    assert (touch.pad, touch.charge_s) == (-1, 0.0)
    assert 0.0 < top_up.charge_s < 1.0
    cal = MemoryPadCalendar.for_network(net.pads)
    assert commit(cal, net, plan) == 2
    assert [(r.station, r.pad, r.start_s, r.end_s, r.owner) for r in cal.reservations()] == [
        (2, 0, charge.charge_start_s, charge.depart_s, "r9"),
        (3, 0, top_up.charge_start_s, top_up.depart_s, "r9")]


def test_commit_skips_an_unsuccessful_plan_even_with_stops(m100) -> None:
    from skyroute.model.evaluate import Context

    net = line_network(4500.0, n=4)
    plan = evaluate(Context(net, m100), Request("r", "L0", "L3", 0.0, 0.0), [0, 1, 2, 3], {1: 1.0})
    assert not plan.delivered
    assert plan.stops  # it charged at L1 before failing
    cal = MemoryPadCalendar.for_network(net.pads)
    assert commit(cal, net, plan) == 0
    assert list(cal.reservations()) == []


def test_requests_are_planned_in_release_order_then_by_id(m100) -> None:
    net = line_network(3000.0, n=3)
    reqs = [Request(i, "L0", "L2", t, 0.0) for i, t in (("b", 5.0), ("c", 1.0), ("a", 5.0))]
    rec = _Recorder()
    out = simulate(net, m100, ConstantWind(), reqs, {"x": rec})
    assert [s[0] for s in rec.seen] == ["c", "a", "b"]
    assert [p.request.id for p in out["x"]] == ["c", "a", "b"]


@pytest.mark.parametrize("background", [Background(0.3, 5, 900.0), Background(0.0, 5, 900.0),
                                        None])
def test_background_traffic_as_configured(m100, background) -> None:
    net = line_network(3000.0, n=3, pads=2)
    reqs = [Request("a", "L0", "L2", 90_000.0, 0.0), Request("b", "L0", "L2", 100_000.0, 0.0)]
    rec = _Recorder()
    simulate(net, m100, ConstantWind(), reqs, {"x": rec}, background=background)
    seen = rec.seen[0][2]
    expected = MemoryPadCalendar.for_network(net.pads)
    if background is not None and background.utilisation > 0:
        add_background_traffic(expected, 5, 0.3, horizon_s(reqs), mean_charge_s=900.0)
        assert seen
    assert seen == list(expected.reservations())


def test_background_defaults() -> None:
    assert Background() == Background(0.2, 0, 1800.0)


def test_progress_counts_every_planned_request(m100) -> None:
    net = line_network(3000.0, n=3)
    reqs = [Request(i, "L0", "L2", 0.0, 0.0) for i in ("a", "b")]
    calls: list[tuple[int, int]] = []
    simulate(net, m100, ConstantWind(), reqs, {"x": _Recorder(), "y": _Recorder()},
             progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]


def test_contexts_per_wind_and_planner(m100) -> None:
    net = line_network(3000.0, n=3)
    calm, gale = ConstantWind(0.0, 0.0), ConstantWind(9.0, 90.0)
    reqs = [Request(i, "L0", "L2", float(j), 0.0) for j, i in enumerate("abc")]
    winds = {"a": calm, "b": gale, "c": calm}
    x, y = _Recorder(), _Recorder()
    simulate(net, m100, lambda r: winds[r.id], reqs, {"x": x, "y": y}, hover_while_waiting=True)
    (_, xa, _), (_, xb, _), (_, xc, _) = x.seen
    (_, ya, _), (_, yb, _), _ = y.seen
    assert (xa.wind, xb.wind) == (calm, gale)
    assert xa is xc  # one context per wind and planner
    assert xa is not xb
    assert all(c.hover_while_waiting for c in (xa, xb, ya, yb))
    assert ya.pads is not xa.pads  # each planner has its own calendar
    assert ya.pads is yb.pads
    priced = xa.prices(0.0, 0.0)
    assert ya.cached_prices(0.0, 0.0) is priced  # contexts of one wind share their prices
    assert yb.cached_prices(0.0, 0.0) is None


def test_commit_reserves_the_pad_from_the_charge_start_not_the_landing(m100) -> None:
    # L1's only pad is held by another operator until 5000 s; the drone lands at 600 s and
    # waits landed, so its own reservation runs from 5000 s to its departure. Committed into
    # the calendar it was planned on (the other reservation there) and into an empty one.
    from skyroute.model.evaluate import Context

    net = line_network(6000.0, n=3)
    cal = MemoryPadCalendar.for_network(net.pads)
    cal.reserve(1, 0, 0.0, 5000.0, owner="other")
    plan = evaluate(Context(net, m100, calendar=cal), Request("r", "L0", "L2", 0.0, 0.0),
                    [0, 1, 2], {1: 1.0})
    stop = plan.stops[0]
    assert stop.arrive_s == pytest.approx(600.0)
    assert stop.charge_start_s == 5000.0
    assert commit(cal, net, plan) == 1
    assert [(r.start_s, r.end_s, r.owner) for r in cal.reservations()] == [
        (0.0, 5000.0, "other"), (5000.0, stop.depart_s, "r")]
    empty = MemoryPadCalendar.for_network(net.pads)
    commit(empty, net, plan)
    assert [(r.station, r.pad, r.start_s, r.end_s) for r in empty.reservations()] == [
        (1, 0, 5000.0, stop.depart_s)]
    # the pad is free for others while the drone waits
    assert empty.earliest_start(1, 600.0, 4400.0) == (600.0, 0)
