"""The storage layer without HTTP: the database calendar, the schema's constraint, the lock."""

from __future__ import annotations

import random
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import exc, text
from sqlalchemy.orm import sessionmaker

from skyroute.io.geojson import load_network
from skyroute.model.drones import get_drone
from skyroute.model.evaluate import Context
from skyroute.model.pads import MemoryPadCalendar
from skyroute.model.request import Request
from skyroute.planners import get_planner
from skyroute.service.calendar import DatabasePadCalendar
from skyroute.service.db import make_engine, write_session
from skyroute.service.migrate import current_revision, head_revision, upgrade
from skyroute.service.tables import PadReservation

from .support import GRID_SCALE, one_operator, overlap_count

pytestmark = pytest.mark.xdist_group("service-store")

T0 = 1_800_000_000.0


def fresh(kind: str, tmp_path: Path, request: pytest.FixtureRequest) -> str:
    if kind == "sqlite":
        return f"sqlite:///{tmp_path / 'store.db'}"
    make: Callable[[], str] = request.getfixturevalue("pg_database")
    return make()


@pytest.fixture(params=["sqlite", "postgresql"])
def engine_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    return fresh(request.param, tmp_path, request)


def test_migrations_bring_an_empty_database_to_head_and_are_idempotent(engine_url: str) -> None:
    engine = make_engine(engine_url)
    assert current_revision(engine) is None
    upgrade(engine)
    upgrade(engine)
    assert current_revision(engine) == head_revision()
    engine.dispose()


def test_database_calendar_plans_like_the_memory_calendar(engine_url: str, grid_path: Path) -> None:
    """The same reservations in the database and in memory give the same plans."""
    net = load_network(grid_path).scaled(GRID_SCALE)
    drone = get_drone("m200v2")
    engine = make_engine(engine_url)
    upgrade(engine)
    sessions = sessionmaker(engine, expire_on_commit=False)
    rng = random.Random(3)
    memory = MemoryPadCalendar.for_network(net.pads)
    with write_session(sessions) as session:
        db = DatabasePadCalendar(session, net)
        for _ in range(300):
            station = rng.randrange(9)
            start = T0 + rng.uniform(0, 40_000)
            end = start + rng.uniform(300, 1500)
            try:
                memory.reserve(station, 0, start, end)
            except ValueError:
                continue
            db.reserve(station, 0, start, end)
        db.write()
    with sessions() as session:
        db = DatabasePadCalendar(session, net, since_s=T0)
        assert len(list(db.reservations())) == len(list(memory.reservations())) > 100
        for _ in range(200):
            station, t, d = rng.randrange(9), T0 + rng.uniform(0, 40_000), rng.uniform(1, 2000)
            assert db.earliest_start(station, t, d) == memory.earliest_start(station, t, d)
        ctx = Context(net, drone)
        for name in ("optimal", "los", "dijkstra", "exhaustive"):
            for k in range(5):
                req = Request(f"r{k}", "S00", "S22", T0 + 5000.0 * k, 0.5)
                a = get_planner(name).plan(ctx.with_calendar(db), req)
                b = get_planner(name).plan(ctx.with_calendar(memory), req)
                assert a.legs == b.legs, name
    engine.dispose()


