"""``/v1/bookings``: book (idempotently), list, read and cancel the caller's deliveries."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Header, Query, Response, status

from skyroute.service import booking as ops
from skyroute.service.deps import PrincipalDep, SessionDep, StateDep
from skyroute.service.routes import INVALID, NOT_FOUND, answers
from skyroute.service.schemas import BookingOut, DeliveryBody, ReservationOut
from skyroute.service.tables import Booking

router = APIRouter(tags=["bookings"])


def booking_out(booking: Booking, operator: str) -> BookingOut:
    """The API view of a booking row (its live reservations, none once cancelled)."""
    return BookingOut(
        id=booking.id,
        operator=operator,
        status=booking.status,  # type: ignore[arg-type]
        created_s=booking.created_s,
        cancelled_s=booking.cancelled_s,
        plan=ops.plan_of(booking),
        reservations=[
            ReservationOut(station=r.station, pad=r.pad, start_s=r.start_s, end_s=r.end_s)
            for r in booking.reservations
            if not r.cancelled
        ],
    )


@router.post(
    "/bookings",
    response_model=BookingOut,
    status_code=status.HTTP_201_CREATED,
    responses={
        200: {"description": "The booking made earlier with this Idempotency-Key."},
        **answers(
            body=True,
            extra={
                422: {
                    "description": "Invalid body (the field in `loc`), a release in the past, "
                    "or no plan delivers it (`type: undeliverable`, the planner's `reason`)."
                },
                503: {
                    "description": "The database does not answer, or concurrent bookings "
                    "kept taking the pads; retry after `Retry-After` seconds."
                },
            },
        ),
    },
)
def create_booking(
    body: DeliveryBody,
    response: Response,
    state: StateDep,
    principal: PrincipalDep,
    idempotency_key: Annotated[
        str | None, Header(min_length=1, max_length=200, description="Makes retries safe.")
    ] = None,
) -> BookingOut:
    """Plan against the booked pads and reserve the plan's stops, in one transaction."""
    result = ops.book(
        state.sessions, state.planning, principal.operator_id, body.order(), idempotency_key
    )
    if not result.created:
        response.status_code = status.HTTP_200_OK
    response.headers["X-Booking-Attempts"] = str(result.attempts)
    response.headers["Server-Timing"] = ", ".join(
        f"{name};dur={ms:.3f}" for name, ms in result.timings_ms.items()
    )
    return booking_out(result.booking, principal.operator)


@router.get("/bookings", response_model=list[BookingOut], responses=answers(extra=INVALID))
def list_bookings(
    session: SessionDep,
    principal: PrincipalDep,
    status_: Annotated[str | None, Query(alias="status", pattern="^(booked|cancelled)$")] = None,
    limit: Annotated[int, Query(ge=1, le=10_000)] = 1000,
) -> list[BookingOut]:
    """The caller's own bookings, oldest first."""
    rows = ops.list_bookings(session, principal.operator_id, status_, limit)
    return [booking_out(b, principal.operator) for b in rows]


@router.get(
    "/bookings/{booking_id}", response_model=BookingOut, responses=answers(extra=NOT_FOUND)
)
def get_booking(booking_id: str, session: SessionDep, principal: PrincipalDep) -> BookingOut:
    """One of the caller's bookings (404 for another operator's)."""
    return booking_out(
        ops.get_booking(session, principal.operator_id, booking_id), principal.operator
    )


@router.delete(
    "/bookings/{booking_id}",
    response_model=BookingOut,
    responses={
        **answers(extra=NOT_FOUND),
        409: {
            "description": "The booking's flight has started (its release has passed): the "
            "drone still needs its pads, so it is not cancelled. The body names the booking "
            "and its start time (`booking`, `start_s`)."
        },
    },
)
def cancel_booking(booking_id: str, state: StateDep, principal: PrincipalDep) -> BookingOut:
    """Cancel one of the caller's bookings before its flight starts; its pads are free again."""
    booking = ops.cancel(state.sessions, principal.operator_id, booking_id)
    return booking_out(booking, principal.operator)
