"""``POST /v1/plans``: plan a delivery against the booked pads; nothing is reserved."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from skyroute.service.calendar import DatabasePadCalendar
from skyroute.service.deps import PrincipalDep, SessionDep, StateDep
from skyroute.service.routes import answers
from skyroute.service.schemas import DeliveryBody

router = APIRouter(tags=["plans"])


@router.post("/plans", responses=answers(body=True))
def make_plan(
    body: DeliveryBody, state: StateDep, session: SessionDep, principal: PrincipalDep
) -> dict[str, Any]:
    """The plan, as one element of ``skyroute plan --json`` (delivered or not)."""
    order = body.order(f"plan/{principal.operator}")
    state.planning.check(order)
    calendar = DatabasePadCalendar(session, state.planning.network, since_s=order.request.release_s)
    return state.planning.plan(order, calendar).to_dict()