def test_the_schema_refuses_an_overlap(engine_url: str) -> None:
    """PostgreSQL's exclusion constraint, SQLite's triggers: no writer can commit an overlap."""
    engine = make_engine(engine_url)
    upgrade(engine)
    insert = text(
        "INSERT INTO reservations (station, pad, start_s, end_s, cancelled) "
        "VALUES (:st, :pad, :a, :b, :c)"
    )

    def add(a: float, b: float, pad: int = 0, cancelled: bool = False) -> None:
        with engine.begin() as conn:
            conn.execute(insert, {"st": "S11", "pad": pad, "a": a, "b": b, "c": cancelled})

    add(T0, T0 + 100.25)
    add(T0 + 100.25, T0 + 200)  # touching: [a, b) ranges do not overlap
    add(T0 + 50, T0 + 150, pad=1)  # another pad
    add(T0 + 50, T0 + 150, cancelled=True)  # a cancelled row holds nothing
    for a, b in [(T0 + 50, T0 + 60), (T0 - 10, T0 + 0.000001), (T0 + 100.2499999, T0 + 101)]:
        with pytest.raises(exc.IntegrityError, match="reservations_no_overlap"):
            add(a, b)
    # nor by moving or reviving a row
    moves = [
        "UPDATE reservations SET cancelled = false WHERE cancelled",
        f"UPDATE reservations SET start_s = {T0 + 90} WHERE start_s = {T0 + 100.25}",
        "UPDATE reservations SET pad = 0 WHERE pad = 1",
    ]
    for sql in moves:
        with (
            pytest.raises(exc.IntegrityError, match="reservations_no_overlap"),
            engine.begin() as conn,
        ):
            conn.execute(text(sql))
    assert overlap_count(engine_url) == 0
    engine.dispose()


def test_sqlite_write_transactions_take_the_lock_at_begin(tmp_path: Path) -> None:
    """A second writer cannot even begin while the first holds the lock (BEGIN IMMEDIATE)."""
    url = f"sqlite:///{tmp_path / 'lock.db'}"
    upgrade(make_engine(url))
    first = sessionmaker(make_engine(url))
    second = sessionmaker(make_engine(url, busy_timeout_s=0.3))
    holding, release = threading.Event(), threading.Event()

    def hold() -> None:
        with write_session(first):  # no statement yet: only the BEGIN
            holding.set()
            release.wait()

    thread = threading.Thread(target=hold)
    thread.start()
    try:
        assert holding.wait()
        t = time.monotonic()
        with pytest.raises(exc.OperationalError, match="locked"), write_session(second):
            pass
        assert time.monotonic() - t >= 0.25  # it waited for the busy timeout
    finally:
        release.set()
        thread.join()
    with write_session(second) as session:  # free again
        session.add(PadReservation(station="S00", pad=0, start_s=1.0, end_s=2.0, cancelled=False))


