"""Running the service: one process, or a pre-forking master and its workers.

:func:`serve` prepares everything a worker needs once (:func:`~skyroute.service.app.prepare`:
migrations, background traffic, network, prices and compiled kernels), binds the listening
socket, and only then starts the workers, so a worker is ready as soon as it exists: there is
no per-worker start-up to time out, however loaded the machine is. With ``workers > 1`` the
master forks the workers (they inherit the loaded state and the socket), restarts one that
dies, forwards ``SIGTERM``/``SIGINT`` to them, and prints the ready line once every worker has
started. Each worker watches its master and stops when the master is gone (even after
``kill -9``), so the port is free for a restart.

Every connection gets a read timeout for its request head (:func:`guarded_protocol`); the body's
timeout and size limit are the :class:`~skyroute.service.guard.RequestGuard`'s.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import select
import signal
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

import uvicorn
from uvicorn.protocols.http.h11_impl import H11Protocol

try:  # the C parser (llhttp) when installed, as the service extra does
    from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol
except ImportError:  # pragma: no cover - httptools is a dependency of the service extra
    HttpToolsProtocol = None  # type: ignore[assignment,misc]

from skyroute.errors import ValidationError
from skyroute.service.app import create_app, prepare
from skyroute.service.settings import ServiceSettings

LOG = logging.getLogger("skyroute.service")

MASTER_POLL_S = 0.5
"""How often a worker checks that its master is alive [s]."""


def http_protocol() -> type[H11Protocol] | type[HttpToolsProtocol]:
    """uvicorn's HTTP/1.1 protocol on ``httptools`` (a C parser) if installed, else on
    ``h11`` (pure Python: about 1 ms more CPU per request, docs/benchmarks.md)."""
    return H11Protocol if HttpToolsProtocol is None else HttpToolsProtocol


def event_loop() -> str:
    """uvicorn's loop setting: ``uvloop`` (libuv) if installed, else asyncio's own."""
    try:
        import uvloop  # noqa: F401
    except ImportError:  # pragma: no cover - uvloop is a dependency of the service extra
        return "asyncio"
    return "uvloop"


def guarded_protocol(
    read_timeout_s: float, base: type[Any] | None = None
) -> type[H11Protocol] | type[HttpToolsProtocol]:
    """uvicorn's HTTP/1.1 protocol (``base``, default :func:`http_protocol`), closing a
    connection whose request head does not arrive within ``read_timeout_s`` [s] of the
    connection opening or of the previous response.

    Both of uvicorn's protocols keep the request in progress in ``cycle`` (None between
    requests) and call ``on_response_complete`` after each response.
    """
    parent: type[Any] = http_protocol() if base is None else base

    class Guarded(parent):  # type: ignore[misc]
        def connection_made(self, transport: asyncio.Transport) -> None:
            super().connection_made(transport)
            self._arm_head_timer()

        def on_response_complete(self) -> None:
            super().on_response_complete()
            self._arm_head_timer()

        def _arm_head_timer(self) -> None:
            self.loop.call_later(read_timeout_s, self._head_expired, self.cycle)

        def _head_expired(self, cycle: Any) -> None:
            if self.cycle is cycle and not self.transport.is_closing():
                self.transport.close()

    return Guarded


class _Server(uvicorn.Server):
    """uvicorn's server, calling ``on_ready`` once it accepts connections."""

    def __init__(self, config: uvicorn.Config, on_ready: Callable[[], None]) -> None:
        super().__init__(config)
        self.on_ready = on_ready

    async def startup(self, sockets: list[socket.socket] | None = None) -> None:
        await super().startup(sockets)
        if self.started:
            self.on_ready()


def listening_socket(host: str, port: int) -> socket.socket:
    """A bound, listening TCP socket shared by every worker.

    Raises
    ------
    ValidationError
        If the address cannot be bound (the port is taken, or the host is not this one's).
    """
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as error:
        sock.close()
        raise ValidationError(
            f"port: cannot listen on {host}:{port} ({error.strerror}); expected a free port"
        ) from error
    sock.listen(2048)
    sock.set_inheritable(True)
    return sock


