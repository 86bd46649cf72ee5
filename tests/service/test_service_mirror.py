"""The calendar mirror (PostgreSQL): a worker's calendars follow the database row by row.

Every expected state is typed here from the rows the test writes by hand, never taken from
the mirror's own reading of them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from sqlalchemy import Engine, text
from sqlalchemy.orm import sessionmaker

from skyroute.io.geojson import load_network
from skyroute.model.crossings import find_crossings
from skyroute.model.request import Request
from skyroute.service.db import make_engine, read_session
from skyroute.service.migrate import upgrade
from skyroute.service.mirror import CalendarMirror

from .support import GRID_SCALE, one_operator, overlap_count

pytestmark = pytest.mark.xdist_group("service-store")

T0 = 1_800_000_000.0
HEADWAY_S = 5.0
RESERVE = text(
    "INSERT INTO reservations (booking_id, station, pad, start_s, end_s, cancelled) "
    "VALUES (:b, :st, 0, :a, :z, false)"
)
LEG = text(
    "INSERT INTO airspace_legs (booking_id, origin, target, depart_s, arrive_s, cancelled) "
    "VALUES (:b, :o, :t, :a, :z, false)"
)


@pytest.fixture
def engine(pg_database: Callable[[], str]) -> Iterator[Engine]:
    """A migrated PostgreSQL database with operator 1 and bookings ``b1`` .. ``b4``."""
    eng = make_engine(pg_database())
    upgrade(eng)
    with eng.begin() as conn:
        conn.execute(text("INSERT INTO operators (id, name, created_s) VALUES (1, 'acme', 0)"))
        for k in range(1, 5):
            conn.execute(
                text(
                    "INSERT INTO bookings (id, operator_id, status, source, destination, "
                    "payload_kg, release_s, planner, charging, plan_json, created_s) VALUES "
                    "(:id, 1, 'booked', 'S00', 'S22', 0.5, :t, 'optimal', 'full', '{}', 0)"
                ),
                {"id": f"b{k}", "t": T0},
            )
    yield eng
    eng.dispose()


@pytest.fixture
def mirror(grid_path: Path) -> CalendarMirror:
    net = load_network(grid_path).scaled(GRID_SCALE)
    return CalendarMirror(net, find_crossings(net), HEADWAY_S, horizon_s=1e12)


def sync(mirror: CalendarMirror, engine: Engine) -> None:
    with read_session(sessionmaker(engine), snapshot=False) as session:
        mirror.sync(session)


def busy(mirror: CalendarMirror, station: str) -> list[tuple[float, float]]:
    """The pad-0 intervals of ``station`` in the mirror, as offsets from T0 [s]."""
    starts, ends = mirror.pads.busy(mirror.network.index(station), 0)
    return [(a - T0, b - T0) for a, b in zip(starts, ends, strict=True)]


def legs(mirror: CalendarMirror) -> list[tuple[str, float]]:
    return sorted((leg.owner, leg.depart_s - T0) for leg in mirror.air.legs())


def test_a_row_committed_after_a_read_that_missed_it_is_read_next_time(
    engine: Engine, mirror: CalendarMirror
) -> None:
    """A transaction open during a read commits later, after another that began after it:
    its row (the lower id) is still read, and so are a cancellation and a booked leg."""
    sync(mirror, engine)  # the first read loads everything there is: nothing yet
    late = engine.connect()
    late_tx = late.begin()
    late.execute(RESERVE, {"b": "b1", "st": "S00", "a": T0, "z": T0 + 100})  # the lower id
    with engine.begin() as conn:
        conn.execute(RESERVE, {"b": "b2", "st": "S11", "a": T0, "z": T0 + 100})
        conn.execute(LEG, {"b": "b2", "o": "S00", "t": "S10", "a": T0 + 10, "z": T0 + 40})
    sync(mirror, engine)
    assert busy(mirror, "S11") == [(0.0, 100.0)]
    assert busy(mirror, "S00") == []  # not committed yet
    assert legs(mirror) == [("b2", 10.0)]
    late_tx.commit()
    late.close()
    sync(mirror, engine)
    assert busy(mirror, "S00") == [(0.0, 100.0)]
    with engine.begin() as conn:
        conn.execute(text("UPDATE reservations SET cancelled = true WHERE booking_id = 'b2'"))
        conn.execute(text("UPDATE airspace_legs SET cancelled = true WHERE booking_id = 'b2'"))
        # a new row reusing the freed pad, read in the same sync as the cancellation
        conn.execute(RESERVE, {"b": "b3", "st": "S11", "a": T0 + 50, "z": T0 + 150})
    sync(mirror, engine)
    assert busy(mirror, "S11") == [(50.0, 150.0)]
    assert busy(mirror, "S00") == [(0.0, 100.0)]
    assert legs(mirror) == []
    assert mirror.full_loads == 1  # all of it followed row by row


def test_rows_of_another_network_and_old_rows_are_left_out(
    engine: Engine, grid_path: Path
) -> None:
    net = load_network(grid_path).scaled(GRID_SCALE)
    mirror = CalendarMirror(net, find_crossings(net), HEADWAY_S, horizon_s=3600.0)
    with engine.begin() as conn:
        conn.execute(RESERVE, {"b": "b1", "st": "ELSEWHERE", "a": T0, "z": T0 + 100})
        conn.execute(RESERVE, {"b": "b1", "st": "S01", "a": T0 - 7300, "z": T0 - 7200})
        conn.execute(RESERVE, {"b": "b1", "st": "S01", "a": T0, "z": T0 + 100})
        conn.execute(LEG, {"b": "b1", "o": "S00", "t": "ELSEWHERE", "a": T0, "z": T0 + 9})
    with read_session(sessionmaker(engine), snapshot=False) as session:
        mirror.sync(session, now_s=T0)
    assert busy(mirror, "S01") == [(0.0, 100.0)]  # the one that ended 2 h ago is not kept
    assert len(list(mirror.pads.reservations())) == 1
    assert legs(mirror) == []


def test_held_stops_are_matched_when_read_back_evicted_by_a_rival_and_dropped(
    engine: Engine, mirror: CalendarMirror
) -> None:
    sync(mirror, engine)
    s00, s22, s11 = (mirror.network.index(s) for s in ("S00", "S22", "S11"))
    with mirror.lock:
        epoch = mirror.epoch
        mine = mirror.pads.reserve(s00, 0, T0, T0 + 100, "b1").id
        mirror.hold("b1", [(mine, (s00, 0, T0, T0 + 100))], flights=False)
        lost = mirror.pads.reserve(s22, 0, T0, T0 + 100, "b2").id
        mirror.hold("b2", [(lost, (s22, 0, T0, T0 + 100))], flights=False)
        gone = mirror.pads.reserve(s11, 0, T0, T0 + 100, "b3").id
        mirror.hold("b3", [(gone, (s11, 0, T0, T0 + 100))], flights=False)
    with engine.begin() as conn:
        conn.execute(RESERVE, {"b": "b1", "st": "S00", "a": T0, "z": T0 + 100})  # b1 commits
        conn.execute(RESERVE, {"b": "b4", "st": "S22", "a": T0 + 50, "z": T0 + 150})  # b4 wins
    sync(mirror, engine)
    assert busy(mirror, "S00") == [(0.0, 100.0)]  # b1's committed row is its held stop
    assert busy(mirror, "S22") == [(50.0, 150.0)]  # b2's held stop gave way to b4's row
    mirror.drop("b2", epoch)  # b2's write is refused: nothing left to release
    mirror.drop("b3", epoch)  # b3's write fails: its stop is released
    assert busy(mirror, "S22") == [(50.0, 150.0)]
    assert busy(mirror, "S11") == []
    assert mirror.full_loads == 1
    with engine.begin() as conn:  # and b1's row, cancelled, frees its stop
        conn.execute(text("UPDATE reservations SET cancelled = true WHERE booking_id = 'b1'"))
    sync(mirror, engine)
    assert busy(mirror, "S00") == []


def test_a_plan_made_against_a_copy_is_adopted_only_if_nothing_took_its_pad_or_air(
    engine: Engine, mirror: CalendarMirror
) -> None:
    sync(mirror, engine)
    s00, s11 = mirror.network.index("S00"), mirror.network.index("S11")
    k = mirror.network.segment_index(s00, mirror.network.index("S10"))
    pads, _air = mirror.copy()
    pads.reserve(s00, 0, T0, T0 + 100)  # a copy: the mirror does not see it
    assert busy(mirror, "S00") == []
    with engine.begin() as conn:  # meanwhile another worker commits on S00
        conn.execute(RESERVE, {"b": "b4", "st": "S00", "a": T0 + 90, "z": T0 + 200})
        conn.execute(LEG, {"b": "b4", "o": "S10", "t": "S00", "a": T0 + 300, "z": T0 + 330})
    sync(mirror, engine)
    assert mirror.adopt("b1", [(s00, 0, T0, T0 + 100)], None) is None
    assert mirror.adopt("b2", [(s11, 0, T0, T0 + 100)], [(k, T0 + 310, T0 + 340)]) is None
    assert busy(mirror, "S00") == [(90.0, 200.0)]  # nothing of either was added
    assert busy(mirror, "S11") == []
    assert legs(mirror) == [("b4", 300.0)]
    epoch = mirror.adopt("b3", [(s11, 0, T0, T0 + 100)], [(k, T0 + 400, T0 + 430)])
    assert epoch == mirror.epoch
    assert busy(mirror, "S11") == [(0.0, 100.0)]
    assert legs(mirror) == [("b3", 400.0), ("b4", 300.0)]
    mirror.drop("b3", epoch)  # its write failed
    assert busy(mirror, "S11") == []
    assert legs(mirror) == [("b4", 300.0)]


def test_two_workers_plan_around_each_other_and_a_cancellation(
    pg_database: Callable[[], str], grid_path: Path
) -> None:
    """Two workers' mirrors over one database: each books around what the other committed,
    with no refused attempt, and a cancellation on one frees the pad for the other."""
    from skyroute.service.booking import book, cancel
    from skyroute.service.planning import Order

    url = pg_database()
    state, engine, sessions, operator_id = one_operator(url, grid_path)
    one, two = (
        CalendarMirror(state.network, state.crossings, HEADWAY_S, horizon_s=1e12)
        for _ in range(2)
    )
    release = time.time() + 3600.0
    order = Order(Request("x", "S00", "S22", release, 0.5))
    first = book(sessions, state, operator_id, order, mirror=one)
    second = book(sessions, state, operator_id, order, mirror=two)
    third = book(sessions, state, operator_id, order, mirror=one)
    held = [
        {(r.station, r.pad, r.start_s) for r in b.booking.reservations}
        for b in (first, second, third)
    ]
    assert all(held), "the grid at this scale must make the drone stop"
    for a, b in ((0, 1), (1, 2), (0, 2)):
        assert not held[a] & held[b]
    assert (first.attempts, second.attempts, third.attempts) == (1, 1, 1)
    cancel(sessions, operator_id, first.booking.id)
    again = book(sessions, state, operator_id, order, mirror=two)
    assert again.attempts == 1
    assert {(r.station, r.pad, r.start_s) for r in again.booking.reservations} == held[0]
    engine.dispose()
    assert overlap_count(url) == 0


def test_a_shared_airspace_copy_and_its_source_each_see_only_their_own_legs(
    grid_path: Path,
) -> None:
    from skyroute.service.mirror import SharedAirspace

    net = load_network(grid_path).scaled(GRID_SCALE)
    source = SharedAirspace.empty(net, find_crossings(net), HEADWAY_S)
    # S00 -> S11 crosses S10 -> S01 mid-square: both legs use the crossing's point list
    diagonal = net.segment_index(net.index("S00"), net.index("S11"))
    other = net.segment_index(net.index("S10"), net.index("S01"))
    source.book("a", [(diagonal, T0, T0 + 60)])
    copy = source.share()
    # the source writes the shared lists first, then the copy
    source.book("c", [(other, T0 + 300, T0 + 360), (diagonal, T0 + 200, T0 + 260)])
    copy.book("b", [(diagonal, T0 + 100, T0 + 160)])

    def owners(air: SharedAirspace) -> list[str]:
        a, b = min(diagonal_ends), max(diagonal_ends)
        return sorted(o for *_t, o in air.corridor_passes(a, b, -math.inf, math.inf))

    diagonal_ends = (net.index("S00"), net.index("S11"))
    assert owners(source) == ["a", "c"]
    assert owners(copy) == ["a", "b"]
    s00 = net.index("S00")
    assert [o for _t, o in copy.point_passes(s00, -math.inf, math.inf)] == ["a", "b"]
    assert [o for _t, o in source.point_passes(s00, -math.inf, math.inf)] == ["a", "c"]


def test_a_shared_copy_on_flight_levels_keeps_each_direction_its_own(grid_path: Path) -> None:
    """With two levels a corridor's directions are two resources; a copy booking the
    direction u -> v with u > v must not write into its source's list."""
    from skyroute.model.levels import corridor_key, levelled
    from skyroute.service.mirror import SharedAirspace

    net = levelled(load_network(grid_path).scaled(GRID_SCALE), 2)
    u, v = net.index("S11"), net.index("S00")
    assert u > v
    assert corridor_key(net, u, v) == (u, v)
    back = net.segment_index(u, v)
    source = SharedAirspace.empty(net, find_crossings(net), HEADWAY_S)
    source.book("a", [(back, T0, T0 + 60)])
    copy = source.share()
    copy.book("b", [(back, T0 + 100, T0 + 160)])
    assert [o for *_t, o in source.corridor_passes(u, v, -math.inf, math.inf)] == ["a"]
    assert [o for *_t, o in copy.corridor_passes(u, v, -math.inf, math.inf)] == ["a", "b"]
