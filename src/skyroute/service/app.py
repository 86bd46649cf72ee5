"""The FastAPI app factory.

:func:`prepare` does once per server what every worker needs (migrations, background traffic,
network, drone, wind, compiled planners); :func:`create_app` builds one worker's app on it: its
own database engine, the request guard and the routes under ``/v1``. ``skyroute serve`` runs
:func:`prepare` before forking its workers (:mod:`skyroute.service.server`); another ASGI server
can call :func:`app_from_env` in each worker instead (``uvicorn --factory``). Further routes
or a static page can be added to the returned app (``include_router``, ``mount``), or a
directory served under ``/static`` with ``static_dir``.
"""

from __future__ import annotations

import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from functools import partial
from typing import Any

import anyio.to_thread
from fastapi import APIRouter, FastAPI
from fastapi.openapi.utils import get_openapi
from sqlalchemy.orm import sessionmaker

from skyroute import __version__
from skyroute.service import errors
from skyroute.service.background import fill_background
from skyroute.service.db import dialect_name, make_engine
from skyroute.service.deps import ServiceState, principal_of
from skyroute.service.guard import RequestGuard
from skyroute.service.migrate import upgrade
from skyroute.service.mirror import CalendarMirror
from skyroute.service.planning import PlanningState
from skyroute.service.routes import (
    airspace,
    bookings,
    health,
    network,
    operators,
    page,
    plans,
    reservations,
)
from skyroute.service.settings import ServiceSettings

API_PREFIX = "/v1"

MIRROR_MARGIN_S = 60.0
"""Rows that ended up to this long before the oldest release a booking may have are kept in
the calendar mirror too [s] (for the clocks of the workers)."""


def prepare(settings: ServiceSettings) -> PlanningState:
    """Everything done once per server rather than once per worker.

    Migrates the schema, fills the background traffic, loads the network, drone and wind and
    compiles the planners' kernels (by planning one request). Called before the workers fork,
    so they share the loaded state and start at once.
    """
    engine = make_engine(settings.db_url, settings.busy_timeout_s)
    try:
        upgrade(engine)
        planning = PlanningState.from_settings(settings)
        planning.warm_up()
        fill_background(
            engine,
            sessionmaker(engine),
            planning.network,
            settings.background_utilisation,
            settings.seed,
            time.time(),
        )
    finally:
        engine.dispose()
    return planning


def create_app(
    settings: ServiceSettings | None = None, planning: PlanningState | None = None
) -> FastAPI:
    """A ready app for one worker.

    Parameters
    ----------
    settings
        Service settings (None: from the environment, see :meth:`ServiceSettings.from_env`).
    planning
        The state :func:`prepare` made (None: prepare it now).
    """
    settings = settings or ServiceSettings.from_env()
    if planning is None:
        planning = prepare(settings)
    engine = make_engine(
        settings.db_url, settings.busy_timeout_s, create=False, pool_size=settings.pool_size
    )
    sessions = sessionmaker(engine, expire_on_commit=False)
    database = dialect_name(engine)
    mirror = (
        CalendarMirror(
            planning.network,
            planning.crossings,
            settings.headway_s,
            airspace=settings.airspace,
            horizon_s=settings.release_tolerance_s + settings.headway_s + MIRROR_MARGIN_S,
        )
        if database == "postgresql"
        else None
    )
    state = ServiceState(settings, engine, sessions, planning, database, mirror)

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        # No more threads than connections kept open: a thread never waits for a
        # connection, and none is opened and closed per request.
        anyio.to_thread.current_default_thread_limiter().total_tokens = settings.threads
        yield
        engine.dispose()

    app = FastAPI(
        title="skyroute",
        version=__version__,
        summary="Book drone deliveries; recharging pads are never double-booked.",
        lifespan=lifespan,
        docs_url=None,  # served by routes.page from vendored files, not from a CDN
        redoc_url=None,
    )
    app.state.service = state
    errors.install(app)
    app.add_middleware(
        RequestGuard,
        authenticate=partial(principal_of, sessions),
        max_body_bytes=settings.max_body_bytes,
        read_timeout_s=settings.read_timeout_s,
        retry_after_s=settings.retry_after_s,
    )
    api = APIRouter(prefix=API_PREFIX)
    for module in (health, network, plans, bookings, reservations, airspace, operators):
        api.include_router(module.router)
    app.include_router(api)
    app.include_router(page.router)
    from fastapi.staticfiles import StaticFiles

    app.mount(page.ASSETS_URL, StaticFiles(directory=page.assets_dir()), name="assets")
    _document_examples(app, planning)
    if settings.static_dir is not None:
        from fastapi.staticfiles import StaticFiles

        app.mount("/static", StaticFiles(directory=settings.static_dir), name="static")
    return app


def _document_examples(app: FastAPI, planning: PlanningState) -> None:
    """Give the OpenAPI document a valid delivery body for this network (for clients and
    for schema-driven testers, whose examples then reach the planner)."""
    net = planning.network
    pair = next(
        (
            (net.ids[int(u)], net.ids[int(v)])
            for u, v in zip(net.segments.src, net.segments.dst, strict=True)
            if net.pads[int(v)] >= 1
        ),
        None,
    )
    if pair is None:
        return
    example = {
        "source": pair[0],
        "destination": pair[1],
        "payload_kg": round(min(0.5, planning.drone.max_payload_kg), 3),
        "release_s": 1_800_000_000.0,
    }

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            doc = get_openapi(
                title=app.title, version=app.version, summary=app.summary, routes=app.routes
            )
            doc["components"]["schemas"]["DeliveryBody"]["examples"] = [example]
            app.openapi_schema = doc
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]


def app_from_env() -> FastAPI:
    """The app of a uvicorn worker, configured by :data:`~skyroute.service.settings.ENV_VAR`."""
    return create_app(ServiceSettings.from_env())
