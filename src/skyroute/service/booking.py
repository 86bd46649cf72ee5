"""Booking, cancelling and reading deliveries: the transactions behind the API.

A booking reads the pads' live reservations (:class:`DatabasePadCalendar`, one query, no
transaction held), plans against that snapshot with no lock held, then writes the booking and
the reservations of its stops in one short write transaction (:func:`write_booking`). The
database arbitrates: the schema refuses any reservation that overlaps a committed one
(PostgreSQL's exclusion constraint on ``(station, pad, [start_s, end_s))``, SQLite's triggers),
so of two bookings planned against the same snapshot only the first to write commits; the
other is planned again against the new state. On SQLite the write transaction also holds the
single write lock (``BEGIN IMMEDIATE``) from its first statement, now only for the inserts.

A conflict (or a busy SQLite lock) is retried up to ``max_attempts`` times, then refused with
:class:`BookingConflict` (HTTP 503).
"""

from __future__ import annotations

import json
import math
import re
import time
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import Connection, bindparam, insert, select, update
from sqlalchemy import exc as sa_exc
from sqlalchemy.orm import Session, selectinload, sessionmaker

from skyroute.errors import SkyrouteError, ValidationError
from skyroute.model.plan import Plan
from skyroute.model.request import Request
from skyroute.service.airspace import DatabaseAirspace
from skyroute.service.calendar import DatabasePadCalendar
from skyroute.service.db import read_connection, read_session, write_session
from skyroute.service.mirror import CalendarMirror
from skyroute.service.planning import Order, PlanningState
from skyroute.service.tables import AirspaceInterval, AirspaceLeg, Booking, PadReservation
from skyroute.simulation.simulator import commit


class Undeliverable(SkyrouteError):
    """The planner found no plan that delivers the request."""

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        super().__init__(f"not deliverable: {plan.reason}")


class BookingConflict(SkyrouteError):
    """Concurrent bookings kept taking the pads this one needed; try again later."""


class BookingNotFound(SkyrouteError, LookupError):
    """No booking with that id belongs to the caller."""


class BookingStarted(SkyrouteError):
    """The booking's flight has started, so it can no longer be cancelled (HTTP 409).

    A drone released at ``start_s`` is on its way: it will land on the pads its booking holds,
    so freeing them would let another booking take a pad the drone is about to use.
    """

    def __init__(self, booking_id: str, start_s: float, now_s: float) -> None:
        self.booking_id = booking_id
        self.start_s = start_s
        super().__init__(
            f"booking {booking_id}: its flight started at {_iso(start_s)} "
            f"(release_s {start_s:.0f}), "
            f"{now_s - start_s:.0f} s ago; a started flight keeps its pads until it lands and "
            "cannot be cancelled"
        )


@dataclass(frozen=True, slots=True)
class BookResult:
    """A booking and whether this call created it (False: an idempotent replay).

    Attributes
    ----------
    booking
        The booking row, with its reservations loaded.
    created
        True if this call made it.
    attempts
        Transactions tried (1 unless a concurrent booking or a busy lock forced a retry).
    timings_ms
        Where the time went, summed over the attempts [ms]: ``lock`` (beginning the
        transaction, the SQLite write lock included), ``read`` (the calendar), ``plan``,
        ``write`` (inserts and commit).
    """

    booking: Booking
    created: bool
    attempts: int
    timings_ms: dict[str, float]


def _iso(t_s: float) -> str:
    return datetime.fromtimestamp(t_s, UTC).isoformat(timespec="seconds")


def check_release(release_s: float, now_s: float, tolerance_s: float) -> None:
    """Refuse a booking whose drone would have left already.

    Raises
    ------
    ValidationError
        If ``release_s`` is earlier than ``now_s - tolerance_s`` [s since the Unix epoch].
    """
    if release_s < now_s - tolerance_s:
        raise ValidationError(
            f"release_s: got {release_s:.3f} ({_iso(release_s)}), earlier than now "
            f"{now_s:.3f} ({_iso(now_s)}) by {now_s - release_s:.0f} s; expected a release "
            f"no more than {tolerance_s:g} s in the past"
        )


