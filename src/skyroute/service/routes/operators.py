"""``GET /v1/operators`` (admin): every operator with its bookings and active tokens."""

from __future__ import annotations

from fastapi import APIRouter
from sqlalchemy import func, select

from skyroute.service.deps import AdminDep, SessionDep
from skyroute.service.routes import FORBIDDEN, answers
from skyroute.service.schemas import OperatorOut
from skyroute.service.tables import Booking, Operator, Token

router = APIRouter(tags=["operators"])


@router.get("/operators", response_model=list[OperatorOut], responses=answers(extra=FORBIDDEN))
def operators(session: SessionDep, _admin: AdminDep) -> list[OperatorOut]:
    """Operators by name (admin tokens only; 403 for others)."""
    bookings = (
        select(func.count(Booking.id)).where(Booking.operator_id == Operator.id).scalar_subquery()
    )
    tokens = (
        select(func.count(Token.id))
        .where(Token.operator_id == Operator.id, Token.revoked_s.is_(None))
        .scalar_subquery()
    )
    rows = session.execute(select(Operator.name, bookings, tokens).order_by(Operator.name))
    return [OperatorOut(name=n, bookings=b, active_tokens=t) for n, b, t in rows.tuples()]
