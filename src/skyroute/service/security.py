"""Bearer tokens: made with :mod:`secrets`, stored only as SHA-256 hashes.

A token is 32 random bytes (URL-safe base64) behind the prefix ``sky_``; it has enough entropy
that a fast hash is safe to store (no password stretching is needed, as for API keys in
general). The first characters are kept in clear so an operator can tell tokens apart.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets
import time

from sqlalchemy import Connection, bindparam, select
from sqlalchemy.orm import Session

from skyroute.errors import ValidationError
from skyroute.service.tables import Operator, Token

TOKEN_PREFIX = "sky_"


def hash_token(token: str) -> str:
    """Hex SHA-256 of a token."""
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def validate_operator_name(name: str) -> str:
    """An operator name: 1-100 printable characters without surrounding spaces."""
    if not (0 < len(name) <= 100) or name != name.strip() or not name.isprintable():
        raise ValidationError(
            f"operator: got {name!r}, expected 1 to 100 printable characters without "
            "leading or trailing spaces"
        )
    return name


def create_token(session: Session, operator: str, admin: bool = False) -> str:
    """Create a token for ``operator`` (created if new); returns the token, shown only once."""
    validate_operator_name(operator)
    now = time.time()
    op = session.scalar(select(Operator).where(Operator.name == operator))
    if op is None:
        op = Operator(name=operator, created_s=now)
        session.add(op)
        session.flush()
    token = TOKEN_PREFIX + secrets.token_urlsafe(32)
    session.add(
        Token(
            operator_id=op.id,
            token_hash=hash_token(token),
            prefix=token[: len(TOKEN_PREFIX) + 6],
            admin=admin,
            created_s=now,
        )
    )
    return token


def revoke_tokens(
    session: Session, *, token: str | None = None, operator: str | None = None
) -> int:
    """Revoke one token, or every token of an operator; returns how many were revoked.

    Raises
    ------
    ValidationError
        If neither or both are given, or nothing matched.
    """
    if (token is None) == (operator is None):
        raise ValidationError("token revoke: give either a token or --operator NAME")
    query = select(Token).where(Token.revoked_s.is_(None))
    if token is not None:
        query = query.where(Token.token_hash == hash_token(token))
    else:
        query = query.join(Operator).where(Operator.name == operator)
    rows = list(session.scalars(query))
    if not rows:
        what = "that token" if token is not None else f"operator {operator!r}"
        raise ValidationError(f"token revoke: no active token for {what}")
    now = time.time()
    for row in rows:
        row.revoked_s = now
    return len(rows)


ACTIVE_TOKEN = (
    select(Token.token_hash, Token.operator_id, Operator.name, Token.admin)
    .join(Operator, Operator.id == Token.operator_id)
    .where(Token.token_hash == bindparam("digest"), Token.revoked_s.is_(None))
)
"""The active token of a hash and its operator, built once: a Core statement, not the ORM's,
and not rebuilt per request (building it cost more CPU than running it)."""


def authenticate(db: Session | Connection, token: str) -> tuple[int, str, bool] | None:
    """``(operator id, operator name, admin)`` of the active token ``token``, or None.

    One query (an index probe by hash, joined to the operator), no ORM objects.
    """
    digest = hash_token(token)
    conn = db.connection() if isinstance(db, Session) else db
    row = conn.execute(ACTIVE_TOKEN, {"digest": digest}).first()
    # The lookup is by hash; compare again in constant time anyway.
    if row is None or not hmac.compare_digest(row[0], digest):
        return None
    return int(row[1]), str(row[2]), bool(row[3])
