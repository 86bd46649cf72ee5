"""What every request passes before the app reads its body: token, size limit, read timeout.

:class:`RequestGuard` is an ASGI middleware in front of the FastAPI app. For a request under
``/v1`` (except ``/v1/health``) it checks the bearer token first, so a request without a valid
token is refused with 401 before a byte of its body is read. It then refuses a body larger than
``max_body_bytes`` with 413: at once when ``Content-Length`` says so, otherwise as soon as the
streamed bytes pass the limit, so no large body is ever held in memory or parsed. A body that
stops arriving for ``read_timeout_s`` gets 408. The operator found is left in the request's
state for :func:`skyroute.service.deps.get_principal`.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Awaitable, Callable, MutableMapping
from typing import Any

import anyio
from sqlalchemy import exc as sa_exc
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException

from skyroute.service.errors import database_down

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]

OPEN_PATHS = frozenset({"/v1/health"})
"""Routes under ``/v1`` that need no token."""

LOG = logging.getLogger("skyroute.service")


class BodyTooLarge(HTTPException):
    """The streamed body passed the limit (413; an HTTP error so the app answers it)."""

    def __init__(self, limit: int) -> None:
        super().__init__(413, f"body: more than {limit} bytes, expected at most {limit} bytes")


class BodyTimeout(HTTPException):
    """The body stopped arriving (408)."""

    def __init__(self, timeout_s: float) -> None:
        super().__init__(408, f"body: no data for {timeout_s:g} s; request abandoned")


async def _answer(
    send: Send, status: int, body: dict[str, Any], headers: dict[str, str] | None = None
) -> None:
    data = json.dumps(body).encode()
    head = [(b"content-type", b"application/json"), (b"content-length", str(len(data)).encode())]
    head += [(k.lower().encode(), v.encode()) for k, v in (headers or {}).items()]
    head.append((b"connection", b"close"))
    await send({"type": "http.response.start", "status": status, "headers": head})
    await send({"type": "http.response.body", "body": data})


def _header(scope: Scope, name: bytes) -> str | None:
    for key, value in scope.get("headers", ()):
        if key.lower() == name:
            text: str = value.decode("latin-1")
            return text
    return None


class RequestGuard:
    """The ASGI middleware described in the module docstring.

    Parameters
    ----------
    app
        The app behind the guard.
    authenticate
        Blocking function from a bearer token to the operator (or None for an unknown or
        revoked token); run in a worker thread.
    max_body_bytes
        Largest body accepted [bytes].
    read_timeout_s
        Longest pause while a body arrives [s].
    retry_after_s
        ``Retry-After`` of a 503 when the token cannot be checked for lack of a database [s].
    """

    def __init__(
        self,
        app: ASGIApp,
        authenticate: Callable[[str], object | None],
        max_body_bytes: int,
        read_timeout_s: float,
        retry_after_s: int,
    ) -> None:
        self.app = app
        self.authenticate = authenticate
        self.max_body_bytes = max_body_bytes
        self.read_timeout_s = read_timeout_s
        self.retry_after_s = retry_after_s

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        path: str = scope.get("path", "")
        if path.startswith("/v1/") and path not in OPEN_PATHS:
            refused = await self._check_token(scope)
            if refused is not None:
                await _answer(send, *refused)
                return
        length = _header(scope, b"content-length")
        if length is not None and length.isdigit() and int(length) > self.max_body_bytes:
            detail = f"body: got {length} bytes, expected at most {self.max_body_bytes} bytes"
            await _answer(send, 413, {"detail": detail})
            return
        await self.app(scope, self._limited(receive), send)

    async def _check_token(self, scope: Scope) -> tuple[int, dict[str, Any], dict[str, str]] | None:
        header = _header(scope, b"authorization") or ""
        scheme, _, token = header.partition(" ")
        if scheme.lower() != "bearer" or not token.strip():
            return (
                401,
                {"detail": "missing bearer token (Authorization: Bearer TOKEN)"},
                {"WWW-Authenticate": "Bearer"},
            )
        try:
            principal = await run_in_threadpool(self.authenticate, token.strip())
        except (sa_exc.OperationalError, sa_exc.InterfaceError, sa_exc.TimeoutError) as error:
            LOG.warning("token check failed, database unavailable: %s", error)
            return 503, database_down(error), {"Retry-After": str(self.retry_after_s)}
        if principal is None:
            return (
                401,
                {"detail": "invalid or revoked token"},
                {"WWW-Authenticate": 'Bearer error="invalid_token"'},
            )
        scope.setdefault("state", {})["principal"] = principal
        return None

    def _limited(self, receive: Receive) -> Receive:
        """``receive`` that raises :class:`BodyTooLarge` or :class:`BodyTimeout`."""
        seen = 0

        async def limited_receive() -> Message:
            nonlocal seen
            with anyio.move_on_after(self.read_timeout_s) as scoped:
                message = await receive()
            if scoped.cancelled_caught:
                raise BodyTimeout(self.read_timeout_s)
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.max_body_bytes:
                    raise BodyTooLarge(self.max_body_bytes)
            return message

        return limited_receive