def _conflict_kind(error: sa_exc.DBAPIError) -> str:
    """``"overlap"``, ``"idempotency"``, ``"busy"`` or ``""`` for a database error."""
    orig = error.orig
    code = getattr(orig, "sqlstate", None) or getattr(orig, "pgcode", None)
    if code == "23P01":
        return "overlap"
    if code in ("40001", "40P01"):  # serialization failure, deadlock: retry
        return "busy"
    text = str(orig).lower()
    if "reservations_no_overlap" in text or "airspace_no_conflict" in text:  # SQLite triggers
        return "overlap"
    if "uq_booking_idem" in text or "bookings.idempotency_key" in text:
        return "idempotency"
    if "database is locked" in text or "database is busy" in text:
        return "busy"
    return ""


KEY_PROBE = select(Booking.id).where(
    Booking.operator_id == bindparam("operator_id"), Booking.idempotency_key == bindparam("key")
)
"""Whether the operator has a booking of an Idempotency-Key (built once, not per request)."""

INSERT_BOOKING = insert(Booking)
"""A booking's row (Core; built once)."""


def _key_used(conn: Connection, operator_id: int, key: str | None) -> bool:
    """Whether the operator has a booking made with Idempotency-Key ``key`` (a Core probe:
    most keys are new, and loading through the ORM costs more CPU than the query)."""
    if key is None:
        return False
    params = {"operator_id": operator_id, "key": key}
    return conn.execute(KEY_PROBE, params).first() is not None


def _find_by_key(factory: sessionmaker[Session], operator_id: int, key: str) -> Booking | None:
    """The operator's booking made with Idempotency-Key ``key``, if any, with its
    reservations."""
    with read_session(factory, snapshot=False) as session:
        found = session.scalar(
            select(Booking)
            .options(selectinload(Booking.reservations))
            .where(Booking.operator_id == operator_id, Booking.idempotency_key == key)
        )
        session.expunge_all()  # kept loaded past the read's rollback
        return found


def _same_order(booking: Booking, order: Order, key: str) -> None:
    asked = (
        order.request.source,
        order.request.destination,
        float(order.request.payload_kg),
        float(order.request.release_s),
        order.planner,
        order.charging,
    )
    kept = (
        booking.source,
        booking.destination,
        booking.payload_kg,
        booking.release_s,
        booking.planner,
        booking.charging,
    )
    if asked != kept:
        raise ValidationError(
            f"Idempotency-Key: {key!r} was used for booking {booking.id} with another body; "
            "expected the same body or a new key"
        )


def book(
    factory: sessionmaker[Session],
    state: PlanningState,
    operator_id: int,
    order: Order,
    idempotency_key: str | None = None,
    mirror: CalendarMirror | None = None,
) -> BookResult:
    """Plan against a snapshot, then write the booking in one short transaction; re-plan
    when the database's guard refuses the write.

    Parameters
    ----------
    mirror
        The worker's calendar mirror (PostgreSQL), brought up to date and planned against
        instead of reading every live row (None: read them into a snapshot).

    Raises
    ------
    ValidationError, StationNotFound
        For a bad order (nothing is written).
    Undeliverable
        If no plan delivers it (nothing is written).
    BookingConflict
        If every attempt met a concurrent booking or a busy database.
    """
    state.check(order)
    check_release(order.request.release_s, time.time(), state.settings.release_tolerance_s)
    attempts = state.settings.max_attempts
    last = ""
    spent = dict.fromkeys(("lock", "read", "plan", "write"), 0.0)
    for attempt in range(1, attempts + 1):
        mark = time.perf_counter()

        def lap(name: str) -> None:
            nonlocal mark
            now = time.perf_counter()
            spent[name] += (now - mark) * 1000.0
            mark = now

        booking_id = uuid.uuid4().hex
        epoch = -1
        snapshot: tuple[DatabasePadCalendar, DatabaseAirspace | None] | None = None
        try:
            if mirror is not None:
                with read_connection(factory) as conn:
                    used = _key_used(conn, operator_id, idempotency_key)
                    if not used:
                        mirror.sync(conn)
            else:
                with read_session(factory, snapshot=False) as session:
                    used = _key_used(session.connection(), operator_id, idempotency_key)
                    if not used:
                        snapshot = _read_snapshot(session, state, order, booking_id)
            if used:
                assert idempotency_key is not None  # no key is never used
                found = _find_by_key(factory, operator_id, idempotency_key)
                if found is None:  # gone between the probe and the load (by hand: never deleted)
                    last = "idempotency"
                    continue
                _same_order(found, order, idempotency_key)
                return BookResult(found, False, attempt, spent)
            lap("read")
            if snapshot is not None:
                calendar, air = snapshot
                booking = _plan_booking(state, operator_id, order, idempotency_key, calendar, air)
            else:
                assert mirror is not None
                pads, flights = mirror.copy()
                lap("lock")
                calendar = DatabasePadCalendar(
                    None, state.network, booking_id=booking_id, memory=pads
                )
                air = (
                    DatabaseAirspace(
                        None,
                        state.network,
                        state.crossings,
                        state.settings.headway_s,
                        calendar=flights,
                    )
                    if mirror.airspace
                    else None
                )
                booking = _plan_booking(state, operator_id, order, idempotency_key, calendar, air)
                stops = [stop for _mem_id, stop in calendar.new_stops()]
                adopted = mirror.adopt(booking_id, stops, None if air is None else air.new_legs())
                if adopted is None:  # a booking read or planned meanwhile took a pad or air
                    lap("plan")
                    last = "overlap"
                    continue
                epoch = adopted
            lap("plan")
            with write_session(factory) as session:
                lap("lock")
                write_booking(session, booking, calendar, air)
            lap("write")
            return BookResult(booking, True, attempt, spent)
        except sa_exc.DBAPIError as error:
            lap("write")
            if mirror is not None and epoch >= 0:
                mirror.drop(booking_id, epoch)
            kind = _conflict_kind(error)
            if not kind:
                raise
            last = kind
            if kind == "busy":
                time.sleep(min(0.05 * attempt, 0.5))
        except BaseException:
            if mirror is not None and epoch >= 0:
                mirror.drop(booking_id, epoch)
            raise
    reason = {
        "overlap": "concurrent bookings took the pads or the airspace on every re-plan",
        "busy": "the database stayed locked",
        "idempotency": "a concurrent request with the same Idempotency-Key did not finish",
    }.get(last, "conflicts")
    raise BookingConflict(f"booking not committed after {attempts} attempts: {reason}; retry")


