"""``GET /v1/health``: liveness and the state of the database (no token needed)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from sqlalchemy import text

from skyroute.service.db import read_session
from skyroute.service.deps import StateDep
from skyroute.service.errors import DATABASE_ERRORS, LOG, database_down
from skyroute.service.schemas import HealthDown, HealthOut

router = APIRouter(tags=["health"])


@router.get(
    "/health",
    response_model=HealthOut,
    responses={
        503: {
            "model": HealthDown,
            "description": "A dependency (the database) does not answer; `down` names it.",
        }
    },
)
def health(state: StateDep) -> HealthOut | JSONResponse:
    """``ok`` once the database answers a query of the schema, else 503 naming it."""
    try:
        with read_session(state.sessions) as session:
            session.execute(text("SELECT version_num FROM alembic_version"))
    except DATABASE_ERRORS as error:
        LOG.warning("health: database unavailable: %s", error)
        body = HealthDown(
            status="unavailable",
            database=state.database,  # type: ignore[arg-type]
            down=["database"],
            detail=database_down(error)["detail"],
        )
        headers = {"Retry-After": str(state.settings.retry_after_s)}
        return JSONResponse(body.model_dump(), status_code=503, headers=headers)
    return HealthOut(status="ok", database=state.database)  # type: ignore[arg-type]
