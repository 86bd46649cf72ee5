"""Faults and hostile requests: a database that goes away, bodies too large or too slow, a
master killed with ``kill -9``, corrupt rows.

Database faults run against the app in this process (``create_app`` behind Starlette's test
client), so a test can delete or drop the database under it; the socket-level ones run against
a real ``skyroute serve``.
"""

from __future__ import annotations

import asyncio
import logging
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from fastapi import FastAPI
from sqlalchemy import create_engine, text

from skyroute.service.app import create_app
from skyroute.service.db import normalise_url
from skyroute.service.settings import ServiceSettings

from .support import GRID_SCALE, Server, auth, make_tokens

pytestmark = pytest.mark.xdist_group("service-faults")

RELEASE_S = 4_102_473_600.0
"""2100-01-01T08:00:00Z."""
BODY = {"source": "S00", "destination": "S22", "payload_kg": 0.5, "release_s": RELEASE_S}
LIMIT = 20_000
"""The body limit of the served app in this module [bytes]."""
READ_TIMEOUT_S = 1.0


class InProcess:
    """A client of an app in this process (each call runs the request to its end)."""

    def __init__(self, app: FastAPI) -> None:
        self.app = app

    def __enter__(self) -> InProcess:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.app.state.service.engine.dispose()

    def request(self, method: str, path: str, **kwargs: Any) -> httpx.Response:
        async def go() -> httpx.Response:
            transport = httpx.ASGITransport(app=self.app)
            async with httpx.AsyncClient(transport=transport, base_url="http://app") as c:
                return await c.request(method, path, **kwargs)

        return asyncio.run(go())

    def get(self, path: str, **kwargs: Any) -> httpx.Response:
        return self.request("GET", path, **kwargs)

    def post(self, path: str, **kwargs: Any) -> httpx.Response:
        return self.request("POST", path, **kwargs)


def in_process(db_url: str, grid_path: Path) -> tuple[InProcess, dict[str, str]]:
    settings = ServiceSettings(
        db_url=db_url, network=str(grid_path), distance_scale=GRID_SCALE, retry_after_s=7
    )
    tokens = make_tokens(db_url, {"alpha": False})
    return InProcess(create_app(settings)), tokens


def assert_database_down(client: InProcess, token: str) -> None:
    health = client.get("/v1/health")
    assert health.status_code == 503, health.text
    assert health.headers["retry-after"] == "7"
    assert health.json()["status"] == "unavailable"
    assert health.json()["down"] == ["database"]
    for method, path, payload in [
        ("POST", "/v1/bookings", BODY),
        ("GET", "/v1/bookings", None),
        ("GET", "/v1/network", None),
    ]:
        r = client.request(method, path, json=payload, headers=auth(token))
        assert r.status_code == 503, (path, r.text)
        assert r.headers["retry-after"] == "7"
        assert r.headers["content-type"] == "application/json"
        assert r.json()["dependency"] == "database"


def test_a_deleted_sqlite_file_is_noticed_and_nothing_is_booked(
    tmp_path: Path, grid_path: Path
) -> None:
    db = tmp_path / "gone.db"
    client, tokens = in_process(f"sqlite:///{db}", grid_path)
    with client:
        assert client.get("/v1/health").json()["status"] == "ok"
        ok = client.post("/v1/bookings", json=BODY, headers=auth(tokens["alpha"]))
        assert ok.status_code == 201, ok.text
        for path in tmp_path.glob("gone.db*"):
            path.unlink()
        assert_database_down(client, tokens["alpha"])
    assert not db.exists()  # the server did not make a new, empty database in its place


def test_a_dropped_postgresql_database_answers_503(
    grid_path: Path, pg_database: Callable[[], str]
) -> None:
    url = pg_database()
    client, tokens = in_process(url, grid_path)
    with client:
        ok = client.post("/v1/bookings", json=BODY, headers=auth(tokens["alpha"]))
        assert ok.status_code == 201, ok.text
        name = normalise_url(url).database
        admin = create_engine(
            "postgresql+psycopg://postgres@127.0.0.1:5432/postgres",
            isolation_level="AUTOCOMMIT",
        )
        with admin.connect() as conn:
            conn.execute(text(f'DROP DATABASE "{name}" WITH (FORCE)'))
        admin.dispose()
        assert_database_down(client, tokens["alpha"])


