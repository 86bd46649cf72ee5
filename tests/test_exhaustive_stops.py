"""Exhaustive's stop choice against brute force, and its path loop and messages."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import line_network

from skyroute.errors import ValidationError
from skyroute.model.evaluate import Context, evaluate
from skyroute.model.geo import LocalProjection
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar
from skyroute.model.pricing import price_segments
from skyroute.model.request import Request
from skyroute.model.wind import WindSeries
from skyroute.planners import get_planner
from skyroute.planners.exhaustive import ExhaustivePlanner, best_stops


def _brute_force(ctx, req, path):
    """Earliest delivery over every set of stops (charge to full), fewest stops on a tie."""
    full = ctx.drone.charging.full_soc
    best = None
    inner = range(1, len(path) - 1)
    for r in range(len(inner) + 1):
        for taken in itertools.combinations(inner, r):
            plan = evaluate(ctx, req, path, dict.fromkeys(taken, full))
            if plan.delivered and (best is None or plan.delivery_time_s < best[0] - 1e-9):
                best = (plan.delivery_time_s, taken)
    return best


@pytest.mark.parametrize("seed", range(30))
def test_best_stops_match_brute_force(seed, m100, m200) -> None:
    rng = np.random.default_rng(seed)
    drone = m200 if seed % 2 else m100
    n = int(rng.integers(3, 7))
    spacing = float(rng.uniform(1500.0, 4500.0)) * (2.5 if seed % 2 else 1.0)
    alts = [float(a) for a in rng.uniform(0.0, 60.0, n)]
    net = line_network(spacing, n=n, pads=1, altitudes=alts)
    cal = MemoryPadCalendar.for_network(net.pads)
    for v in range(1, n - 1):
        t = 0.0
        for _ in range(int(rng.integers(0, 4))):
            t += float(rng.uniform(0.0, 900.0))
            length = float(rng.uniform(60.0, 900.0))
            cal.reserve(v, 0, t, t + length)
            t += length
    wind = WindSeries((0.0, float(rng.uniform(100.0, 900.0))),
                      (float(rng.uniform(0.0, 6.0)), float(rng.uniform(0.0, 9.0))),
                      (float(rng.uniform(0.0, 360.0)), float(rng.uniform(0.0, 360.0))))
    ctx = Context(net, drone, wind, cal, hover_while_waiting=bool(rng.integers(0, 2)))
    payload = float(rng.choice(drone.payload_levels_kg))
    req = Request("r", "L0", f"L{n - 1}", float(rng.uniform(0.0, 300.0)), payload)
    path = list(range(n))
    got = best_stops(ctx, req, path)
    ref = _brute_force(ctx, req, path)
    if ref is None:
        assert got is None
        return
    assert got is not None
    plan = evaluate(ctx, req, path, dict.fromkeys(got, drone.charging.full_soc))
    assert plan.delivered
    assert plan.delivery_time_s == pytest.approx(ref[0], rel=1e-9)
    assert len(got) <= len(ref[1])


def _network(xy, pads, range_m):
    proj = LocalProjection(151.2, -33.87)
    lon, lat = proj.inverse(np.array([p[0] for p in xy]), np.array([p[1] for p in xy]))
    n = len(xy)
    return Network.build(
        projection=proj, name="hand", ids=[f"A{i}" for i in range(n)],
        names=[f"A{i}" for i in range(n)], lon=lon, lat=lat, altitude_m=np.zeros(n),
        pads=np.asarray(pads), los_range_m=range_m, clearance_m=5.0,
    )


# A0 -> A3 is 9 km: a stop is needed. The shortest path stops at A1, which has no pad; the
# next shortest goes round through A2.
_XY = [(0.0, 0.0), (0.0, 4500.0), (1500.0, 4500.0), (0.0, 9000.0)]


def test_a_path_that_cannot_be_flown_does_not_end_the_search(m100) -> None:
    net = _network(_XY, [1, 0, 1, 1], 5000.0)
    ctx = Context(net, m100, WindSeries((0.0,), (0.0,), (0.0,)))
    plan = ExhaustivePlanner(k=5).plan(ctx, Request("r", "A0", "A3", 0.0, 0.0))
    assert plan.delivered
    assert plan.route == ("A0", "A2", "A3")


def test_no_path_can_be_flown(m100) -> None:
    net = _network(_XY, [1, 0, 0, 1], 5000.0)
    req = Request("r", "A0", "A3", 0.0, 0.0)
    plan = ExhaustivePlanner(k=5).plan(Context(net, m100), req)
    assert (plan.request, plan.planner, plan.status) == (req, "exhaustive", "unsuccessful")
    assert plan.reason == ("no route: none of the 4 shortest paths can be flown with any "
                           "choice of stops (battery or pads)")


def test_no_flyable_path(m100) -> None:
    net = _network([(0.0, 0.0), (0.0, 3000.0), (0.0, 12000.0)], [1, 1, 1], 9500.0)
    req = Request("r", "A0", "A2", 0.0, 0.0)
    plan = get_planner("exhaustive").plan(Context(net, m100), req)
    assert (plan.request, plan.planner, plan.status) == (req, "exhaustive", "unsuccessful")
    assert plan.reason == "no route: no path of flyable segments reaches the destination"


def test_a_segment_too_long_for_a_full_battery_is_left_out(m100) -> None:
    # A0 -> A2 is within line of sight but needs more than the usable battery
    net = _network([(0.0, 0.0), (0.0, 4500.0), (0.0, 9000.0)], [1, 1, 1], 9500.0)
    plan = get_planner("exhaustive").plan(Context(net, m100), Request("r", "A0", "A2", 0.0, 0.0))
    assert plan.route == ("A0", "A1", "A2")
    assert plan.delivered


def test_k_must_be_positive() -> None:
    with pytest.raises(ValidationError) as err:
        ExhaustivePlanner(k=0)
    assert str(err.value) == "k: got 0, expected an integer >= 1"


@pytest.mark.parametrize("n", [3, 4])
def test_take_off_and_landing_decide_whether_a_stop_is_needed(m100, n) -> None:
    # two legs flown through cost 2 cruise + take-off + landing = usable + take-off / 2: one
    # more stop is needed, which leaving out either the take-off (at the start or after a stop)
    # or the landing (at a stop or at the end) would hide
    j_per_m = float(price_segments(m100, [1000.0], [0.0], [0.0], 0.0, 0.0, 0.0).energy_j[0]) / 1000
    spacing = (m100.usable_j + m100.takeoff_j / 2 - m100.takeoff_j - m100.landing_j) / 2 / j_per_m
    net = line_network(spacing, n=n, range_factor=1.2)
    ctx = Context(net, m100)
    req = Request("r", "L0", f"L{n - 1}", 0.0, 0.0)
    path = list(range(n))
    assert not evaluate(ctx, req, path, dict.fromkeys(range(1, n - 2), 1.0)).delivered
    stops = best_stops(ctx, req, path)
    assert stops == tuple(range(1, n - 1))
    assert evaluate(ctx, req, path, dict.fromkeys(stops, 1.0)).delivered
