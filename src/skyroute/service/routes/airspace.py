"""``GET /v1/airspace``: the booked flights' legs in a time window (booking ids only on the
caller's own)."""

from __future__ import annotations

import math
from typing import Annotated

from fastapi import APIRouter, Query

from skyroute.service.airspace import query_airspace
from skyroute.service.deps import PrincipalDep, SessionDep
from skyroute.service.routes import answers
from skyroute.service.schemas import AirspaceLegView

router = APIRouter(tags=["airspace"])


@router.get(
    "/airspace",
    response_model=list[AirspaceLegView],
    responses=answers(extra={422: {"description": "A parameter is invalid."}}),
)
def airspace(
    session: SessionDep,
    principal: PrincipalDep,
    from_s: Annotated[
        float | None, Query(allow_inf_nan=False, description="Window start [s since epoch].")
    ] = None,
    to_s: Annotated[
        float | None, Query(allow_inf_nan=False, description="Window end [s since epoch].")
    ] = None,
    limit: Annotated[int, Query(ge=1, le=100_000)] = 10_000,
) -> list[AirspaceLegView]:
    """Live booked legs overlapping ``[from_s, to_s)``, by departure."""
    rows = query_airspace(
        session,
        -math.inf if from_s is None else from_s,
        math.inf if to_s is None else to_s,
        limit,
    )
    out = []
    for row, owner in rows:
        mine, booking_id = principal.sees(owner, row.booking_id)
        out.append(
            AirspaceLegView(
                origin=row.origin,
                target=row.target,
                depart_s=row.depart_s,
                arrive_s=row.arrive_s,
                mine=mine,
                booking_id=booking_id,
            )
        )
    return out
