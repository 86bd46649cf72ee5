"""FastAPI dependencies: the worker's state, a database session, and the calling operator."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy import Engine
from sqlalchemy.orm import Session, sessionmaker
from starlette.concurrency import run_in_threadpool

from skyroute.service.db import read_connection, read_session
from skyroute.service.mirror import CalendarMirror
from skyroute.service.planning import PlanningState
from skyroute.service.security import authenticate
from skyroute.service.settings import ServiceSettings


@dataclass(eq=False)
class ServiceState:
    """What every request of one worker shares.

    Attributes
    ----------
    settings
        The worker's settings.
    engine
        The database engine (a connection pool).
    sessions
        Session factory bound to the engine.
    planning
        Network, drone, wind and pricing caches.
    database
        ``"sqlite"`` or ``"postgresql"``.
    mirror
        The worker's calendar mirror bookings plan against (PostgreSQL; None: each booking
        reads the live rows into a snapshot, as on SQLite).
    """

    settings: ServiceSettings
    engine: Engine
    sessions: sessionmaker[Session]
    planning: PlanningState
    database: str
    mirror: CalendarMirror | None = None


@dataclass(frozen=True, slots=True)
class Principal:
    """The operator a request acts for."""

    operator_id: int
    operator: str
    admin: bool

    def sees(self, owner_id: int | None, booking_id: str | None) -> tuple[bool, str | None]:
        """Whether a holding of operator ``owner_id`` is the caller's, and the booking id it
        may see (its own; an admin sees every one)."""
        mine = owner_id is not None and owner_id == self.operator_id
        return mine, booking_id if (mine or self.admin) else None


async def get_state(request: Request) -> ServiceState:
    """The worker's :class:`ServiceState` (a coroutine: FastAPI runs a plain function
    dependency in a worker thread, a hop that costs more than the attribute read)."""
    state: ServiceState = request.app.state.service
    return state


StateDep = Annotated[ServiceState, Depends(get_state)]


def get_session(state: StateDep) -> Iterator[Session]:
    """A read session for one request."""
    with read_session(state.sessions) as session:
        yield session


SessionDep = Annotated[Session, Depends(get_session)]

_bearer = HTTPBearer(auto_error=False, description="A token from 'skyroute token create'.")


def principal_of(sessions: sessionmaker[Session], token: str) -> Principal | None:
    """The operator of an active token, or None (blocking: one indexed read)."""
    with read_connection(sessions) as conn:
        row = authenticate(conn, token)
        return None if row is None else Principal(*row)


async def get_principal(
    request: Request,
    state: StateDep,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
) -> Principal:
    """The operator named by the ``Authorization: Bearer`` token (401 without a valid one).

    The :class:`~skyroute.service.guard.RequestGuard` has usually checked the token already,
    before the body was read, and left the operator in the request's state; then no thread
    is needed. Otherwise the token is checked here, in a worker thread.
    """
    found = getattr(request.state, "principal", None)
    if isinstance(found, Principal):
        return found
    if credentials is None or credentials.scheme.lower() != "bearer":
        raise HTTPException(
            401,
            "missing bearer token (Authorization: Bearer TOKEN)",
            {"WWW-Authenticate": "Bearer"},
        )
    principal = await run_in_threadpool(principal_of, state.sessions, credentials.credentials)
    if principal is None:
        raise HTTPException(
            401,
            "invalid or revoked token",
            {"WWW-Authenticate": 'Bearer error="invalid_token"'},
        )
    return principal


PrincipalDep = Annotated[Principal, Depends(get_principal)]


async def get_admin(principal: PrincipalDep) -> Principal:
    """The calling operator if its token is an admin token (403 otherwise)."""
    if not principal.admin:
        raise HTTPException(403, "this route needs an admin token")
    return principal


AdminDep = Annotated[Principal, Depends(get_admin)]
