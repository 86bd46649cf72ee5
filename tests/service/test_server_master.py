"""The pre-forking master: it alone accepts, and shares the connections evenly between its
workers, also after one of them dies; the worker settings that bound its threads."""

from __future__ import annotations

import asyncio
import contextlib
import gc
import http.client
import os
import signal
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
    url = f"sqlite:///{tmp_path / 'even.db'}"
    with Server(url, grid_path, workers=2).start(tmp_path / "even.log") as server:
        assert server.proc is not None
        workers = workers_of(server.proc.pid)
        with connections(server.port, 16):
            # A listening socket shared by the workers gave one of them 13-14 of these.
            assert sorted(established(pid, server.port) for pid in workers) == [8, 8]
            assert established(server.proc.pid, server.port) == 0  # the master keeps none


def test_a_killed_worker_is_replaced_and_no_connection_is_lost(
    tmp_path: Path, grid_path: Path
) -> None:
    url = f"sqlite:///{tmp_path / 'replace.db'}"
    with Server(url, grid_path, workers=2).start(tmp_path / "replace.log") as server:
        assert server.proc is not None
        first, second = workers_of(server.proc.pid)
        os.kill(first, signal.SIGKILL)
        # Every new connection is answered meanwhile: none is handed to the dead worker.
        with connections(server.port, 12):
            pass
        while True:  # the master forks a replacement, which then gets its share
            now = workers_of(server.proc.pid)
            if len(now) == 2 and first not in now:
                new = next(pid for pid in now if pid != second)
                with connections(server.port, 8):
                    if established(new, server.port) > 0:  # it is ready
                        break
        with connections(server.port, 8):
            assert established(new, server.port) == 4  # every other connection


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
