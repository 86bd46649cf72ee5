from __future__ import annotations

import numpy as np
import pytest

from skyroute.errors import ValidationError
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic, earliest_fit


def _grid_earliest(starts, ends, t, c, step=0.25):
    """Brute force on a time grid (all values in the test are multiples of the step)."""
    cand = t
    while True:
        if all(not (s < cand + c and e > cand) for s, e in zip(starts, ends, strict=True)):
            return cand
        cand += step


@pytest.mark.parametrize("seed", range(40))
def test_earliest_fit_matches_grid_brute_force(seed) -> None:
    rng = np.random.default_rng(seed)
    cal = MemoryPadCalendar.for_network([1])
    t = 0.0
    for _ in range(rng.integers(0, 8)):
        t += float(rng.integers(0, 12)) * 0.25
        length = float(rng.integers(1, 12)) * 0.25
        cal.reserve(0, 0, t, t + length)
        t += length
    starts, ends = cal.busy(0, 0)
    for _ in range(20):
        at = float(rng.integers(0, 40)) * 0.25
        c = float(rng.integers(1, 16)) * 0.25
        assert earliest_fit(starts, ends, at, c) == _grid_earliest(starts, ends, at, c)


def test_gap_used_only_if_whole_charge_fits() -> None:
    cal = MemoryPadCalendar.for_network([1])
    cal.reserve(0, 0, 10, 20)
    cal.reserve(0, 0, 25, 40)
    assert cal.earliest_start(0, 12, 5) == (20, 0)  # the 5 s gap fits exactly
    assert cal.earliest_start(0, 12, 6) == (40, 0)  # no overtaking into a short gap
    assert cal.earliest_start(0, 0, 10) == (0, 0)  # [0, 10) touches [10, 20) only at its end


def test_earliest_pad_over_several_pads() -> None:
    cal = MemoryPadCalendar.for_network([2, 0])
    cal.reserve(0, 0, 0, 100)
    cal.reserve(0, 1, 0, 50)
    assert cal.earliest_start(0, 10, 30) == (50, 1)
    assert cal.earliest_start(1, 10, 30) == (float("inf"), -1)


def test_reserve_rejects_overlap_and_bad_pad() -> None:
    cal = MemoryPadCalendar.for_network([1])
    cal.reserve(0, 0, 0, 10)
    with pytest.raises(ValidationError, match="overlaps"):
        cal.reserve(0, 0, 9, 12)
    with pytest.raises(ValidationError, match="pad"):
        cal.reserve(0, 1, 20, 30)
    with pytest.raises(ValidationError, match="interval"):
        cal.reserve(0, 0, 30, 30)


def test_release_and_copy_are_independent() -> None:
    cal = MemoryPadCalendar.for_network([1])
    res = cal.reserve(0, 0, 0, 10, owner="r1")
    other = cal.copy()
    cal.release(res.id)
    assert cal.earliest_start(0, 0, 5) == (0, 0)
    assert other.earliest_start(0, 0, 5) == (10, 0)
    with pytest.raises(ValidationError, match="reservation id"):
        cal.release(res.id)


@pytest.mark.parametrize("target", [0.1, 0.3, 0.6])
def test_background_traffic_hits_target_utilisation(target) -> None:
    cal = MemoryPadCalendar.for_network([3] * 40)
    n = add_background_traffic(
        cal, seed=7, utilisation=target, horizon_s=(0.0, 24 * 3600.0), mean_charge_s=1200.0
    )
    assert n > 0
    assert cal.utilisation(0.0, 24 * 3600.0) == pytest.approx(target, abs=0.03)


def test_background_traffic_is_seeded() -> None:
    def make(seed):
        cal = MemoryPadCalendar.for_network([2] * 5)
        add_background_traffic(cal, seed=seed, utilisation=0.4, horizon_s=(0.0, 36000.0))
        return [(r.station, r.pad, r.start_s, r.end_s) for r in cal.reservations()]

    assert make(3) == make(3)
    assert make(3) != make(4)


def test_earliest_start_takes_the_lowest_pad_on_a_tie() -> None:
    cal = MemoryPadCalendar.for_network([3])
    for pad in range(3):
        cal.reserve(0, pad, 0.0, 10.0)
    assert cal.earliest_start(0, 0.0, 5.0) == (10.0, 0)


def test_reserve_keeps_the_owner() -> None:
    cal = MemoryPadCalendar.for_network([1])
    assert cal.reserve(0, 0, 0.0, 1.0).owner == ""
    res = cal.reserve(0, 0, 2.0, 3.0, owner="r7")
    assert res.owner == "r7"
    assert [r.owner for r in cal.reservations()] == ["", "r7"]


