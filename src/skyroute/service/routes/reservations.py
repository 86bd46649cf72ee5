"""``GET /v1/reservations``: who holds which pad when (booking ids only on the caller's own)."""

from __future__ import annotations

import math
from typing import Annotated

from fastapi import APIRouter, Query

from skyroute.service.booking import query_reservations
from skyroute.service.deps import PrincipalDep, SessionDep, StateDep
from skyroute.service.routes import answers
from skyroute.service.schemas import ReservationView

router = APIRouter(tags=["reservations"])


@router.get(
    "/reservations",
    response_model=list[ReservationView],
    responses=answers(
        extra={422: {"description": "A parameter is invalid, or the station is unknown."}}
    ),
)
def reservations(
    state: StateDep,
    session: SessionDep,
    principal: PrincipalDep,
    station: Annotated[str | None, Query(max_length=200, description="Station id.")] = None,
    from_s: Annotated[
        float | None, Query(allow_inf_nan=False, description="Window start [s since epoch].")
    ] = None,
    to_s: Annotated[
        float | None, Query(allow_inf_nan=False, description="Window end [s since epoch].")
    ] = None,
    limit: Annotated[int, Query(ge=1, le=100_000)] = 10_000,
) -> list[ReservationView]:
    """Live reservations overlapping ``[from_s, to_s)``, by station, pad and start."""
    if station is not None:
        state.planning.network.index(station, "station")
    rows = query_reservations(
        session,
        station,
        -math.inf if from_s is None else from_s,
        math.inf if to_s is None else to_s,
        limit,
    )
    out = []
    for row, owner in rows:
        mine, booking_id = principal.sees(owner, row.booking_id)
        out.append(
            ReservationView(
                station=row.station,
                pad=row.pad,
                start_s=row.start_s,
                end_s=row.end_s,
                mine=mine,
                booking_id=booking_id,
            )
        )
    return out
