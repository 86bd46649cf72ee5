"""HTTP routes, one module per resource, each exporting ``router``.

The ``responses`` below document every answer a route can give besides its success, so the
OpenAPI document lists all of them (schema-driven testers check each answer against it).
"""

from __future__ import annotations

from typing import Any

from skyroute.service.schemas import DatabaseDownOut, ErrorOut

_AUTH: dict[int | str, dict[str, Any]] = {
    401: {"model": ErrorOut, "description": "No bearer token, or an unknown or revoked one."},
    503: {
        "model": DatabaseDownOut,
        "description": "The database does not answer; retry after `Retry-After` seconds.",
    },
}
_BODY: dict[int | str, dict[str, Any]] = {
    408: {"model": ErrorOut, "description": "The body stopped arriving (the read timeout)."},
    413: {"model": ErrorOut, "description": "The body is larger than the server's limit."},
    422: {"description": "The body is not JSON, or a field is invalid (named in `loc`)."},
}


def answers(
    *, body: bool = False, extra: dict[int | str, dict[str, Any]] | None = None
) -> dict[int | str, dict[str, Any]]:
    """The error answers of a route needing a token (and reading a body, if ``body``)."""
    out = dict(_AUTH)
    if body:
        out.update(_BODY)
    out.update(extra or {})
    return out


NOT_FOUND: dict[int | str, dict[str, Any]] = {
    404: {"model": ErrorOut, "description": "No booking of the caller has this id."}
}
FORBIDDEN: dict[int | str, dict[str, Any]] = {
    403: {"model": ErrorOut, "description": "This route needs an admin token."}
}
INVALID: dict[int | str, dict[str, Any]] = {
    422: {"description": "A parameter is invalid (named in `loc`)."}
}
