"""Database engines and transactions for SQLite and PostgreSQL.

SQLite allows one writer at a time: every connection runs in WAL mode (readers never block the
writer) with a busy timeout, and a write transaction starts with ``BEGIN IMMEDIATE``, so it holds
the write lock from its first statement; two bookings therefore never plan against the same
state. PostgreSQL runs write transactions at READ COMMITTED and relies on the schema's
exclusion constraint to refuse an overlapping reservation (see :mod:`.booking`).

A server's engine never creates a SQLite file (``create=False``): it opens the file read-write
only, and before each use of a pooled connection checks that the file it opened is still the
one at that path. A deleted or moved file therefore makes requests fail (HTTP 503) instead of
writing into an unlinked file that vanishes when the server stops. PostgreSQL connections have
a connect timeout and TCP keepalives, so a cut link fails requests within seconds instead of
holding them.
"""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from sqlalchemy import Connection, Engine, create_engine, event
from sqlalchemy import exc as sa_exc
from sqlalchemy.engine import URL, make_url
from sqlalchemy.orm import Session, sessionmaker

from skyroute.errors import ValidationError

WRITE = "skyroute_write"
"""Execution option marking a connection whose transaction must take the write lock."""


def normalise_url(db_url: str) -> URL:
    """A SQLAlchemy URL with an installed driver (``psycopg`` for PostgreSQL).

    Raises
    ------
    ValidationError
        If the URL cannot be parsed or names another database.
    """
    try:
        url = make_url(db_url)
    except Exception as exc:  # sqlalchemy raises ArgumentError with the text
        raise ValidationError(f"db: cannot parse {db_url!r} ({exc})") from exc
    backend = url.get_backend_name()
    if backend in ("postgresql", "postgres"):
        return url.set(drivername="postgresql+psycopg")
    if backend == "sqlite":
        return url
    raise ValidationError(f"db: got {db_url!r}, expected sqlite:///FILE or postgresql://...")


PG_CONNECT_ARGS: dict[str, Any] = {
    "connect_timeout": 5,
    "keepalives": 1,
    "keepalives_idle": 5,
    "keepalives_interval": 2,
    "keepalives_count": 2,
    "tcp_user_timeout": 10_000,
}
"""libpq options: a dead server or link is noticed within about 10 s [s, ms for the last]."""


def sqlite_path(url: URL) -> Path | None:
    """The file of a SQLite URL (None for an in-memory database)."""
    name = url.database
    if not name or name == ":memory:" or name.startswith("file:"):
        return None
    return Path(name).resolve()


def make_engine(
    db_url: str, busy_timeout_s: float = 30.0, *, create: bool = True, pool_size: int = 5
) -> Engine:
    """An engine for ``db_url`` with the locking rules described in the module docstring.

    Parameters
    ----------
    db_url
        Database URL.
    busy_timeout_s
        How long a SQLite writer waits for the lock [s].
    create
        Whether a missing SQLite file may be created (False in server workers).
    pool_size
        Connections kept open (PostgreSQL; as many again may be opened under a burst).
    """
    url = normalise_url(db_url)
    if url.get_backend_name() == "postgresql":
        # No ping before each checkout (a round trip per request): a connection found dead
        # fails its request with 503 and SQLAlchemy then discards the whole pool.
        return create_engine(
            url,
            pool_recycle=1800,
            pool_size=pool_size,
            max_overflow=pool_size,
            connect_args=PG_CONNECT_ARGS,
        )
    path = sqlite_path(url)
    if create or path is None:
        engine = create_engine(url, connect_args={"timeout": busy_timeout_s})
    else:
        engine = _existing_sqlite(url, path, busy_timeout_s)
    timeout_ms = int(busy_timeout_s * 1000)

    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_conn: Any, _record: Any) -> None:
        # Let SQLAlchemy's begin event emit BEGIN itself (pysqlite would defer it).
        dbapi_conn.isolation_level = None
        cur = dbapi_conn.cursor()
        cur.execute("PRAGMA journal_mode=WAL")
        cur.execute(f"PRAGMA busy_timeout={timeout_ms}")
        cur.execute("PRAGMA foreign_keys=ON")
        cur.execute("PRAGMA synchronous=NORMAL")
        cur.close()

    @event.listens_for(engine, "begin")
    def _on_begin(conn: Any) -> None:
        write = conn.get_execution_options().get(WRITE, False)
        conn.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")

    return engine


