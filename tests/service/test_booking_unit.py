"""Bookings without HTTP (skyroute.service.booking): what a booking stores and what it refuses.

Every test books on a fresh SQLite database over the small grid network of
``support.write_grid_network`` (nine stations about 400 m apart, one pad each, and an island
no segment reaches). At the grid's scale of 25 a trip across the grid needs charging stops,
so a booking holds pads; a trip to a neighbour at scale 1 holds none. Only the module's
public functions are called, so the tests hold whatever the inside of a booking looks like.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from sqlalchemy import Connection, Engine
from sqlalchemy.orm import Session, sessionmaker

from skyroute.errors import ValidationError
from skyroute.model.request import Request
from skyroute.service.booking import (
    BookingConflict,
    BookingNotFound,
    BookingStarted,
    BookResult,
    Undeliverable,
    book,
    cancel,
    check_booking_id,
    check_release,
    get_booking,
    list_bookings,
    plan_of,
    query_reservations,
)
from skyroute.service.db import make_engine, write_session
from skyroute.service.migrate import upgrade
from skyroute.service.mirror import CalendarMirror
from skyroute.service.planning import Order, PlanningState
from skyroute.service.settings import ServiceSettings
from skyroute.service.tables import Booking, Operator, PadReservation

from .support import GRID_SCALE

HOUR = 3600.0


def _fresh(url: str) -> Iterator[sessionmaker[Session]]:
    """A migrated database at ``url`` with operators 1 and 2, disposed of afterwards."""
    # a short lock wait: a booking left holding the write lock fails the test in seconds
    engine = make_engine(url, busy_timeout_s=2.0)
    upgrade(engine)
    sessions = sessionmaker(engine, expire_on_commit=False)
    with write_session(sessions) as session:
        session.add_all([Operator(id=1, name="one", created_s=0.0),
                         Operator(id=2, name="two", created_s=0.0)])
    yield sessions
    engine.dispose()


@pytest.fixture
def factory(tmp_path: Path) -> Iterator[sessionmaker[Session]]:
    yield from _fresh(f"sqlite:///{tmp_path / 'book.db'}")


def _state(db: str, grid: Path, scale: float, **kw: object) -> PlanningState:
    return PlanningState.from_settings(
        ServiceSettings(db_url=db, network=str(grid), distance_scale=scale,  # type: ignore[arg-type]
                        max_attempts=2, busy_timeout_s=2.0, **kw)
    )


@pytest.fixture
def near(grid_path: Path, tmp_path: Path) -> PlanningState:
    """The grid at scale 1: every neighbour is a short direct flight."""
    return _state(f"sqlite:///{tmp_path / 'book.db'}", grid_path, 1.0)


@pytest.fixture
def far(grid_path: Path, tmp_path: Path) -> PlanningState:
    """The grid at its scale of 25: across it, a plan must stop to charge."""
    return _state(f"sqlite:///{tmp_path / 'book.db'}", grid_path, GRID_SCALE)


def _order(src: str = "S00", dst: str = "S01", release: float | None = None,
           payload: float = 0.5, planner: str = "optimal") -> Order:
    t = time.time() + HOUR if release is None else release
    return Order(Request("ignored", src, dst, t, payload), planner, "full")


def _count(factory: sessionmaker[Session], table: type) -> int:
    with factory() as session:
        return session.query(table).count()


# ------------------------------------------------------------------ booking
def test_a_booking_stores_the_order_and_its_plan(factory, near) -> None:
    order = _order()
    before = time.time()
    r = book(factory, near, 1, order)
    took_ms = (time.time() - before) * 1000.0
    assert r.created
    assert r.attempts == 1
    assert set(r.timings_ms) == {"lock", "read", "plan", "write"}
    assert all(v >= 0.0 for v in r.timings_ms.values())
    # the parts of the call it times add up to no more than the call
    assert sum(r.timings_ms.values()) <= took_ms
    b = r.booking
    assert len(b.id) == 32
    check_booking_id(b.id)
    assert (b.operator_id, b.status, b.source, b.destination) == (1, "booked", "S00", "S01")
    assert (b.payload_kg, b.release_s) == (0.5, order.request.release_s)
    assert (b.planner, b.charging, b.idempotency_key, b.cancelled_s) == ("optimal", "full",
                                                                         None, None)
    assert before <= b.created_s <= time.time()
    plan = plan_of(b)
    assert plan["status"] == "delivered"
    assert plan["request"] == b.id  # the plan is of the booking, not of the caller's id
    assert plan["route"] == ["S00", "S01"]
    # the database has it, as the caller sees it
    with factory() as session:
        stored = get_booking(session, 1, b.id)
        assert (stored.source, stored.destination, stored.status) == ("S00", "S01", "booked")
        assert stored.plan_json == b.plan_json


def test_a_booking_holds_the_pads_of_its_charging_stops(factory, far) -> None:
    r = book(factory, far, 1, _order("S00", "S22", payload=0.0))
    plan = plan_of(r.booking)
    stops = [leg for leg in plan["legs"] if leg["kind"] == "stop" and leg["charge_s"] > 0]
    assert stops, "the trip across the grid at scale 25 must charge on the way"
    held = sorted((x.station, x.pad, x.start_s, x.end_s) for x in r.booking.reservations)
    assert held == sorted(
        (s["station"], s["pad"], s["arrive_s"] + s["wait_s"], s["depart_s"]) for s in stops
    )
    with factory() as session:
        rows = query_reservations(session)
    assert sorted((row.station, row.pad, row.start_s, row.end_s) for row, _ in rows) == held
    assert {op for _, op in rows} == {1}
    assert all(row.booking_id == r.booking.id for row, _ in rows)


def test_a_second_booking_plans_around_the_first(factory, far) -> None:
    first = book(factory, far, 1, _order("S00", "S22", payload=0.0, release=time.time() + HOUR))
    second = book(factory, far, 2, _order("S00", "S22", payload=0.0,
                                          release=first.booking.release_s))
    a = {(x.station, x.pad): (x.start_s, x.end_s) for x in first.booking.reservations}
    for x in second.booking.reservations:
        if (x.station, x.pad) in a:
            s, e = a[(x.station, x.pad)]
            assert x.end_s <= s or x.start_s >= e  # no pad is held twice at once


def test_idempotent_replay_and_a_reused_key(factory, near) -> None:
    order = _order()
    first = book(factory, near, 1, order, idempotency_key="k-1")
    again = book(factory, near, 1, order, idempotency_key="k-1")
    assert first.created
    assert again.created is False
    assert again.attempts == 1
    assert set(again.timings_ms) == {"lock", "read", "plan", "write"}
    assert again.booking.id == first.booking.id
    assert again.booking.idempotency_key == "k-1"
    assert _count(factory, Booking) == 1
    # another operator's key is its own
    other = book(factory, near, 2, order, idempotency_key="k-1")
    assert other.created
    assert other.booking.id != first.booking.id
    # each operator's replay finds its own booking under the shared key
    assert book(factory, near, 2, order, idempotency_key="k-1").booking.id == other.booking.id
    assert book(factory, near, 1, order, idempotency_key="k-1").booking.id == first.booking.id
    changed = Order(Request("x", "S00", "S10", order.request.release_s, 0.5), "optimal", "full")
    with pytest.raises(ValidationError) as err:
        book(factory, near, 1, changed, idempotency_key="k-1")
    assert str(err.value) == (
        f"Idempotency-Key: 'k-1' was used for booking {first.booking.id} with another body; "
        "expected the same body or a new key"
    )
    for field_change in (
        Order(Request("x", "S00", "S01", order.request.release_s, 0.0), "optimal", "full"),
        Order(Request("x", "S00", "S01", order.request.release_s + 1.0, 0.5), "optimal", "full"),
        Order(Request("x", "S10", "S01", order.request.release_s, 0.5), "optimal", "full"),
        Order(order.request, "dijkstra", "full"),
        Order(order.request, "optimal", "partial"),
    ):
        with pytest.raises(ValidationError, match="with another body"):
            book(factory, near, 1, field_change, idempotency_key="k-1")
    assert _count(factory, Booking) == 2


def test_an_undeliverable_order_writes_nothing(factory, near) -> None:
    with pytest.raises(Undeliverable) as err:
        book(factory, near, 1, _order("S00", "ISLAND"))
    assert str(err.value) == f"not deliverable: {err.value.plan.reason}"
    assert not err.value.plan.delivered
    assert _count(factory, Booking) == 0
    assert _count(factory, PadReservation) == 0


def test_a_bad_order_writes_nothing(factory, near) -> None:
    with pytest.raises(ValidationError, match="planner: unknown name 'nope'"):
        book(factory, near, 1, _order(planner="nope"))
    with pytest.raises(ValidationError, match=r"^release_s: got "):
        book(factory, near, 1, _order(release=time.time() - HOUR))
    assert _count(factory, Booking) == 0


def test_check_release_allows_the_tolerance_and_no_more() -> None:
    check_release(1040.0, 1100.0, 60.0)  # exactly the tolerance in the past
    check_release(5000.0, 1100.0, 0.0)  # the future
    with pytest.raises(ValidationError) as err:
        check_release(1000.0, 1100.0, 60.0)
    assert str(err.value) == (
        "release_s: got 1000.000 (1970-01-01T00:16:40+00:00), earlier than now 1100.000 "
        "(1970-01-01T00:18:20+00:00) by 100 s; expected a release no more than 60 s in the past"
    )
    with pytest.raises(ValidationError):
        check_release(1039.999, 1100.0, 60.0)


# ------------------------------------------------------------------ reading
def test_get_booking_is_the_callers_only(factory, near) -> None:
    b = book(factory, near, 1, _order()).booking
    with factory() as session:
        assert get_booking(session, 1, b.id).id == b.id
        with pytest.raises(BookingNotFound) as err:
            get_booking(session, 2, b.id)
        assert str(err.value) == f"booking: no booking {b.id!r} of yours"
        missing = "0" * 32
        with pytest.raises(BookingNotFound) as err:
            get_booking(session, 1, missing)
        assert str(err.value) == f"booking: no booking {missing!r} of yours"


@pytest.mark.parametrize("bad", ["xyz", "A" * 32, "0" * 31, "0" * 33, "0" * 31 + "\x00",
                                 "0" * 31 + "g"])
def test_an_id_no_booking_can_have_is_refused(bad: str) -> None:
    with pytest.raises(BookingNotFound) as err:
        check_booking_id(bad)
    assert str(err.value) == (
        f"booking: no booking {bad!r} of yours (ids are 32 hexadecimal digits)"
    )


def test_a_long_bad_id_is_shown_cut_at_64_characters() -> None:
    with pytest.raises(BookingNotFound) as err:
        check_booking_id("z" * 65)
    shown = "z" * 64 + "..."
    assert str(err.value) == (
        f"booking: no booking {shown!r} of yours (ids are 32 hexadecimal digits)"
    )
    with pytest.raises(BookingNotFound) as err:
        check_booking_id("z" * 64)
    assert str(err.value) == (
        f"booking: no booking {'z' * 64!r} of yours (ids are 32 hexadecimal digits)"
    )


def test_list_bookings_oldest_first_by_status_and_limit(factory, near) -> None:
    t = time.time() + HOUR
    ids = [book(factory, near, 1, _order("S00", "S01", release=t + 100.0 * k)).booking.id
           for k in range(3)]
    book(factory, near, 2, _order("S00", "S01", release=t + 900.0))
    cancel(factory, 1, ids[1])
    with factory() as session:
        assert [b.id for b in list_bookings(session, 1)] == ids
        assert [b.id for b in list_bookings(session, 1, status="cancelled")] == [ids[1]]
        assert [b.id for b in list_bookings(session, 1, status="booked")] == [ids[0], ids[2]]
        assert [b.id for b in list_bookings(session, 1, limit=2)] == ids[:2]
        assert len(list_bookings(session, 2)) == 1


# ------------------------------------------------------------------ cancelling
def test_cancel_frees_the_pads_and_is_idempotent(factory, far) -> None:
    r = book(factory, far, 1, _order("S00", "S22", payload=0.0))
    assert r.booking.reservations
    now = time.time()
    done = cancel(factory, 1, r.booking.id, now_s=now)
    assert (done.status, done.cancelled_s) == ("cancelled", now)
    assert all(x.cancelled for x in done.reservations)
    with factory() as session:
        assert query_reservations(session) == []
        assert get_booking(session, 1, r.booking.id).status == "cancelled"
    again = cancel(factory, 1, r.booking.id, now_s=now + 10.0)
    assert (again.status, again.cancelled_s) == ("cancelled", now)  # unchanged
    # the freed pads take the same trip again
    book(factory, far, 2, _order("S00", "S22", payload=0.0, release=r.booking.release_s))


def test_a_started_flight_cannot_be_cancelled(factory, near) -> None:
    r = book(factory, near, 1, _order(release=time.time() + 30.0))
    release = r.booking.release_s
    with pytest.raises(BookingStarted) as err:
        cancel(factory, 1, r.booking.id, now_s=release)  # released this very second
    assert err.value.booking_id == r.booking.id
    assert err.value.start_s == release
    with pytest.raises(BookingStarted) as err:
        cancel(factory, 1, r.booking.id, now_s=release + 125.0)
    assert str(err.value).endswith(
        f"(release_s {release:.0f}), 125 s ago; a started flight keeps its pads until it lands "
        "and cannot be cancelled"
    )
    assert str(err.value).startswith(f"booking {r.booking.id}: its flight started at ")
    with factory() as session:
        assert get_booking(session, 1, r.booking.id).status == "booked"
    assert cancel(factory, 1, r.booking.id, now_s=release - 0.5).status == "cancelled"


def test_cancel_of_another_operators_booking_is_not_found(factory, near) -> None:
    r = book(factory, near, 1, _order())
    with pytest.raises(BookingNotFound):
        cancel(factory, 2, r.booking.id)
    with factory() as session:
        assert get_booking(session, 1, r.booking.id).status == "booked"


# ------------------------------------------------------------------ reservations
def test_query_reservations_by_station_and_window(factory) -> None:
    with write_session(factory) as session:
        session.add_all([
            PadReservation(station="S00", pad=0, start_s=100.0, end_s=200.0, cancelled=False),
            PadReservation(station="S00", pad=1, start_s=150.0, end_s=250.0, cancelled=False),
            PadReservation(station="S11", pad=0, start_s=300.0, end_s=400.0, cancelled=False),
            PadReservation(station="S11", pad=0, start_s=50.0, end_s=60.0, cancelled=True),
        ])

    def spans(**kw: object) -> list[tuple[str, int, float]]:
        with factory() as session:
            return [(r.station, r.pad, r.start_s) for r, op in query_reservations(session, **kw)]

    assert spans() == [("S00", 0, 100.0), ("S00", 1, 150.0), ("S11", 0, 300.0)]
    assert spans(station="S11") == [("S11", 0, 300.0)]
    # [from, to) overlaps a reservation [start, end) when end > from and start < to
    assert spans(from_s=200.0) == [("S00", 1, 150.0), ("S11", 0, 300.0)]
    assert spans(from_s=199.0, to_s=300.0) == [("S00", 0, 100.0), ("S00", 1, 150.0)]
    assert spans(to_s=100.0) == []
    assert spans(to_s=100.5) == [("S00", 0, 100.0)]
    assert spans(limit=1) == [("S00", 0, 100.0)]
    with factory() as session:
        assert {op for _, op in query_reservations(session)} == {None}  # no booking owns them


def test_reservations_are_listed_by_station_pad_and_start(factory) -> None:
    with write_session(factory) as session:
        session.add_all([
            PadReservation(station="S11", pad=0, start_s=10.0, end_s=20.0, cancelled=False),
            PadReservation(station="S00", pad=1, start_s=150.0, end_s=160.0, cancelled=False),
            PadReservation(station="S00", pad=0, start_s=300.0, end_s=310.0, cancelled=False),
            PadReservation(station="S00", pad=0, start_s=100.0, end_s=110.0, cancelled=False),
        ])
    with factory() as session:
        got = [(r.station, r.pad, r.start_s) for r, _ in query_reservations(session)]
    assert got == [("S00", 0, 100.0), ("S00", 0, 300.0), ("S00", 1, 150.0), ("S11", 0, 10.0)]


def test_a_new_key_makes_a_new_booking(factory, near) -> None:
    first = book(factory, near, 1, _order("S00", "S01"), idempotency_key="a")
    second = book(factory, near, 1, _order("S10", "S11"), idempotency_key="b")
    assert second.created
    assert second.booking.id != first.booking.id
    assert (second.booking.source, second.booking.idempotency_key) == ("S10", "b")
    # a replay finds the booking of its own key, not the operator's first one
    again = book(factory, near, 1, _order("S10", "S11", release=second.booking.release_s),
                 idempotency_key="b")
    assert (again.created, again.booking.id) == (False, second.booking.id)


def test_cancel_frees_the_booked_airspace_of_that_booking_only(factory, near) -> None:
    from skyroute.service.tables import AirspaceInterval, AirspaceLeg

    a = book(factory, near, 1, _order("S00", "S01")).booking
    b = book(factory, near, 1, _order("S10", "S11")).booking
    cancel(factory, 1, a.id)
    with factory() as session:
        for table in (AirspaceLeg, AirspaceInterval):
            rows = session.query(table).all()
            assert rows, table.__name__  # airspace is on by default: every flight holds some
            assert {r.booking_id for r in rows} == {a.id, b.id}
            for r in rows:
                assert r.cancelled is (r.booking_id == a.id)


def test_without_airspace_a_booking_holds_no_airspace(factory, grid_path, tmp_path) -> None:
    from skyroute.service.tables import AirspaceLeg

    state = _state(f"sqlite:///{tmp_path / 'book.db'}", grid_path, 1.0, airspace=False)
    book(factory, state, 1, _order("S00", "S01"))
    assert _count(factory, Booking) == 1
    assert _count(factory, AirspaceLeg) == 0


# ------------------------------------------------------------------ racing bookings
class _Racing:
    """A session factory that runs ``rival(k)`` just before the ``k``-th session or read
    connection it opens.

    :func:`book` opens one read (a session on SQLite, a connection of ``kw["bind"]`` behind
    a mirror) and one session to write, so the write of attempt ``n`` is the ``2 n``-th: a
    rival booked there commits after the snapshot was read and before the write, the race of
    two workers booking at once.
    """

    def __init__(self, factory: sessionmaker[Session],
                 rival: Callable[[int], None]) -> None:
        self.factory = factory
        self.rival = rival
        self.opened = 0
        self.kw = {**factory.kw, "bind": _RacingBind(factory.kw["bind"], self._open)}

    def _open(self) -> None:
        self.opened += 1
        self.rival(self.opened)

    def __call__(self, **kw: object) -> Session:
        self._open()
        return self.factory(**kw)  # type: ignore[arg-type]


class _RacingBind:
    """An engine whose ``connect`` first calls ``hook``."""

    def __init__(self, engine: Engine, hook: Callable[[], None]) -> None:
        self.engine = engine
        self.hook = hook

    def connect(self) -> Connection:
        self.hook()
        return self.engine.connect()


def _held(booking: Booking) -> list[tuple[str, int, float, float]]:
    return sorted((x.station, x.pad, x.start_s, x.end_s) for x in booking.reservations)


def _legs(factory: sessionmaker[Session],
          booking_id: str) -> list[tuple[str, str, float, float]]:
    from skyroute.service.tables import AirspaceLeg

    with factory() as session:
        rows = session.query(AirspaceLeg).filter(AirspaceLeg.booking_id == booking_id).all()
        return sorted((r.origin, r.target, r.depart_s, r.arrive_s) for r in rows)


def _sequential(tmp_path: Path, state: PlanningState,
                orders: list[Order]) -> list[Booking]:
    """The same orders booked one after the other on a fresh database (no race)."""
    engine = make_engine(f"sqlite:///{tmp_path / 'alone.db'}", busy_timeout_s=2.0)
    upgrade(engine)
    sessions = sessionmaker(engine, expire_on_commit=False)
    with write_session(sessions) as session:
        session.add_all([Operator(id=1, name="one", created_s=0.0),
                         Operator(id=2, name="two", created_s=0.0)])
    try:
        return [book(sessions, state, 2 - k % 2, o).booking for k, o in enumerate(orders)]
    finally:
        engine.dispose()


@pytest.fixture
def any_factory(db_url: str) -> Iterator[sessionmaker[Session]]:
    """A fresh database of each kind (SQLite, PostgreSQL) with operators 1 and 2."""
    yield from _fresh(db_url)


def test_a_booking_planned_on_a_stale_calendar_is_re_planned_around_the_rival(
    any_factory, far, tmp_path
) -> None:
    factory = any_factory
    order = _order("S00", "S22", payload=0.0)
    rivals: list[Booking] = []

    def rival(k: int) -> None:
        if k == 2:  # after the first attempt read the empty calendar, before it writes
            rivals.append(book(factory, far, 2, order).booking)

    r = book(_Racing(factory, rival), far, 1, order)
    assert r.created
    assert r.attempts == 2  # the first write was refused by the pads' guard
    (b,) = rivals
    assert b.reservations, "the trip across the grid must hold pads"
    # the rival got what the order gets on an empty calendar, the re-planned booking what it
    # gets booked after the rival: the same as booking the two one after the other
    first, second = _sequential(tmp_path, far, [order, order])
    assert _held(b) == _held(first)
    assert _held(r.booking) == _held(second)
    # by hand: the shortest trip is the diagonal, charging once at the centre S11 (its only
    # pad); the re-plan cannot have that pad while the rival charges, so it charges elsewhere
    assert plan_of(b)["route"] == ["S00", "S11", "S22"]
    assert [(x.station, x.pad) for x in b.reservations] == [("S11", 0)]
    assert r.booking.reservations
    assert "S11" not in {x.station for x in r.booking.reservations}
    a = {(x.station, x.pad): (x.start_s, x.end_s) for x in b.reservations}
    for x in r.booking.reservations:  # no pad held twice at once
        if (x.station, x.pad) in a:
            s, e = a[(x.station, x.pad)]
            assert x.end_s <= s or x.start_s >= e
    # the refused attempt left nothing: two bookings, each with its own pads and legs
    assert _count(factory, Booking) == 2
    with factory() as session:
        stored = sorted((row.booking_id, row.station, row.pad, row.start_s, row.end_s)
                        for row, _ in query_reservations(session))
    assert stored == sorted([(b.id, *h) for h in _held(b)]
                            + [(r.booking.id, *h) for h in _held(r.booking)])
    assert plan_of(r.booking)["request"] == r.booking.id
    assert _legs(factory, r.booking.id)
    assert _legs(factory, b.id)


def test_a_flight_refused_by_the_airspace_guard_departs_after_the_rival(
    any_factory, near, tmp_path
) -> None:
    # PostgreSQL refuses it by its exclusion constraints' SQLSTATE (23P01), SQLite by a trigger
    factory = any_factory
    # a neighbour at scale 1 holds no pad: only the corridor S00 -> S01 is contended
    order = _order("S00", "S01")
    rivals: list[Booking] = []

    def rival(k: int) -> None:
        if k == 2:
            rivals.append(book(factory, near, 2, order).booking)

    r = book(_Racing(factory, rival), near, 1, order)
    assert (r.created, r.attempts) == (True, 2)
    (b,) = rivals
    assert r.booking.reservations == []
    assert b.reservations == []
    first, second = _sequential(tmp_path, near, [order, order])
    assert plan_of(b)["legs"] == plan_of(first)["legs"]
    legs_b, legs_r = _legs(factory, b.id), _legs(factory, r.booking.id)
    # the same flight one headway (5 s) behind the rival's: released at the same second, it
    # waits at S00 for the rival to be 5 s down the corridor, so it is delivered 5 s later
    assert near.settings.headway_s == 5.0
    ((o, t, depart, arrive),) = legs_b
    assert (o, t) == ("S00", "S01")
    assert legs_r == [("S00", "S01", pytest.approx(depart + 5.0, abs=1e-6),
                       pytest.approx(arrive + 5.0, abs=1e-6))]
    assert plan_of(r.booking)["delivery_time_s"] == pytest.approx(
        plan_of(b)["delivery_time_s"] + 5.0, abs=1e-6)
    assert plan_of(r.booking)["legs"] == plan_of(second)["legs"]
    assert _count(factory, Booking) == 2


def test_bookings_that_lose_every_race_are_refused_naming_the_conflict(
    factory, far
) -> None:
    order = _order("S00", "S22", payload=0.0)
    rivals: list[Booking] = []

    def rival(k: int) -> None:
        if k % 2 == 0:  # before every write: each re-plan meets a new rival
            rivals.append(book(factory, far, 2, order).booking)

    with pytest.raises(BookingConflict) as err:
        book(_Racing(factory, rival), far, 1, order)  # max_attempts=2
    assert str(err.value) == (
        "booking not committed after 2 attempts: concurrent bookings took the pads or the "
        "airspace on every re-plan; retry"
    )
    assert len(rivals) == 2
    # nothing of the refused booking is stored: only the two rivals and their pads
    assert _count(factory, Booking) == 2
    with factory() as session:
        assert {row.booking_id for row, _ in query_reservations(session)} == {
            x.id for x in rivals}
        assert {b.operator_id for b in list_bookings(session, 2)} == {2}
        assert list_bookings(session, 1) == []


def test_one_attempt_is_refused_at_the_first_conflict(factory, grid_path, tmp_path) -> None:
    state = PlanningState.from_settings(ServiceSettings(
        db_url=f"sqlite:///{tmp_path / 'book.db'}", network=str(grid_path),  # type: ignore[arg-type]
        distance_scale=1.0, max_attempts=1, busy_timeout_s=2.0))
    order = _order("S00", "S01")
    racing = _Racing(factory, lambda k: book(factory, state, 2, order) if k == 2 else None)
    with pytest.raises(BookingConflict) as err:
        book(racing, state, 1, order)
    assert str(err.value) == (
        "booking not committed after 1 attempts: concurrent bookings took the pads or the "
        "airspace on every re-plan; retry"
    )
    assert racing.opened == 2  # one read, one refused write, no second attempt
    assert _count(factory, Booking) == 1


def test_a_concurrent_replay_of_the_same_key_returns_the_rivals_booking(
    any_factory, near
) -> None:
    factory = any_factory
    order = _order("S00", "S01")
    rivals: list[Booking] = []

    def rival(k: int) -> None:
        if k == 2:  # the same request, sent twice: the other copy commits first
            rivals.append(book(factory, near, 1, order, idempotency_key="k-9").booking)

    r = book(_Racing(factory, rival), near, 1, order, idempotency_key="k-9")
    (b,) = rivals
    assert (r.created, r.attempts) == (False, 2)  # refused by the key, then found by it
    assert r.booking.id == b.id
    assert _count(factory, Booking) == 1


def test_a_concurrent_key_that_never_finishes_is_refused(factory, near) -> None:
    order = _order("S00", "S01")

    def rival(k: int) -> None:
        # the other request with the key commits before every write, then is gone again
        # by the next read (cancelled rows keep the key, so delete it as a crash would)
        if k % 2 == 0:
            book(factory, near, 1, order, idempotency_key="k-7")
        elif k > 1:
            with write_session(factory) as session:
                session.query(PadReservation).delete()
                from skyroute.service.tables import AirspaceInterval, AirspaceLeg
                session.query(AirspaceInterval).delete()
                session.query(AirspaceLeg).delete()
                session.query(Booking).delete()

    with pytest.raises(BookingConflict) as err:
        book(_Racing(factory, rival), near, 1, order, idempotency_key="k-7")
    assert str(err.value) == (
        "booking not committed after 2 attempts: a concurrent request with the same "
        "Idempotency-Key did not finish; retry"
    )


def test_a_write_lock_held_elsewhere_is_waited_out_then_refused(grid_path, tmp_path) -> None:
    import sqlite3

    path = tmp_path / "locked.db"
    engine = make_engine(f"sqlite:///{path}", busy_timeout_s=0.1)
    upgrade(engine)
    sessions = sessionmaker(engine, expire_on_commit=False)
    with write_session(sessions) as session:
        session.add(Operator(id=1, name="one", created_s=0.0))
    state = _state(f"sqlite:///{path}", grid_path, 1.0)
    holder = sqlite3.connect(path, isolation_level=None)
    try:
        holder.execute("BEGIN IMMEDIATE")  # another writer holds the lock throughout
        with pytest.raises(BookingConflict) as err:
            book(sessions, state, 1, _order("S00", "S01"))
        assert str(err.value) == (
            "booking not committed after 2 attempts: the database stayed locked; retry"
        )

        def release(k: int) -> None:
            if k == 3:  # the other writer commits before the second attempt reads
                holder.execute("COMMIT")

        r = book(_Racing(sessions, release), state, 1, _order("S00", "S01"))
        assert (r.created, r.attempts) == (True, 2)
    finally:
        if holder.in_transaction:
            holder.execute("ROLLBACK")
        holder.close()
        engine.dispose()
    with sessions() as session:
        assert [b.id for b in list_bookings(session, 1)] == [r.booking.id]


def test_an_error_that_is_no_conflict_is_raised_at_once(factory, near) -> None:
    from sqlalchemy import exc as sa_exc

    def rival(k: int) -> None:
        if k == 2:  # the operator is gone before the write: its foreign key fails
            with write_session(factory) as session:
                session.query(Operator).filter(Operator.id == 1).delete()

    racing = _Racing(factory, rival)
    with pytest.raises(sa_exc.IntegrityError):
        book(racing, near, 1, _order("S00", "S01"))
    assert racing.opened == 2  # not retried


# ------------------------------------------------------- with a calendar mirror (PostgreSQL)
@pytest.fixture
def pg_factory(pg_database: Callable[[], str]) -> Iterator[sessionmaker[Session]]:
    """A fresh PostgreSQL database with operators 1 and 2 (the mirror reads PostgreSQL's
    transaction ids)."""
    yield from _fresh(pg_database())


def _mirror(state: PlanningState, airspace: bool = True) -> CalendarMirror:
    return CalendarMirror(state.network, state.crossings, state.settings.headway_s,
                          airspace=airspace, horizon_s=1e12)


def test_bookings_through_a_mirror_are_those_made_without_one(pg_factory, far, tmp_path) -> None:
    factory = pg_factory
    order = _order("S00", "S22", payload=0.0)
    mirror = _mirror(far)
    got = [book(factory, far, 1 + k % 2, order, mirror=mirror) for k in range(2)]
    assert [r.attempts for r in got] == [1, 1]
    alone = _sequential(tmp_path, far, [order, order])
    assert [_held(r.booking) for r in got] == [_held(b) for b in alone]
    assert [plan_of(r.booking)["legs"] for r in got] == [plan_of(b)["legs"] for b in alone]
    for r in got:
        assert _legs(factory, r.booking.id)  # its flights are written
        assert plan_of(r.booking)["request"] == r.booking.id


def test_a_mirror_without_airspace_books_pads_only(pg_factory, grid_path, tmp_path) -> None:
    factory = pg_factory
    from skyroute.service.tables import AirspaceLeg

    state = _state(f"sqlite:///{tmp_path / 'book.db'}", grid_path, GRID_SCALE, airspace=False)
    r = book(factory, state, 1, _order("S00", "S22", payload=0.0), mirror=_mirror(state, False))
    assert [(x.station, x.pad) for x in r.booking.reservations] == [("S11", 0)]
    assert _count(factory, AirspaceLeg) == 0


def test_a_write_refused_behind_a_mirror_is_dropped_from_it_and_re_planned(
    pg_factory, far, tmp_path
) -> None:
    factory = pg_factory
    order = _order("S00", "S22", payload=0.0)
    mine, theirs = _mirror(far), _mirror(far)  # two workers' mirrors over one database
    rivals: list[Booking] = []

    def rival(k: int) -> None:
        if k == 2:  # the other worker commits after this one planned and held its pads
            rivals.append(book(factory, far, 2, order, mirror=theirs).booking)

    r = book(_Racing(factory, rival), far, 1, order, mirror=mine)
    assert (r.created, r.attempts) == (True, 2)
    first, second, third = _sequential(tmp_path, far, [order, order, order])
    assert _held(rivals[0]) == _held(first)
    assert _held(r.booking) == _held(second)
    # the refused plan was dropped from the mirror: the next booking sees only what is stored
    nxt = book(factory, far, 1, order, mirror=mine)
    assert nxt.attempts == 1
    assert _held(nxt.booking) == _held(third)


def test_a_plan_that_a_booking_held_meanwhile_meets_is_re_planned_before_writing(
    pg_factory, far, tmp_path
) -> None:
    factory = pg_factory
    order = _order("S00", "S22", payload=0.0)
    rivals: list[BookResult] = []
    started: list[bool] = []

    class Racing(CalendarMirror):
        """One worker's mirror where a second request books right after the first copied
        the calendars to plan on (two requests of one worker, planned at once)."""

        def copy(self):  # type: ignore[no-untyped-def]
            pads_air = super().copy()
            if not started:
                started.append(True)
                rivals.append(book(factory, far, 2, order, mirror=self))
            return pads_air

    mirror = Racing(far.network, far.crossings, far.settings.headway_s, horizon_s=1e12)
    r = book(factory, far, 1, order, mirror=mirror)
    (b,) = rivals
    assert b.attempts == 1
    # the mirror refused to hold a plan that meets the rival's pads: it was planned again
    # (read, plan) before its only write
    assert r.attempts == 2
    alone = _sequential(tmp_path, far, [order, order])
    assert _held(b.booking) == _held(alone[0])
    assert _held(r.booking) == _held(alone[1])
    assert _count(factory, Booking) == 2


def test_a_flight_that_loses_every_race_on_postgresql_is_refused_naming_the_conflict(
    pg_factory, near
) -> None:
    # the corridor's exclusion constraint refuses it by SQLSTATE 23P01 alone (its name is not
    # one the message check knows), so the reason comes from that code
    order = _order("S00", "S01")

    def rival(k: int) -> None:
        if k % 2 == 0:
            book(pg_factory, near, 2, order)

    with pytest.raises(BookingConflict) as err:
        book(_Racing(pg_factory, rival), near, 1, order)
    assert str(err.value) == (
        "booking not committed after 2 attempts: concurrent bookings took the pads or the "
        "airspace on every re-plan; retry"
    )
    assert _count(pg_factory, Booking) == 2


def test_an_undeliverable_order_through_a_mirror_writes_and_holds_nothing(
    pg_factory, near
) -> None:
    mirror = _mirror(near)
    with pytest.raises(Undeliverable):
        book(pg_factory, near, 1, _order("S00", "ISLAND"), mirror=mirror)
    assert _count(pg_factory, Booking) == 0
    # nothing was held in the mirror either: the same trip is then booked at once
    assert book(pg_factory, near, 1, _order("S00", "S01"), mirror=mirror).attempts == 1