@pytest.fixture(params=["sqlite", "postgresql"])
def corrupt_db(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'corrupt.db'}"
    make: Callable[[], str] = request.getfixturevalue("pg_database")
    return make()


def test_a_corrupt_reservation_row_is_skipped_logged_and_blamed_on_no_client(
    corrupt_db: str, grid_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    client, tokens = in_process(corrupt_db, grid_path)
    engine = create_engine(normalise_url(corrupt_db))
    with engine.begin() as conn:  # pad 7 of a one-pad station: no booking could write it
        conn.execute(
            text(
                "INSERT INTO reservations (station, pad, start_s, end_s, cancelled) "
                "VALUES ('S11', 7, :a, :b, false)"
            ),
            {"a": RELEASE_S + 100.0, "b": RELEASE_S + 900.0},
        )
    engine.dispose()
    with client, caplog.at_level(logging.WARNING, logger="skyroute.service"):
        r = client.post("/v1/bookings", json=BODY, headers=auth(tokens["alpha"]))
        plan = client.post("/v1/plans", json=BODY, headers=auth(tokens["alpha"]))
    assert r.status_code == 201, r.text
    assert plan.status_code == 200, plan.text
    assert any("reservation row" in m and "skipped" in m for m in caplog.messages)


@pytest.fixture(scope="module")
def guarded(
    tmp_path_factory: pytest.TempPathFactory, grid_path: Path
) -> Iterator[tuple[Server, str]]:
    tmp = tmp_path_factory.mktemp("guarded")
    url = f"sqlite:///{tmp / 'guarded.db'}"
    token = make_tokens(url, {"alpha": False})["alpha"]
    extra = (
        "--max-body-bytes", str(LIMIT),
        "--read-timeout", str(READ_TIMEOUT_S),
        "--idle-timeout", "1",
    )
    server = Server(url, grid_path, workers=1, extra=extra).start(tmp / "server.log")
    try:
        yield server, token
    finally:
        server.stop()


def raw(server: Server, head: str, body: bytes = b"") -> bytes:
    """Send a request head (and maybe part of a body) and read until the server closes."""
    with socket.create_connection(("127.0.0.1", server.port), timeout=60) as sock:
        sock.sendall(head.replace("\n", "\r\n").encode() + b"\r\n" + body)
        chunks = []
        while chunk := sock.recv(65536):
            chunks.append(chunk)
    return b"".join(chunks)


def post_head(length: int, token: str | None) -> str:
    lines = [
        "POST /v1/bookings HTTP/1.1",
        "Host: 127.0.0.1",
        "Content-Type: application/json",
        f"Content-Length: {length}",
    ]
    if token:
        lines.append(f"Authorization: Bearer {token}")
    return "\n".join(lines) + "\n"


def test_a_large_body_gets_413_before_it_is_sent(guarded: tuple[Server, str]) -> None:
    server, token = guarded
    # only the head is sent: the answer cannot depend on reading the body
    answer = raw(server, post_head(50_000_000, token))
    assert answer.startswith(b"HTTP/1.1 413"), answer[:200]
    assert str(LIMIT).encode() in answer


def test_a_streamed_body_past_the_limit_gets_413(guarded: tuple[Server, str]) -> None:
    server, token = guarded

    def chunks() -> Iterator[bytes]:
        for _ in range(10):
            yield b" " * (LIMIT // 4)

    r = httpx.post(
        server.url + "/v1/bookings",
        content=chunks(),
        headers={**auth(token), "content-type": "application/json"},
        timeout=60,
    )
    assert r.status_code == 413, r.text
    assert "body" in r.json()["detail"]


def test_the_token_is_checked_before_the_body_is_read(guarded: tuple[Server, str]) -> None:
    server, _ = guarded
    for token in (None, "sky_not-a-token"):
        answer = raw(server, post_head(LIMIT // 2, token))  # a body that never comes
        assert answer.startswith(b"HTTP/1.1 401"), answer[:200]


def test_a_body_that_never_arrives_gets_408(guarded: tuple[Server, str]) -> None:
    server, token = guarded
    answer = raw(server, post_head(1000, token), b'{"source": "S0')
    assert answer.startswith(b"HTTP/1.1 408"), answer[:200]


def test_a_request_head_that_never_ends_is_dropped(guarded: tuple[Server, str]) -> None:
    server, _ = guarded
    with socket.create_connection(("127.0.0.1", server.port), timeout=60) as sock:
        sock.sendall(b"GET /v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n")
        assert sock.recv(1024) == b""  # closed by the server, not by the socket timeout


def test_an_idle_connection_is_closed(guarded: tuple[Server, str]) -> None:
    server, _ = guarded
    with socket.create_connection(("127.0.0.1", server.port), timeout=60) as sock:
        sock.sendall(b"GET /v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        answer = b""
        while b"\r\n\r\n" not in answer or not answer.endswith(b"}"):
            answer += sock.recv(65536)
        assert answer.startswith(b"HTTP/1.1 200")
        assert sock.recv(1024) == b""


def test_a_422_never_echoes_a_large_input(guarded: tuple[Server, str]) -> None:
    server, token = guarded
    huge = "x" * (LIMIT - 500)
    for over in ({"source": huge}, {"payload_kg": [huge]}, {"colour": huge}):
        r = httpx.post(server.url + "/v1/bookings", json={**BODY, **over}, headers=auth(token))
        assert r.status_code == 422, r.text
        assert len(r.content) < 2_000
        assert "x" * 300 not in r.text


def test_an_undecodable_body_gets_422_json_invalid(guarded: tuple[Server, str]) -> None:
    server, token = guarded
    for content in (b'{"source": "\xff\xfe"}', b"{not json", b"\x00\x01"):
        r = httpx.post(
            server.url + "/v1/bookings",
            content=content,
            headers={**auth(token), "content-type": "application/json"},
        )
        assert r.status_code == 422, (content, r.text)
        assert r.json()["detail"][0]["type"] == "json_invalid"


def workers_of(pid: int) -> list[int]:
    """The child processes of ``pid`` (Linux ``/proc``)."""
    text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    return [int(p) for p in text.split()]


def running_pid(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie is not)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] not in ("Z", "X")


def test_workers_stop_with_their_master_so_a_restart_binds(
    tmp_path: Path, grid_path: Path
) -> None:
    url = f"sqlite:///{tmp_path / 'master.db'}"
    first = Server(url, grid_path, workers=2).start(tmp_path / "first.log")
    assert first.proc is not None
    workers = workers_of(first.proc.pid)
    assert len(workers) == 2
    os.kill(first.proc.pid, signal.SIGKILL)  # the master alone
    first.proc.wait(timeout=30)
    deadline = time.monotonic() + 60
    while any(map(running_pid, workers)) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(map(running_pid, workers)), "workers kept serving without their master"
    second = Server(url, grid_path, workers=2).start(tmp_path / "second.log", port=first.port)
    try:
        assert httpx.get(second.url + "/v1/health").json()["status"] == "ok"
    finally:
        second.stop()


def test_serve_prints_when_it_is_ready(tmp_path: Path, grid_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'ready.db'}"
    log = tmp_path / "ready.log"
    with Server(url, grid_path, workers=2).start(log) as server:
        deadline = time.monotonic() + 60
        while "ready on" not in log.read_text() and time.monotonic() < deadline:
            time.sleep(0.1)
        lines = log.read_text().splitlines()
        assert f"skyroute: ready on http://127.0.0.1:{server.port} (2 worker(s))" in lines



BUSY_LOOP = "import time\nend = time.monotonic() + 300\nwhile time.monotonic() < end:\n    pass\n"
"""A CPU-bound loop that stops by itself after 300 s."""


def test_two_workers_come_up_beside_two_busy_loops(tmp_path: Path, grid_path: Path) -> None:
    busy = [subprocess.Popen([sys.executable, "-c", BUSY_LOOP]) for _ in range(2)]
    try:
        url = f"sqlite:///{tmp_path / 'busy.db'}"
        log = tmp_path / "busy.log"
        with Server(url, grid_path, workers=2).start(log) as server:
            assert server.proc is not None
            workers = workers_of(server.proc.pid)
            for _ in range(8):
                assert httpx.get(server.url + "/v1/health", timeout=30).status_code == 200
            assert workers_of(server.proc.pid) == workers  # no worker was restarted
        text = log.read_text()
        assert "ready on" in text
        assert "starting another" not in text
    finally:
        for proc in busy:
            proc.kill()
            proc.wait()
