"""``/v1/bookings``: book (idempotently), list, read and cancel the caller's deliveries."""

from __future__ import annotations

import json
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


def booking_json(booking: Booking, operator: str) -> bytes:
    """The JSON of :func:`booking_out`, with the stored plan JSON spliced in as it is.

    A booking's answer is mostly its plan, already JSON in the row: parsing it, validating it
    as a model and serialising it again cost more CPU than planning did. The other fields
    are this module's own (a string id, floats, the operator's name), so the document is
    the one :class:`BookingOut` describes (``tests/service/test_service_api.py`` compares
    the two).
    """
    head = {
        "id": booking.id,
        "operator": operator,
        "status": booking.status,
        "created_s": booking.created_s,
        "cancelled_s": booking.cancelled_s,
    }
    reservations = [
        {"station": r.station, "pad": r.pad, "start_s": r.start_s, "end_s": r.end_s}
        for r in booking.reservations
        if not r.cancelled
    ]
    text = json.dumps(head)[:-1]
    text += f', "plan": {booking.plan_json}, "reservations": {json.dumps(reservations)}}}'
    return text.encode()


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
    state: StateDep,
    principal: PrincipalDep,
    idempotency_key: Annotated[
        str | None, Header(min_length=1, max_length=200, description="Makes retries safe.")
    ] = None,
) -> Response:
    """Plan against the booked pads and reserve the plan's stops, in one transaction.

    Answers with :func:`booking_json` (the stored plan as it is), not through the response
    model, which documents the same shape.
    """
    result = ops.book(
        state.sessions,
        state.planning,
        principal.operator_id,
        body.order(),
        idempotency_key,
        state.mirror,
    )
    headers = {
        "X-Booking-Attempts": str(result.attempts),
        "Server-Timing": ", ".join(
            f"{name};dur={ms:.3f}" for name, ms in result.timings_ms.items()
        ),
    }
    return Response(
        booking_json(result.booking, principal.operator),
        status.HTTP_201_CREATED if result.created else status.HTTP_200_OK,
        headers,
        media_type="application/json",
    )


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
