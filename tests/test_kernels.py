"""The compiled kernels against the numpy/python code they mirror."""

from __future__ import annotations

import numpy as np
import pytest

from skyroute.model.evaluate import Context
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
from skyroute.model.pricing import price_segments
from skyroute.model.request import Request
from skyroute.model.synthetic import synthetic_network
from skyroute.model.wind import ConstantWind
from skyroute.planners._lazy_prices import lazy_params as _params
from skyroute.planners._lazy_prices import price_segment as _price
from skyroute.planners._pad_kernels import earliest_starts


@pytest.mark.parametrize(("policy", "seed"), [("ground", 0), ("ground", 1), ("air", 2),
                                              ("air", 3)])
def test_inline_liu_pricing_equals_price_segments(m100, policy, seed) -> None:
    rng = np.random.default_rng(seed)
    net = synthetic_network(300, seed).scaled(float(rng.uniform(1, 5)))
    drone = m100.with_speed(policy, float(rng.uniform(6, 14)))
    wind = ConstantWind(float(rng.uniform(0, 9)), float(rng.uniform(0, 360)))
    req = Request("r", net.ids[0], net.ids[1], 0.0, 0.3)
    ctx = Context(net, drone, wind)
    params, lazy = _params(ctx, req)
    assert lazy
    seg = net.segments
    n = net.n_segments
    time_s, energy_j, priced = np.empty(n), np.empty(n), np.zeros(n, dtype=np.uint8)
    for k in range(n):
        _price(k, seg.geometric_length_m, seg.heading_rad, seg.climb_m, params, time_s,
               energy_j, priced)
    ref = price_segments(drone, net.length_m, seg.heading_rad, seg.climb_m, 0.3,
                         wind.speed_mps, wind.from_deg)
    assert np.array_equal(np.isinf(time_s), ~ref.feasible)
    ok = ref.feasible
    assert np.allclose(time_s[ok], ref.time_s[ok], rtol=1e-12)
    assert np.allclose(energy_j[ok], ref.energy_j[ok], rtol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_compiled_earliest_start_equals_the_calendar(seed) -> None:
    rng = np.random.default_rng(seed)
    pads = rng.integers(0, 4, size=30)
    cal = MemoryPadCalendar.for_network(pads)
    add_background_traffic(cal, seed=seed, utilisation=0.6, horizon_s=(0.0, 20000.0),
                           mean_charge_s=900.0)
    pad_base, iv_ptr, iv_start, iv_end = cal.flat_arrays()
    stations = rng.integers(0, 30, size=200).astype(np.int64)
    durations = rng.uniform(0.0, 2000.0, size=200)
    for t in (0.0, 5000.0, 12345.6):
        got = earliest_starts(stations, np.diff(pad_base), pad_base, iv_ptr, iv_start, iv_end,
                              t, durations)
        want = [cal.earliest_start(int(v), t, float(d))[0]
                for v, d in zip(stations, durations, strict=True)]
        assert np.array_equal(got, np.asarray(want))
