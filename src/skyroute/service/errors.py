"""How library errors become HTTP answers: 422 naming the field, 404, 409, 503 with Retry-After.

A :class:`~skyroute.errors.ValidationError` message starts with the field it is about
(``"payload_kg: got 9.0, above ..."``); the answer keeps FastAPI's 422 shape
(``{"detail": [{"loc": [...], "msg": ..., "type": ...}]}``) so clients read one format. A body
that is not UTF-8 JSON gets the same 422 shape (``type: "json_invalid"``). A 422 echoes at
most :data:`ECHO_LIMIT` characters of the input it refuses. A database that cannot be reached
gives 503 with ``Retry-After`` and ``"dependency": "database"``.
"""

from __future__ import annotations

import json
import logging
import math
import re
from typing import Any

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exception_handlers import http_exception_handler
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy import exc as sa_exc
from starlette.exceptions import HTTPException

from skyroute.errors import SkyrouteError
from skyroute.service.booking import (
    BookingConflict,
    BookingNotFound,
    BookingStarted,
    Undeliverable,
)

ECHO_LIMIT = 200
"""Most characters of a refused input a 422 repeats."""

DATABASE_ERRORS = (sa_exc.OperationalError, sa_exc.InterfaceError, sa_exc.TimeoutError)
"""What a database that is down, dropped, locked out or unreachable raises."""

LOG = logging.getLogger("skyroute.service")

_FIELD = re.compile(r"^([A-Za-z_][A-Za-z0-9_-]*):")


def field_of(message: str) -> str | None:
    """The field a validation message names (its first word before ``:``), if any."""
    match = _FIELD.match(message)
    return match.group(1) if match else None


def _unprocessable(message: str, kind: str, **extra: object) -> JSONResponse:
    field = field_of(message)
    loc = ["body", field] if field else ["body"]
    body: dict[str, object] = {"detail": [{"loc": loc, "msg": message, "type": kind}]}
    body.update(extra)
    return JSONResponse(body, status_code=422)


async def _undeliverable(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, Undeliverable)
    return _unprocessable(
        str(exc), "undeliverable", reason=exc.plan.reason, plan=exc.plan.to_dict()
    )


async def _not_found(_request: Request, exc: Exception) -> JSONResponse:
    return JSONResponse({"detail": str(exc)}, status_code=404)


async def _started(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, BookingStarted)
    body = {"detail": str(exc), "booking": exc.booking_id, "start_s": exc.start_s}
    return JSONResponse(body, status_code=409)


async def _conflict(_request: Request, exc: Exception) -> JSONResponse:
    return JSONResponse({"detail": str(exc)}, status_code=503, headers={"Retry-After": "1"})


async def _invalid(_request: Request, exc: Exception) -> JSONResponse:
    return _unprocessable(str(exc), "value_error")


def _finite(value: Any) -> Any:
    """``value`` with non-finite floats replaced by their text (JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def _short(value: Any) -> Any:
    """``value``, or a summary of it when its JSON is longer than :data:`ECHO_LIMIT`."""
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    if len(text) <= ECHO_LIMIT:
        return value
    return f"{text[:ECHO_LIMIT]}... ({len(text)} characters, not repeated)"


async def _bad_request(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    errors = _finite(jsonable_encoder(exc.errors(), custom_encoder={float: _finite}))
    for error in errors:
        for key in ("input", "ctx"):
            if key in error:
                error[key] = _short(error[key])
    return JSONResponse({"detail": errors}, status_code=422)


def database_down(error: Exception) -> dict[str, Any]:
    """The body of a 503 for a database that does not answer."""
    orig = getattr(error, "orig", None) or error
    first = (str(orig).strip().splitlines() or ["no answer"])[0][:ECHO_LIMIT]
    return {"detail": f"database unavailable: {first}; retry later", "dependency": "database"}


async def _database_error(request: Request, exc: Exception) -> JSONResponse:
    LOG.warning("database unavailable: %s", exc)
    retry = str(request.app.state.service.settings.retry_after_s)
    return JSONResponse(database_down(exc), status_code=503, headers={"Retry-After": retry})


async def _http_error(request: Request, exc: Exception) -> Any:
    """FastAPI's answer, except that a body it could not decode is a 422 like the others."""
    assert isinstance(exc, HTTPException)
    if exc.status_code == 400 and isinstance(exc.__cause__, UnicodeDecodeError | ValueError):
        error = {"loc": ["body"], "msg": "body: not UTF-8 JSON", "type": "json_invalid"}
        return JSONResponse({"detail": [error]}, status_code=422)
    return await http_exception_handler(request, exc)


def install(app: FastAPI) -> None:
    """Register the handlers on an app."""
    app.add_exception_handler(RequestValidationError, _bad_request)
    app.add_exception_handler(HTTPException, _http_error)
    for kind in DATABASE_ERRORS:
        app.add_exception_handler(kind, _database_error)
    app.add_exception_handler(Undeliverable, _undeliverable)
    app.add_exception_handler(BookingNotFound, _not_found)
    app.add_exception_handler(BookingStarted, _started)
    app.add_exception_handler(BookingConflict, _conflict)
    app.add_exception_handler(SkyrouteError, _invalid)