def _run_worker(
    settings: ServiceSettings,
    planning: Any,
    sock: socket.socket,
    log_level: str,
    on_ready: Callable[[], None],
) -> None:
    app = create_app(settings, planning)
    config = uvicorn.Config(
        app,
        log_level=log_level,
        http=guarded_protocol(settings.read_timeout_s),
        loop=event_loop(),
        timeout_keep_alive=max(1, round(settings.idle_timeout_s)),
        lifespan="on",
    )
    _Server(config, on_ready).run(sockets=[sock])


def _watch_master(master_pid: int) -> None:
    """Stop this worker (gracefully, then for good) once its master is gone."""
    while os.getppid() == master_pid:
        time.sleep(MASTER_POLL_S)
    LOG.warning("worker %d: master %d is gone; stopping", os.getpid(), master_pid)
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(10.0)
    os._exit(1)


def serve(
    settings: ServiceSettings,
    host: str,
    port: int,
    workers: int,
    log_level: str,
    on_ready: Callable[[], None],
) -> None:
    """Prepare once, bind, then serve with ``workers`` processes until told to stop.

    Parameters
    ----------
    settings
        The service settings.
    host, port
        Address to bind.
    workers
        Worker processes (1: serve in this process).
    log_level
        uvicorn's log level.
    on_ready
        Called once every worker accepts connections.
    """
    planning = prepare(settings)
    sock = listening_socket(host, port)
    if workers == 1:
        _run_worker(settings, planning, sock, log_level, on_ready)
        return
    _Master(settings, planning, sock, workers, log_level).run(on_ready)


class _Master:
    """Forks the workers, restarts one that dies, and stops them all on a signal."""

    def __init__(
        self,
        settings: ServiceSettings,
        planning: Any,
        sock: socket.socket,
        workers: int,
        log_level: str,
    ) -> None:
        self.settings = settings
        self.planning = planning
        self.sock = sock
        self.workers = workers
        self.log_level = log_level
        self.children: set[int] = set()
        self.stopping = False
        self.ready_r, self.ready_w = os.pipe()

    def _fork(self) -> None:
        master = os.getpid()
        pid = os.fork()
        if pid:
            self.children.add(pid)
            return
        code = 0
        try:
            os.close(self.ready_r)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            threading.Thread(target=_watch_master, args=(master,), daemon=True).start()
            _run_worker(self.settings, self.planning, self.sock, self.log_level, self._started)
        except BaseException:  # a worker never returns into the master's code
            LOG.exception("worker %d failed", os.getpid())
            code = 1
        finally:
            os._exit(code)

    def _started(self) -> None:
        """In a worker: tell the master this worker accepts connections."""
        os.write(self.ready_w, b"1")

    def _stop(self, signum: int, _frame: Any) -> None:
        self.stopping = True
        for pid in self.children:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGTERM)

    def run(self, on_ready: Callable[[], None]) -> None:
        """Serve until a signal; returns once every worker has exited."""
        signal.signal(signal.SIGTERM, self._stop)
        signal.signal(signal.SIGINT, self._stop)
        for _ in range(self.workers):
            self._fork()
        started = 0
        while self.children:
            if started < self.workers:
                with contextlib.suppress(InterruptedError):
                    readable, _, _ = select.select([self.ready_r], [], [], 0.2)
                    if readable:
                        started += len(os.read(self.ready_r, 64))
                        if started >= self.workers:
                            on_ready()
            else:
                time.sleep(0.2)
            self._reap()
        self.sock.close()

    def _reap(self) -> None:
        while self.children:
            try:
                pid, status = os.waitpid(-1, os.WNOHANG)
            except ChildProcessError:
                self.children.clear()
                return
            if pid == 0:
                return
            self.children.discard(pid)
            if not self.stopping:
                LOG.warning("worker %d exited (status %d); starting another", pid, status)
                time.sleep(0.5)
                self._fork()