@pytest.mark.parametrize(("start", "end"), [(0.0, np.inf), (-np.inf, 5.0), (np.nan, 5.0),
                                            (5.0, 5.0), (6.0, 5.0)])
def test_reserve_rejects_an_empty_or_unbounded_interval(start, end) -> None:
    cal = MemoryPadCalendar.for_network([1])
    with pytest.raises(ValidationError, match=r"reservation interval: got \[.*expected finite"):
        cal.reserve(0, 0, start, end)


def test_reserve_detects_overlap_with_any_earlier_interval() -> None:
    cal = MemoryPadCalendar.for_network([1])
    cal.reserve(0, 0, 0.0, 10.0)
    cal.reserve(0, 0, 20.0, 30.0)
    with pytest.raises(ValidationError, match=r"overlaps another on station 0 pad 0"):
        cal.reserve(0, 0, 25.0, 35.0)  # overlaps the second of two earlier reservations


def test_reserve_accepts_back_to_back_intervals() -> None:
    cal = MemoryPadCalendar.for_network([1])
    cal.reserve(0, 0, 10.0, 20.0)
    cal.reserve(0, 0, 0.0, 10.0)  # ends where the next starts
    cal.reserve(0, 0, 20.0, 30.0)  # starts where the previous ends
    assert cal.busy(0, 0) == ([0.0, 10.0, 20.0], [10.0, 20.0, 30.0])


def test_flattened_calendar_is_fresh_after_reserve_release_reserve() -> None:
    # the cache version must never come back to a value it had after a later change
    from skyroute.model.pads import flatten_calendar

    cal = MemoryPadCalendar.for_network([1])
    a = cal.reserve(0, 0, 0.0, 10.0)
    cal.reserve(0, 0, 20.0, 30.0)
    cal.flat_arrays()
    cal.release(a.id)
    cal.reserve(0, 0, 40.0, 50.0)
    for mine, ref in zip(cal.flat_arrays(), flatten_calendar(cal), strict=True):
        np.testing.assert_array_equal(mine, ref)
    np.testing.assert_array_equal(cal.flat_arrays()[2], [20.0, 40.0])


def test_flattened_arrays_are_cached_and_shared_by_a_copy() -> None:
    cal = MemoryPadCalendar.for_network([2])
    cal.reserve(0, 1, 0.0, 10.0)
    flat = cal.flat_arrays()
    assert cal.flat_arrays() is flat
    assert cal.copy().flat_arrays() is flat
    cal.reserve(0, 0, 0.0, 10.0)
    assert cal.flat_arrays() is not flat


def test_flattened_arrays_layout_and_types() -> None:
    cal = MemoryPadCalendar.for_network([2, 0, 1])
    cal.reserve(0, 1, 0.0, 10.0)
    cal.reserve(0, 1, 20.0, 30.0)
    cal.reserve(2, 0, 5.0, 6.0)
    pad_base, iv_ptr, iv_start, iv_end = cal.flat_arrays()
    np.testing.assert_array_equal(pad_base, [0, 2, 2, 3])
    np.testing.assert_array_equal(iv_ptr, [0, 0, 2, 3])  # one slot per pad, plus one
    np.testing.assert_array_equal(iv_start, [0.0, 20.0, 5.0])
    np.testing.assert_array_equal(iv_end, [10.0, 30.0, 6.0])
    # the compiled planners are typed for these
    assert pad_base.dtype == np.int64
    assert iv_ptr.dtype == np.int64
    assert iv_start.dtype == np.float64
    assert iv_end.dtype == np.float64


def test_utilisation_counts_only_the_window() -> None:
    cal = MemoryPadCalendar.for_network([1, 1])
    cal.reserve(0, 0, 0.0, 0.25)
    cal.reserve(1, 0, 5.0, 6.0)  # outside the window
    assert cal.utilisation(0.0, 0.5) == 0.25  # 0.25 s busy of 2 pads x 0.5 s
    assert cal.utilisation(1.0, 2.0) == 0.0
    assert cal.utilisation(3.0, 3.0) == 0.0
    assert MemoryPadCalendar.for_network([0]).utilisation(0.0, 10.0) == 0.0