def _read_snapshot(
    session: Session, state: PlanningState, order: Order, booking_id: str
) -> tuple[DatabasePadCalendar, DatabaseAirspace | None]:
    """The live reservations (and booked legs) that can delay ``order``, read in ``session``."""
    calendar = DatabasePadCalendar(
        session, state.network, since_s=order.request.release_s, booking_id=booking_id
    )
    air = (
        DatabaseAirspace(
            session,
            state.network,
            state.crossings,
            state.settings.headway_s,
            since_s=order.request.release_s,
        )
        if state.settings.airspace
        else None
    )
    return calendar, air


def _plan_booking(
    state: PlanningState,
    operator_id: int,
    order: Order,
    idempotency_key: str | None,
    calendar: DatabasePadCalendar,
    air: DatabaseAirspace | None,
) -> Booking:
    """Plan ``order`` against the calendars, reserve its stops and flights in them (in memory,
    to be written) and return its booking row (id: the calendar's booking id).

    Raises
    ------
    Undeliverable
        If no plan delivers it (nothing is reserved).
    """
    assert calendar.booking_id is not None
    request = Request(
        calendar.booking_id,
        order.request.source,
        order.request.destination,
        order.request.release_s,
        order.request.payload_kg,
    )
    plan = state.plan(
        Order(request, order.planner, order.charging),
        calendar,
        None if air is None else air.calendar,
    )
    if not plan.delivered:
        raise Undeliverable(plan)
    commit(calendar, state.network, plan)  # the stops' reservations, still in memory
    if air is not None:
        air.book(plan)  # its flights, checked against the calendar, still in memory
    return Booking(
        id=request.id,
        operator_id=operator_id,
        idempotency_key=idempotency_key,
        status="booked",
        source=request.source,
        destination=request.destination,
        payload_kg=request.payload_kg,
        release_s=request.release_s,
        planner=order.planner,
        charging=order.charging,
        plan_json=json.dumps(plan.to_dict()),
        created_s=time.time(),
    )


