"""An independent plan validator (in the spirit of networkx's ``validate_path``).

It takes from skyroute only the plan under test (:mod:`skyroute.model.plan`) and the plain
input data of the planning context (:func:`oracle.world.world_from_context`), and re-derives
everything else with the oracle's own model: which segments exist and their geometry, the
wind in force at each departure and its relative angle, every leg's time and energy (Liu
physics, climb, take-off and landing), SoC, charge times and the pad rule (earliest start on
a pad free for the whole charge, no preemption). Each claim of the plan is checked against it.
"""

from __future__ import annotations

import math
from typing import Any

import pytest
from oracle.network import Network
from oracle.physics import price_leg
from oracle.wind import relative_deg
from oracle.world import World, network_from, world_from_context

from skyroute.model.plan import Flight, Plan, Stop

_NETWORKS: dict[int, tuple[Any, Network]] = {}
"""The oracle's reading of each network seen, by id (the network is kept alive, so its id is
not reused; networks are frozen)."""


def _world(ctx: Any) -> World:
    net = ctx.network
    if id(net) not in _NETWORKS or _NETWORKS[id(net)][0] is not net:
        _NETWORKS[id(net)] = (net, network_from(net))
    return world_from_context(ctx, _NETWORKS[id(net)][1])


def check_plan(ctx: Any, plan: Plan) -> None:
    """Raise AssertionError if the plan is not what the model says it should be."""
    world = _world(ctx)
    net, drone = world.network, world.drone
    req = plan.request
    if not plan.delivered:
        assert plan.reason, "an unsuccessful plan must carry its reason"
        assert math.isinf(plan.delivery_time_s)
        return
    legs = plan.legs
    assert isinstance(legs[0], Flight)
    assert isinstance(legs[-1], Flight)
    assert legs[0].origin == req.source
    assert legs[-1].target == req.destination
    assert plan.route[0] == req.source
    assert plan.route[-1] == req.destination
    t, soc, landed = req.release_s, 1.0, True
    total = 0.0
    for i, leg in enumerate(legs):
        if isinstance(leg, Flight):
            link = net.link(net.index(leg.origin), net.index(leg.target))
            assert link is not None, f"{leg.origin}->{leg.target} is not a segment"
            speed, frm = world.wind.at(t)
            priced = price_leg(drone, net.flown_m(link), link.heading_rad, link.climb_m,
                               req.payload_kg, speed, frm)
            assert priced is not None, f"{leg.origin}->{leg.target}: the wind forbids it"
            lands = i == len(legs) - 1 or isinstance(legs[i + 1], Stop)
            e = priced[1] + (drone.takeoff_j if landed else 0.0) + (
                drone.landing_j if lands else 0.0)
            assert leg.depart_s == pytest.approx(t, abs=1e-6)
            assert leg.arrive_s == pytest.approx(t + priced[0], abs=1e-6)
            assert leg.length_m == pytest.approx(net.flown_m(link), rel=1e-9)
            assert leg.relative_wind_deg == pytest.approx(
                relative_deg(frm, link.heading_rad), abs=1e-6)
            assert leg.energy_j == pytest.approx(e, rel=1e-9)
            assert leg.soc_before == pytest.approx(soc, abs=1e-9)
            soc -= e / drone.capacity_j
            assert leg.soc_after == pytest.approx(soc, abs=1e-9)
            assert soc >= drone.reserve_fraction - 1e-9, "battery below the reserve"
            t, landed = leg.arrive_s, lands
            total += e
        else:
            assert isinstance(leg, Stop)
            assert leg.station == legs[i - 1].target
            assert leg.arrive_s == pytest.approx(t, abs=1e-6)
            assert leg.soc_before == pytest.approx(soc, abs=1e-9)
            assert leg.soc_after <= drone.charging.full_soc + 1e-12
            charge = drone.charging.time_s(soc, leg.soc_after)
            assert leg.charge_s == pytest.approx(charge, abs=1e-6)
            s_idx = net.index(leg.station)
            assert world.pads.count[s_idx] >= 1, f"stop at {leg.station}, which has no pad"
            start = leg.arrive_s + leg.wait_s
            if charge > 0:
                # The earliest start on a pad free over the whole charge, lowest pad on ties.
                expect, pad = world.pads.earliest_start(s_idx, leg.arrive_s, charge)
                assert start == pytest.approx(expect, abs=1e-6), (leg, expect)
                assert leg.pad == pad, (leg, pad)
            else:
                assert leg.wait_s == pytest.approx(0.0, abs=1e-9), leg
            assert leg.wait_energy_j == 0.0, "waiting is landed and free"
            assert leg.depart_s == pytest.approx(start + leg.charge_s, abs=1e-6)
            t, soc, landed = leg.depart_s, max(soc, leg.soc_after), True
    assert plan.delivery_time_s == pytest.approx(t - req.release_s, abs=1e-6)
    assert plan.energy_j == pytest.approx(total, rel=1e-9)
    assert plan.n_stops == sum(isinstance(leg, Stop) for leg in legs)
    assert math.isfinite(plan.compute_ms)
    assert plan.compute_ms >= 0
