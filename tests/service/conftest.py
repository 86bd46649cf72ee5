"""Fixtures of the service tests: a PostgreSQL database factory, networks, servers."""

from __future__ import annotations

import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from needs import unavailable

from .support import Server, make_tokens, write_grid_network

PG_ADMIN_URL = "postgresql+psycopg://postgres@127.0.0.1:5432/postgres"
PG_URL = "postgresql://postgres@127.0.0.1:5432/{name}"


@pytest.fixture(scope="session")
def pg_database() -> Iterator[Callable[[], str]]:
    """Makes uniquely named PostgreSQL databases; all are dropped at the end of the session."""
    from sqlalchemy import create_engine, text
    from sqlalchemy.exc import OperationalError

    engine = create_engine(PG_ADMIN_URL, isolation_level="AUTOCOMMIT")
    try:
        with engine.connect() as conn:
            conn.execute(text("SELECT 1"))
    except OperationalError as exc:
        unavailable(f"PostgreSQL is not running on 127.0.0.1:5432 ({exc})",
                    "start it as .ci/run does")
    session_tag = uuid.uuid4().hex[:10]
    made: list[str] = []

    def make() -> str:
        name = f"skyroute_test_{session_tag}_{len(made)}"
        with engine.connect() as conn:
            conn.execute(text(f'CREATE DATABASE "{name}"'))
        made.append(name)
        return PG_URL.format(name=name)

    yield make
    with engine.connect() as conn:
        for name in made:
            conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
    engine.dispose()


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """A fresh empty database of each kind."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'service.db'}"
    make: Callable[[], str] = request.getfixturevalue("pg_database")
    return make()


@pytest.fixture(scope="session")
def grid_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The small grid network file (one pad per station, and an unreachable island)."""
    return write_grid_network(tmp_path_factory.mktemp("net") / "grid9.geojson")


@dataclass
class Running:
    """A running server, its database and tokens of two operators and an admin."""

    server: Server
    db_url: str
    kind: str
    tokens: dict[str, str]


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def running(
    request: pytest.FixtureRequest,
    tmp_path_factory: pytest.TempPathFactory,
    grid_path: Path,
) -> Iterator[Running]:
    """One ``skyroute serve`` (2 workers) per database kind, shared by a test module."""
    tmp = tmp_path_factory.mktemp(f"served-{request.param}")
    if request.param == "sqlite":
        url = f"sqlite:///{tmp / 'service.db'}"
    else:
        url = request.getfixturevalue("pg_database")()
    tokens = make_tokens(url, {"alpha": False, "beta": False, "root": True})
    tokens["admin"] = tokens.pop("root")
    server = Server(url, grid_path, workers=2).start(tmp / "server.log")
    try:
        yield Running(server, url, request.param, tokens)
    finally:
        server.stop()