def write_booking(
    session: Session,
    booking: Booking,
    calendar: DatabasePadCalendar,
    airspace: DatabaseAirspace | None = None,
) -> None:
    """Write a booking and everything it holds, in ``session``'s transaction.

    The one place a booking's holdings are written: its row, its pads' reservations (a
    multi-row INSERT), then its flights' legs and airspace intervals (two more), so a booking
    and its holdings commit together or not at all. ``booking`` is left detached, its
    ``reservations`` filled from the rows written.
    """
    values = {c.key: getattr(booking, c.key) for c in Booking.__table__.columns}
    # Core statements on the session's connection: the ORM's bulk path costs more CPU than
    # the database's work for these few rows.
    session.connection().execute(INSERT_BOOKING, [values])
    rows = calendar.write(session)
    booking.reservations = [PadReservation(**row) for row in rows]
    if airspace is not None:
        airspace.write(session)


def get_booking(session: Session, operator_id: int, booking_id: str) -> Booking:
    """The caller's booking with its reservations.

    Raises
    ------
    BookingNotFound
        If there is none with that id, or it belongs to another operator.
    """
    check_booking_id(booking_id)
    booking = session.scalar(
        select(Booking)
        .options(selectinload(Booking.reservations))
        .where(Booking.id == booking_id, Booking.operator_id == operator_id)
    )
    if booking is None:
        raise BookingNotFound(f"booking: no booking {booking_id!r} of yours")
    return booking


BOOKING_ID = re.compile(r"[0-9a-f]{32}")
"""What a booking id looks like (a UUID4 in hex)."""


def check_booking_id(booking_id: str) -> None:
    """Refuse an id no booking can have (NUL bytes, other characters) before any query.

    Raises
    ------
    BookingNotFound
        If ``booking_id`` is not 32 lowercase hex digits.
    """
    if BOOKING_ID.fullmatch(booking_id) is None:
        shown = booking_id if len(booking_id) <= 64 else booking_id[:64] + "..."
        raise BookingNotFound(
            f"booking: no booking {shown!r} of yours (ids are 32 hexadecimal digits)"
        )


def list_bookings(
    session: Session, operator_id: int, status: str | None = None, limit: int = 1000
) -> Sequence[Booking]:
    """The caller's bookings, oldest first."""
    query = select(Booking).options(selectinload(Booking.reservations))
    query = query.where(Booking.operator_id == operator_id)
    if status is not None:
        query = query.where(Booking.status == status)
    return session.scalars(query.order_by(Booking.created_s, Booking.id).limit(limit)).all()


def cancel(
    factory: sessionmaker[Session],
    operator_id: int,
    booking_id: str,
    now_s: float | None = None,
) -> Booking:
    """Cancel the caller's booking and free its pads and airspace (idempotent for a cancelled
    one).

    Parameters
    ----------
    now_s
        The time of the request [s since the Unix epoch]; None: the clock's.

    Raises
    ------
    BookingNotFound
        If the caller has no booking with that id.
    BookingStarted
        If the booking is live and its flight has started (its release is not after
        ``now_s``): the drone still needs the pads it holds. Nothing is changed.
    """
    now = time.time() if now_s is None else now_s
    with write_session(factory) as session:
        booking = get_booking(session, operator_id, booking_id)
        if booking.status != "cancelled":
            if booking.release_s <= now:
                raise BookingStarted(booking.id, booking.release_s, now)
            booking.status = "cancelled"
            booking.cancelled_s = now
            for res in booking.reservations:
                res.cancelled = True
            for table in (AirspaceLeg, AirspaceInterval):
                session.execute(
                    update(table).where(table.booking_id == booking.id).values(cancelled=True)
                )
        session.flush()
    return booking


def query_reservations(
    session: Session,
    station: str | None = None,
    from_s: float = -math.inf,
    to_s: float = math.inf,
    limit: int = 10_000,
) -> Sequence[tuple[PadReservation, int | None]]:
    """Live reservations overlapping ``[from_s, to_s)``, with the owning operator's id."""
    query = (
        select(PadReservation, Booking.operator_id)
        .outerjoin(Booking, PadReservation.booking_id == Booking.id)
        .where(PadReservation.cancelled.is_(False))
    )
    if station is not None:
        query = query.where(PadReservation.station == station)
    if math.isfinite(from_s):
        query = query.where(PadReservation.end_s > from_s)
    if math.isfinite(to_s):
        query = query.where(PadReservation.start_s < to_s)
    query = query.order_by(PadReservation.station, PadReservation.pad, PadReservation.start_s)
    return [(row, op) for row, op in session.execute(query.limit(limit))]


def plan_of(booking: Booking) -> dict[str, Any]:
    """The stored plan JSON of a booking."""
    value: dict[str, Any] = json.loads(booking.plan_json)
    return value
