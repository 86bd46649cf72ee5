"""The pre-forking master: it alone accepts, and shares the connections evenly between its
workers, also after one of them dies; the worker settings that bound its threads."""

from __future__ import annotations

import asyncio
import contextlib
import gc
import http.client
import os
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import anyio.to_thread
import pytest

from skyroute.errors import ValidationError
from skyroute.service.app import create_app
from skyroute.service.server import _freeze_heap
from skyroute.service.settings import ServiceSettings

from .support import GRID_SCALE, Server

pytestmark = pytest.mark.xdist_group("service-faults")


def workers_of(pid: int) -> list[int]:
    """The child processes of ``pid`` (Linux ``/proc``)."""
    return [int(p) for p in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]


def established(pid: int, port: int) -> int:
    """Established TCP connections to local ``port`` that process ``pid`` holds open.

    Linux: the socket inodes among the process's descriptors, matched against the kernel's
    table of TCP sockets (state 01 is ESTABLISHED).
    """
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    held = 0
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            local_port = int(fields[1].rsplit(":", 1)[1], 16)
            if local_port == port and fields[3] == "01" and fields[9] in inodes:
                held += 1
    return held


@contextlib.contextmanager
def two_workers(tmp_path: Path, grid_path: Path) -> Iterator[tuple[Server, int, int]]:
    """``skyroute serve --workers 2`` on a fresh SQLite file, and its two workers' pids."""
    url = f"sqlite:///{tmp_path / 'master.db'}"
    log = tmp_path / "server.log"
    with Server(url, grid_path, workers=2).start(log) as server:
        assert server.proc is not None
        # Answers prove one worker ready; the ready line, both (a busy machine starts the
        # second later, and the master hands connections only to workers that are ready).
        while "skyroute: ready on" not in log.read_text():
            time.sleep(0.05)
        first, second = workers_of(server.proc.pid)
        yield server, first, second


def replacement(master: int, dead: int, alive: int) -> int:
    """The worker ``master`` forks in place of ``dead`` (waits for it)."""
    while True:
        now = workers_of(master)
        if len(now) == 2 and dead not in now:
            return next(pid for pid in now if pid != alive)


@contextlib.contextmanager
def connections(port: int, n: int) -> Iterator[list[http.client.HTTPConnection]]:
    """``n`` keep-alive connections, each answered once, closed at the end."""
    conns = []
    try:
        for _ in range(n):
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=None)
            conns.append(conn)
            conn.request("GET", "/v1/health")
            response = conn.getresponse()
            response.read()
            assert response.status == 200
        yield conns
    finally:
        for conn in conns:
            conn.close()


def test_connections_are_shared_evenly_between_the_workers(tmp_path: Path, grid_path: Path) -> None:
    with two_workers(tmp_path, grid_path) as (server, first, second):
        assert server.proc is not None
        with connections(server.port, 16):
            # A listening socket shared by the workers gave one of them 13-14 of these.
            assert sorted(established(pid, server.port) for pid in (first, second)) == [8, 8]
            while established(server.proc.pid, server.port) > 0:
                pass  # the master closes its copy once it reads the worker's receipt


def test_a_killed_worker_is_replaced_and_no_connection_is_lost(
    tmp_path: Path, grid_path: Path
) -> None:
    with two_workers(tmp_path, grid_path) as (server, first, second):
        assert server.proc is not None
        os.kill(first, signal.SIGKILL)
        # Every new connection is answered meanwhile: none is handed to the dead worker.
        with connections(server.port, 12):
            pass
        new = replacement(server.proc.pid, first, second)
        while True:  # it gets its share once it is ready
            with connections(server.port, 8):
                if established(new, server.port) > 0:
                    break
        with connections(server.port, 8):
            assert established(new, server.port) == 4  # every other connection


def test_connections_of_a_worker_that_dies_before_taking_them_are_served_by_another(
    tmp_path: Path, grid_path: Path
) -> None:
    with two_workers(tmp_path, grid_path) as (server, first, second):
        assert server.proc is not None
        for pid in (first, second):
            os.kill(pid, signal.SIGSTOP)  # neither takes what it is sent
        answers: list[int] = []
        conns = [http.client.HTTPConnection("127.0.0.1", server.port) for _ in range(4)]

        def ask(conn: http.client.HTTPConnection) -> None:
            conn.request("GET", "/v1/health")
            response = conn.getresponse()
            response.read()
            answers.append(response.status)

        threads = [threading.Thread(target=ask, args=(conn,)) for conn in conns]
        try:
            for thread in threads:
                thread.start()
            while established(server.proc.pid, server.port) < 4:
                pass  # all four handed out (two to each), the master holding its copies
            os.kill(first, signal.SIGKILL)  # its two go to the second worker, still stopped
            # A replacement is forked while the second has taken none of them.
            new = replacement(server.proc.pid, first, second)
            os.kill(second, signal.SIGCONT)
            for thread in threads:
                thread.join()
            assert answers == [200] * 4  # none lost with the worker that was sent them
            # The replacement kept no copy of them: the first connection it is handed is
            # the only one it holds.
            while True:
                with connections(server.port, 1):
                    held = established(new, server.port)
                    if held > 0:
                        assert held == 1
                        break
        finally:
            for pid in (first, second):
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGCONT)
            for conn in conns:
                conn.close()


def test_the_workers_threads_are_bounded_by_the_setting(tmp_path: Path) -> None:
    settings = ServiceSettings(
        db_url=f"sqlite:///{tmp_path / 'threads.db'}",
        network="sydney-cbd",
        distance_scale=GRID_SCALE,
        threads=3,
    )
    app = create_app(settings)

    async def served() -> float:
        async with app.router.lifespan_context(app):
            return anyio.to_thread.current_default_thread_limiter().total_tokens

    assert asyncio.run(served()) == 3


def test_threads_beyond_the_pool_are_refused() -> None:
    with pytest.raises(ValidationError, match=r"threads: got 6, expected at most pool_size \(5\)"):
        ServiceSettings(threads=6, pool_size=5)
    with pytest.raises(ValidationError, match="threads: got 0, expected >= 1"):
        ServiceSettings(threads=0)


def test_the_loaded_heap_is_frozen_out_of_the_collectors_reach() -> None:
    before = gc.get_freeze_count()
    kept = [[k] for k in range(1000)]  # objects alive now, as a worker's loaded state is
    try:
        _freeze_heap()
        assert gc.get_freeze_count() >= before + len(kept)
    finally:
        gc.unfreeze()