def test_background_traffic_is_written_once_per_day(engine_url: str, grid_path: Path) -> None:
    from skyroute.model.pads import add_background_traffic
    from skyroute.service.background import DAY_S, fill_background

    net = load_network(grid_path)
    engine = make_engine(engine_url)
    upgrade(engine)
    sessions = sessionmaker(engine, expire_on_commit=False)
    now = T0 + 1234.0
    threads = [
        threading.Thread(target=fill_background, args=(engine, sessions, net, 0.3, 5, now))
        for _ in range(3)
    ]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert fill_background(engine, sessions, net, 0.3, 5, now) == 0
    day = int(now // DAY_S)
    expected = 0
    for d in (day, day + 1):
        memory = MemoryPadCalendar.for_network(net.pads)
        expected += add_background_traffic(
            memory, 5 * 100_003 + d, 0.3, (d * DAY_S, (d + 1) * DAY_S)
        )
    with sessions() as session:
        rows = session.query(PadReservation).all()
    assert len(rows) == expected > 50
    assert all(r.booking_id is None for r in rows)
    engine.dispose()
    assert overlap_count(engine_url) == 0


@pytest.mark.parametrize(
    ("kind", "mirrored"), [("sqlite", False), ("postgresql", False), ("postgresql", True)]
)
@pytest.mark.parametrize("attempts", [1, 2])
def test_a_conflict_is_replanned_or_refused(
    kind: str,
    mirrored: bool,
    attempts: int,
    tmp_path: Path,
    request: pytest.FixtureRequest,
    grid_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A concurrent transaction takes the pad this booking planned on while it plans.

    The booking plans against a snapshot without the other's row, its write waits for the
    other transaction (PostgreSQL: the row lock; SQLite: the write lock), then the schema's
    guard refuses it (the exclusion constraint; the trigger); with one attempt it is refused
    (503 in the API), with two it is planned again against the new state. ``mirrored``: the
    booking plans against a worker's calendar mirror, which read the database while the
    rival's transaction was open, so the re-plan must find the rival's row committed since.
    """
    from skyroute.service.booking import BookingConflict, book
    from skyroute.service.mirror import CalendarMirror
    from skyroute.service.planning import Order

    url = fresh(kind, tmp_path, request)
    state, engine, sessions, operator_id = one_operator(url, grid_path, attempts)
    mirror = (
        CalendarMirror(state.network, state.crossings, state.settings.headway_s, horizon_s=1e12)
        if mirrored
        else None
    )
    order = Order(Request("x", "S00", "S22", T0, 0.5))
    alone = state.plan(order, MemoryPadCalendar.for_network(state.network.pads))
    stop = alone.stops[0]
    taken, planned = threading.Event(), threading.Event()
    plan = type(state).plan

    def plan_and_tell(self: Any, *args: Any, **kwargs: Any) -> Any:
        out = plan(self, *args, **kwargs)
        planned.set()  # the booking's snapshot was read, without the rival's row
        return out

    monkeypatch.setattr(type(state), "plan", plan_and_tell)

    def rival() -> None:
        with write_session(sessions) as session:
            session.add(
                PadReservation(
                    station=stop.station,
                    pad=stop.pad,
                    start_s=stop.charge_start_s,
                    end_s=stop.depart_s,
                    cancelled=False,
                )
            )
            session.flush()
            taken.set()
            # Commit only once the booking has planned without this row: its write then
            # waits for this transaction or meets the committed row, and the guard refuses it.
            planned.wait()

    thread = threading.Thread(target=rival)
    thread.start()
    assert taken.wait()
    try:
        if attempts == 1:
            with pytest.raises(BookingConflict, match="after 1 attempts"):
                book(sessions, state, operator_id, order, mirror=mirror)
        else:
            result = book(sessions, state, operator_id, order, mirror=mirror)
            assert result.attempts == 2
            held = [(r.station, r.pad, r.start_s) for r in result.booking.reservations]
            assert (stop.station, stop.pad, stop.charge_start_s) not in held
    finally:
        planned.set()
        thread.join()
    engine.dispose()
    assert overlap_count(url) == 0


def test_cancelling_is_refused_from_the_release_on(tmp_path: Path, grid_path: Path) -> None:
    """A booking may be cancelled until its release; at and after it the flight has started."""
    from skyroute.service.booking import BookingStarted, book, cancel, get_booking
    from skyroute.service.planning import Order

    url = f"sqlite:///{tmp_path / 'store.db'}"
    state, engine, sessions, operator_id = one_operator(url, grid_path)
    first = book(sessions, state, operator_id, Order(Request("a", "S00", "S22", T0, 0.5)))
    second = book(sessions, state, operator_id, Order(Request("b", "S00", "S22", T0, 0.5)))
    for now in (T0, T0 + 1.0):
        with pytest.raises(BookingStarted, match=f"booking {first.booking.id}: its flight "
                           r"started at 2027-01-15T08:00:00\+00:00"):
            cancel(sessions, operator_id, first.booking.id, now_s=now)
    with sessions() as session:
        kept = get_booking(session, operator_id, first.booking.id)
        assert kept.status == "booked"
        assert not any(r.cancelled for r in kept.reservations)
    done = cancel(sessions, operator_id, second.booking.id, now_s=T0 - 1.0)
    assert done.status == "cancelled"
    assert done.cancelled_s == T0 - 1.0
    assert all(r.cancelled for r in done.reservations)
    # a cancelled booking stays cancelled (idempotent), even once its release has passed
    assert cancel(sessions, operator_id, second.booking.id, now_s=T0 + 5.0).status == "cancelled"
    engine.dispose()
