"""How library errors become HTTP answers: 422 naming the field, 404, 409, 503 with Retry-After.

A :class:`~skyroute.errors.ValidationError` message starts with the field it is about
(``"payload_kg: got 9.0, above ..."``); the answer keeps FastAPI's 422 shape
(``{"detail": [{"loc": [...], "msg": ..., "type": ...}]}``) so clients read one format.
"""

from __future__ import annotations

import math
import re
from typing import Any

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse

from skyroute.errors import SkyrouteError
from skyroute.service.booking import (
    BookingConflict,
    BookingNotFound,
    BookingStarted,
    Undeliverable,
)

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


async def _bad_request(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    errors = _finite(jsonable_encoder(exc.errors(), custom_encoder={float: _finite}))
    return JSONResponse({"detail": errors}, status_code=422)


def install(app: FastAPI) -> None:
    """Register the handlers on an app."""
    app.add_exception_handler(RequestValidationError, _bad_request)
    app.add_exception_handler(Undeliverable, _undeliverable)
    app.add_exception_handler(BookingNotFound, _not_found)
    app.add_exception_handler(BookingStarted, _started)
    app.add_exception_handler(BookingConflict, _conflict)
    app.add_exception_handler(SkyrouteError, _invalid)
