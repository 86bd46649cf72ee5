"""The request generator's inputs, ids and time window (skyroute.simulation.workload).

The statistical properties of the stream (uniform pairs and payloads, Poisson releases within
working hours) are in tests/test_regressions_simulation.py; these pin what a caller relies on
exactly: which inputs are refused and how, the ids, the edge cases, and ``horizon_s``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from skyroute.errors import ValidationError
from skyroute.model.geo import LocalProjection
from skyroute.model.network import Network
from skyroute.simulation.workload import DAY_S, generate_requests, horizon_s


def _net(pads: list[int]) -> Network:
    """Stations 500 m apart on an east-west line, with the given pads."""
    n = len(pads)
    proj = LocalProjection(151.2, -33.87)
    lon, lat = proj.inverse(np.arange(n) * 500.0, np.zeros(n))
    return Network.build(name="w", ids=[f"W{i}" for i in range(n)],
                         names=[f"W{i}" for i in range(n)], lon=lon, lat=lat,
                         altitude_m=np.zeros(n), pads=np.array(pads), los_range_m=600.0,
                         projection=proj)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n": -1}, "requests: got -1, expected 0 to 1000000"),
        ({"n": 1_000_001}, "requests: got 1000001, expected 0 to 1000000"),
        ({"seed": -1}, "seed: got -1, expected an integer in [0, 2**63 - 1]"),
        ({"requests_per_day": 0.0}, "requests_per_day: got 0.0, expected > 0"),
        ({"requests_per_day": -5.0}, "requests_per_day: got -5.0, expected > 0"),
        ({"requests_per_day": float("nan")}, "requests_per_day: got nan, expected > 0"),
        ({"requests_per_day": float("inf")}, "requests_per_day: got inf, expected > 0"),
        ({"working_hours": (8.0, 8.0)},
         "working_hours: got (8.0, 8.0), expected 0 <= start < end <= 24"),
        ({"working_hours": (9.0, 8.0)},
         "working_hours: got (9.0, 8.0), expected 0 <= start < end <= 24"),
        ({"working_hours": (-0.5, 8.0)},
         "working_hours: got (-0.5, 8.0), expected 0 <= start < end <= 24"),
        ({"working_hours": (8.0, 24.5)},
         "working_hours: got (8.0, 24.5), expected 0 <= start < end <= 24"),
    ],
)
def test_bad_inputs_are_refused_naming_the_field(m100, kwargs, message) -> None:
    args = {"n": 10, "seed": 1, **kwargs}
    n, seed = args.pop("n"), args.pop("seed")
    with pytest.raises(ValidationError) as err:
        generate_requests(_net([1, 1, 1]), m100, n, seed, **args)
    assert str(err.value) == message


def test_the_bounds_themselves_are_accepted(m100) -> None:
    net = _net([1, 1])  # exactly two stations with pads: every request goes one way or back
    reqs = generate_requests(net, m100, 20, 0, working_hours=(0.0, 24.0))
    assert len(reqs) == 20
    assert {(r.source, r.destination) for r in reqs} <= {("W0", "W1"), ("W1", "W0")}
    assert all(r.release_s >= 0.0 for r in reqs)
    assert generate_requests(net, m100, 0, 0) == []


def test_fewer_than_two_pad_stations_is_refused(m100) -> None:
    with pytest.raises(ValidationError) as err:
        generate_requests(_net([0, 3, 0]), m100, 5, 0)
    assert str(err.value) == (
        "network: fewer than two stations with pads, no request possible"
    )


def test_ids_are_numbered_in_release_order_with_a_width_of_at_least_four(m100) -> None:
    net = _net([1, 1, 1])
    reqs = generate_requests(net, m100, 3, 7)
    assert [r.id for r in reqs] == ["q0000", "q0001", "q0002"]
    many = generate_requests(net, m100, 10_000, 7, requests_per_day=10_000.0)
    assert many[0].id == "q00000"  # 10000 has five digits
    assert many[-1].id == "q09999"
    assert [r.release_s for r in many] == sorted(r.release_s for r in many)


def test_the_first_release_is_at_the_start_of_the_working_day(m100) -> None:
    # At a million requests a day the first arrives within a fraction of a second of 07:30.
    reqs = generate_requests(_net([1, 1, 1]), m100, 3, 5, requests_per_day=1e6,
                             working_hours=(7.5, 19.0))
    assert 7.5 * 3600.0 <= reqs[0].release_s < 7.5 * 3600.0 + 1.0
    assert reqs[2].release_s < 7.5 * 3600.0 + 3.0


def test_a_request_past_the_day_continues_the_next_morning(m100) -> None:
    # One request a day on average over a one-hour working day: request k falls on about
    # day k, always between 10:00 and 11:00.
    reqs = generate_requests(_net([1, 1, 1]), m100, 200, 3, requests_per_day=1.0,
                             working_hours=(10.0, 11.0))
    release = np.array([r.release_s for r in reqs])
    day = np.floor(release / DAY_S)
    clock = release - day * DAY_S
    assert np.all((clock >= 10 * 3600.0) & (clock < 11 * 3600.0))
    assert 150 <= day[-1] <= 250  # 200 arrivals at one a day: about 200 days
    assert len(set(day.tolist())) > 100


def test_a_stream_past_the_time_bound_is_refused(m100) -> None:
    # A billionth of a request per day: the second is released some 10^13 s later.
    with pytest.raises(ValidationError) as err:
        generate_requests(_net([1, 1, 1]), m100, 2, 0, requests_per_day=1e-9)
    assert str(err.value) == (
        "requests_per_day: got 1e-09; 2 requests at this rate would be released past the "
        "time bound of 1e+10 s"
    )


def test_a_drone_without_payload_levels_carries_nothing(m100) -> None:
    empty = dataclasses.replace(m100, payload_levels_kg=())
    reqs = generate_requests(_net([1, 1, 1]), empty, 30, 2)
    assert {r.payload_kg for r in reqs} == {0.0}
    levels = {r.payload_kg for r in generate_requests(_net([1, 1, 1]), m100, 300, 2)}
    assert levels == set(m100.payload_levels_kg)


def test_only_stations_with_pads_send_and_receive(m100) -> None:
    net = _net([2, 0, 1, 0, 4])
    reqs = generate_requests(net, m100, 400, 11)
    pairs = {(r.source, r.destination) for r in reqs}
    expected = {(a, b) for a in ("W0", "W2", "W4") for b in ("W0", "W2", "W4") if a != b}
    assert pairs == expected  # 400 draws over 6 pairs: every one appears


def test_horizon_covers_the_releases_from_midnight_of_the_first_day() -> None:
    from skyroute.model.request import Request

    reqs = [Request("b", "A", "B", 100_000.0), Request("a", "A", "B", 90_000.0),
            Request("c", "A", "B", 200_000.0), Request("d", "A", "B", 150_000.0)]
    # first release 90000 s is on day 1 (86400 s); last 200000 s plus a day of slack
    assert horizon_s(reqs) == (86_400.0, 286_400.0)
    assert horizon_s(reqs, slack_s=10.0) == (86_400.0, 200_010.0)
    assert horizon_s([]) == (0.0, DAY_S)
    assert horizon_s([], slack_s=5.0) == (0.0, 5.0)


def test_releases_fill_the_whole_working_day_and_no_more(m100) -> None:
    # 100 000 requests a day within 08:00-09:00, about 28 a second: the first day's releases
    # run from the first second after 08:00 to the last second before 09:00, never later
    net = _net([1, 1, 1])
    reqs = generate_requests(net, m100, 150_000, 4, requests_per_day=1e5,
                             working_hours=(8.0, 9.0))
    release = np.array([r.release_s for r in reqs])
    day = np.floor(release / DAY_S)
    clock = release - day * DAY_S
    assert clock.min() >= 8 * 3600.0
    assert clock.min() < 8 * 3600.0 + 1.0
    assert clock.max() < 9 * 3600.0
    assert clock.max() > 9 * 3600.0 - 1.0
    # 1.5 days of arrivals: the last request falls on the second day, about half-way
    assert day[-1] == 1.0
    assert 8.4 * 3600.0 < clock[-1] < 8.6 * 3600.0


def test_default_rate_and_working_hours(m100) -> None:
    net = _net([1, 1, 1])
    assert generate_requests(net, m100, 40, 9) == generate_requests(
        net, m100, 40, 9, requests_per_day=200.0, working_hours=(8.0, 18.0))


def test_the_time_bound_is_checked_on_the_last_release(m100) -> None:
    # One request per 10 000 days: the second arrives some 2e9 s in, well within the bound of
    # 1e10 s; the fortieth some 3.5e10 s in, past it
    with pytest.raises(ValidationError) as err:
        generate_requests(_net([1, 1, 1]), m100, 40, 0, requests_per_day=1e-4)
    assert str(err.value) == (
        "requests_per_day: got 0.0001; 40 requests at this rate would be released past the "
        "time bound of 1e+10 s"
    )