def test_background_traffic_bounds_and_messages() -> None:
    cal = MemoryPadCalendar.for_network([1])
    assert add_background_traffic(cal, 0, 0.0, (0.0, 1e5)) == 0
    assert list(cal.reservations()) == []
    for u in (1.0, 1.5, -0.1):
        with pytest.raises(ValidationError) as err:
            add_background_traffic(cal, 0, u, (0.0, 1e5))
        assert str(err.value) == f"utilisation: got {u!r}, expected a value in [0, 1)"
    for mean in (0.0, -1.0):
        with pytest.raises(ValidationError) as err:
            add_background_traffic(cal, 0, 0.5, (0.0, 1e5), mean_charge_s=mean)
        assert str(err.value) == f"mean_charge_s: got {mean!r}, expected > 0"
    # a short mean charge is valid
    assert add_background_traffic(cal, 0, 0.5, (0.0, 10.0), mean_charge_s=0.5) > 0


def test_background_traffic_count_owner_and_default_mean() -> None:
    cal = MemoryPadCalendar.for_network([2, 3])
    added = add_background_traffic(cal, 4, 0.4, (0.0, 20_000.0))
    res = list(cal.reservations())
    assert added == len(res) > 0
    assert {r.owner for r in res} == {"background"}
    same = MemoryPadCalendar.for_network([2, 3])
    add_background_traffic(same, 4, 0.4, (0.0, 20_000.0), mean_charge_s=1800.0)
    assert list(same.reservations()) == res


def _background_pads(u: float, mean: float, horizon: tuple[float, float]):
    """Per pad, its background reservations: 10 seeds x 2000 pads."""
    pads = []
    for seed in range(10):
        cal = MemoryPadCalendar.for_network([100] * 20)
        add_background_traffic(cal, seed=seed, utilisation=u, horizon_s=horizon,
                               mean_charge_s=mean)
        by_pad: dict[tuple[int, int], list] = {}
        for r in cal.reservations():
            by_pad.setdefault((r.station, r.pad), []).append(r)
        pads.extend(by_pad.get((v, p), []) for v in range(20) for p in range(100))
    return pads


@pytest.mark.parametrize("u", [0.2, 0.5, 0.8])
def test_background_traffic_starts_in_steady_state(u) -> None:
    # In steady state every pad is busy with probability u at any time, independently of the
    # other pads, so the number busy at a fixed time is binomial(n, u): at the window start
    # and at later times it must lie in the binomial 99.9 % interval.
    from scipy import stats

    mean, t0 = 1200.0, 5000.0
    pads = _background_pads(u, mean, (t0, t0 + 4 * mean))
    n = len(pads)
    assert n == 20_000
    lo, hi = stats.binom.interval(0.999, n, u)
    for at in (t0, t0 + 0.3 * mean, t0 + 0.7 * mean, t0 + 1.2 * mean, t0 + 3 * mean):
        busy = sum(any(r.start_s <= at < r.end_s for r in res) for res in pads)
        assert lo <= busy <= hi, (at - t0, busy / n)


@pytest.mark.parametrize("u", [0.2, 0.5, 0.8])
def test_background_traffic_residual_times_at_the_window_start(u) -> None:
    # A pad busy at the window start has the equilibrium remaining busy time, density 1/m on
    # [0, m/2] and (3m/2 - r)/m^2 on [m/2, 3m/2] for busy lengths uniform on [m/2, 3m/2];
    # an idle pad's first charge starts after an exponential time with the idle mean
    # m (1 - u)/u. Kolmogorov-Smirnov, significance 0.001 (the window is long enough that no
    # first charge is cut at its end; the idle times are tested given that they end inside
    # the window).
    from scipy import stats

    mean, t0 = 1200.0, 5000.0
    window = 3 * mean
    pads = _background_pads(u, mean, (t0, t0 + window))
    remaining = np.array([res[0].end_s - t0 for res in pads if res and res[0].start_s == t0])
    idle = np.array([res[0].start_s - t0 for res in pads if res and res[0].start_s > t0])
    censored = sum(not res for res in pads)  # idle over the whole window

    def equilibrium_cdf(r):
        r = np.clip(r, 0.0, 1.5)
        return np.where(r <= 0.5, r, 0.5 + 1.5 * (r - 0.5) - (r**2 - 0.25) / 2.0)

    assert remaining.size + idle.size + censored == len(pads)
    assert stats.kstest(remaining / mean, equilibrium_cdf).pvalue > 1e-3
    assert remaining.mean() / mean == pytest.approx(13 / 24, abs=0.02)
    # the first start of an idle pad, given that it falls in the window
    idle_at_start = stats.expon(scale=mean * (1 - u) / u)
    inside = idle_at_start.cdf(window)
    assert stats.kstest(idle, lambda x: idle_at_start.cdf(x) / inside).pvalue > 1e-3