def _existing_sqlite(url: URL, path: Path, busy_timeout_s: float) -> Engine:
    """A SQLite engine that opens ``path`` only if it exists and notices when it goes away."""
    uri = path.as_uri() + "?mode=rw"

    def connect() -> sqlite3.Connection:
        return sqlite3.connect(uri, uri=True, timeout=busy_timeout_s, check_same_thread=False)

    engine = create_engine(url, creator=connect)

    @event.listens_for(engine, "connect")
    def _remember(_dbapi_conn: Any, record: Any) -> None:
        try:
            record.info["inode"] = os.stat(path).st_ino
        except FileNotFoundError:  # gone already: the first checkout reconnects and fails
            record.info["inode"] = -1

    @event.listens_for(engine, "checkout")
    def _still_there(_dbapi_conn: Any, record: Any, _proxy: Any) -> None:
        try:
            inode = os.stat(path).st_ino
        except FileNotFoundError:
            inode = None
        if inode != record.info.get("inode"):
            # The pool reconnects, and the read-write open then fails for a missing file.
            raise sa_exc.DisconnectionError(f"{path} was deleted or replaced")

    return engine


def dialect_name(engine: Engine) -> str:
    """``"sqlite"`` or ``"postgresql"``."""
    return "postgresql" if engine.dialect.name == "postgresql" else "sqlite"


@contextmanager
def read_session(factory: sessionmaker[Session], *, snapshot: bool = True) -> Iterator[Session]:
    """A session for reading, rolled back at the end.

    Parameters
    ----------
    factory
        Session factory.
    snapshot
        Read in one transaction (one snapshot). False: on PostgreSQL each statement runs on
        its own (autocommit), which saves the ``BEGIN`` and ``ROLLBACK`` round trips of a
        read whose statements need not agree with each other (the token check, a booking's
        calendar, which the schema checks again at the write).
    """
    with factory() as session:
        if not snapshot and session.get_bind().dialect.name == "postgresql":
            session.connection(execution_options={"isolation_level": "AUTOCOMMIT"})
        try:
            yield session
        finally:
            session.rollback()


@contextmanager
def read_connection(factory: sessionmaker[Session]) -> Iterator[Connection]:
    """A Core connection of ``factory``'s engine for reads whose statements need not agree
    with each other: on PostgreSQL each runs on its own (autocommit), as in
    ``read_session(snapshot=False)``, without an ORM session (whose set-up and rollback cost
    a request about 0.12 ms of CPU per read, measured); rolled back at the end.
    """
    engine: Engine = factory.kw["bind"]
    with engine.connect() as conn:
        if conn.dialect.name == "postgresql":
            conn = conn.execution_options(isolation_level="AUTOCOMMIT")
        try:
            yield conn
        finally:
            conn.rollback()


@contextmanager
def write_session(factory: sessionmaker[Session]) -> Iterator[Session]:
    """A session in one write transaction: committed on success, rolled back on error.

    On SQLite the transaction begins with ``BEGIN IMMEDIATE`` (the write lock is held from the
    start); on PostgreSQL it is a plain READ COMMITTED transaction.
    """
    with factory() as session:
        session.connection(execution_options={WRITE: True})
        try:
            yield session
            session.commit()
        except BaseException:
            session.rollback()
            raise


def open_database(db_url: str, busy_timeout_s: float = 30.0, *, create: bool = True) -> Engine:
    """:func:`make_engine`, checked by connecting once.

    Raises
    ------
    ValidationError
        If the database cannot be reached (the message names the URL without a password).
    """
    from sqlalchemy import exc, text

    engine = make_engine(db_url, busy_timeout_s, create=create)
    try:
        with engine.connect() as conn:
            conn.execute(text("SELECT 1"))
    except exc.DBAPIError as error:
        engine.dispose()
        first = str(error.orig).strip().splitlines()[0] if error.orig else str(error)
        shown = normalise_url(db_url).render_as_string(hide_password=True)
        raise ValidationError(f"db: cannot open {shown}: {first}") from error
    return engine
