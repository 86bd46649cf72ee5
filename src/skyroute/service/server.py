"""Running the service: one process, or a pre-forking master and its workers.

:func:`serve` prepares everything a worker needs once (:func:`~skyroute.service.app.prepare`:
migrations, background traffic, network, prices and compiled kernels), binds the listening
socket, and only then starts the workers, so a worker is ready as soon as it exists: there is
no per-worker start-up to time out, however loaded the machine is. With ``workers > 1`` the
master forks the workers (they inherit the loaded state and the socket), restarts one that
dies, forwards ``SIGTERM``/``SIGINT`` to them, and prints the ready line once every worker has
started. Each worker watches its master and stops when the master is gone (even after
``kill -9``), so the port is free for a restart.

With several workers the master alone accepts connections, and hands each to the next worker in
turn over a Unix socket (``SCM_RIGHTS``), so the workers share the connections evenly. Left to
the kernel, a listening socket shared by the workers gave one of two workers 13-14 of 16
keep-alive connections (the first to wake takes all that are waiting): one core did most of
the work while the other idled (docs/benchmarks.md). A connection costs the master one accept
and one message; its requests never pass through the master.

Every connection gets a read timeout for its request head (:func:`guarded_protocol`); the body's
timeout and size limit are the :class:`~skyroute.service.guard.RequestGuard`'s.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import gc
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

TOOK = b"+"
"""A worker's message to its master, once per message received: it holds that connection."""

MAX_WAITING = 1024
"""Connections the master holds while no worker can take them; more are closed."""

MAX_PENDING = 256
"""Connections sent to one worker and not yet taken, beyond which it gets no more."""

RESTART_PAUSE_S = 0.5
"""Pause before a worker that died is replaced [s] (the others serve meanwhile)."""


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
    """uvicorn's server, calling ``on_ready`` once it accepts connections.

    With ``handoff`` (a Unix socket from the master) it listens on no socket of its own and
    serves the connections the master sends over ``handoff`` instead.
    """

    def __init__(
        self,
        config: uvicorn.Config,
        on_ready: Callable[[], None],
        handoff: socket.socket | None = None,
    ) -> None:
        super().__init__(config)
        self.on_ready = on_ready
        self.handoff = handoff
        self.taking: set[asyncio.Task[Any]] = set()

    async def startup(self, sockets: list[socket.socket] | None = None) -> None:
        await super().startup([] if self.handoff is not None else sockets)
        if self.started and self.handoff is not None:
            self.handoff.setblocking(False)
            asyncio.get_running_loop().add_reader(self.handoff.fileno(), self._take)
        if self.started:
            self.on_ready()

    def _take(self) -> None:
        """Serve every connection the master has sent (called when ``handoff`` is readable)."""
        assert self.handoff is not None
        loop = asyncio.get_running_loop()
        while True:
            try:
                data, fds, _flags, _addr = socket.recv_fds(self.handoff, 16, 16)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                data, fds = b"", []
            if not data:  # the master is gone: _watch_master stops this worker
                loop.remove_reader(self.handoff.fileno())
                return
            # Said before a byte is read (see _Master._drop), and never dropped: a blocking
            # send, which the master's ever-open channel takes at once.
            with contextlib.suppress(OSError):
                self.handoff.setblocking(True)
                self.handoff.send(TOOK)  # one message, one connection (even if it was lost)
            self.handoff.setblocking(False)
            for fd in fds:
                conn = socket.socket(fileno=fd)
                conn.setblocking(False)
                task = loop.create_task(loop.connect_accepted_socket(self._protocol, conn))
                self.taking.add(task)  # held until the protocol is made
                task.add_done_callback(self.taking.discard)

    def _protocol(self) -> asyncio.Protocol:
        """A connection's protocol, made as uvicorn's own server makes it."""
        config = self.config
        return config.http_protocol_class(  # type: ignore[call-arg]
            config=config, server_state=self.server_state, app_state=self.lifespan.state
        )

    async def shutdown(self, sockets: list[socket.socket] | None = None) -> None:
        if self.handoff is not None:  # take no more connections
            with contextlib.suppress(ValueError, OSError):
                asyncio.get_running_loop().remove_reader(self.handoff.fileno())
        await super().shutdown(sockets)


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
    sock: socket.socket | None,
    log_level: str,
    on_ready: Callable[[], None],
    handoff: socket.socket | None = None,
) -> None:
    """Serve ``sock``, or (None) the connections the master sends over ``handoff``."""
    app = create_app(settings, planning)
    _freeze_heap()
    config = uvicorn.Config(
        app,
        log_level=log_level,
        http=guarded_protocol(settings.read_timeout_s),
        loop=event_loop(),
        timeout_keep_alive=max(1, round(settings.idle_timeout_s)),
        lifespan="on",
    )
    _Server(config, on_ready, handoff).run(sockets=None if sock is None else [sock])


def _freeze_heap() -> None:
    """Move every object alive now out of the garbage collector's reach (``gc.freeze``).

    The loaded network, prices, compiled kernels and the app are some 200,000 objects that
    live as long as the process; a full collection walks them all (85-95 ms on an idle
    machine, measured), stalling every request of the worker meanwhile. Frozen, collections
    only walk what requests allocate, and a forked worker does not write to (and so copy)
    the pages its master loaded.
    """
    gc.collect()
    gc.freeze()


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
    _freeze_heap()
    sock = listening_socket(host, port)
    if workers == 1:
        _run_worker(settings, planning, sock, log_level, on_ready)
        return
    _Master(settings, planning, sock, workers, log_level).run(on_ready)


class _Master:
    """Forks the workers, hands them the connections in turn, restarts one that dies, and
    stops them all on a signal."""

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
        self.channels: dict[int, socket.socket] = {}
        """Each worker's Unix socket, by pid: connections go down it, "ready" comes up."""
        self.ready: list[int] = []
        """Workers that accept connections, in the order they get the next ones."""
        self.pending: dict[int, collections.deque[socket.socket]] = {}
        """Connections sent to each worker that it has not said it took, oldest first."""
        self.waiting: collections.deque[socket.socket] = collections.deque()
        """Connections accepted while no worker could take them."""
        self.restarts: list[float] = []
        """When to fork a worker in place of one that died (monotonic clock [s])."""
        self.announced = False
        self.stopping = False

    def _fork(self) -> None:
        master = os.getpid()
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        pid = os.fork()
        if pid:
            theirs.close()
            ours.setblocking(False)
            self.children.add(pid)
            self.channels[pid] = ours
            self.pending[pid] = collections.deque()
            return
        code = 0
        try:
            # Only the master accepts, and each connection belongs to one worker: close every
            # copy the fork made (a copy kept open here would keep a closed connection open).
            ours.close()
            self.sock.close()  # the port is free once the master is gone
            for held in [*self.channels.values(), *self.waiting]:
                held.close()
            for queue in self.pending.values():
                for held in queue:
                    held.close()
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            threading.Thread(target=_watch_master, args=(master,), daemon=True).start()

            def started() -> None:
                theirs.send(b"ready")

            _run_worker(self.settings, self.planning, None, self.log_level, started, theirs)
        except BaseException:  # a worker never returns into the master's code
            LOG.exception("worker %d failed", os.getpid())
            code = 1
        finally:
            os._exit(code)

    def _stop(self, signum: int, _frame: Any) -> None:
        self.stopping = True
        for pid in self.children:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGTERM)

    def run(self, on_ready: Callable[[], None]) -> None:
        """Serve until a signal; returns once every worker has exited."""
        signal.signal(signal.SIGTERM, self._stop)
        signal.signal(signal.SIGINT, self._stop)
        self.sock.setblocking(False)
        for _ in range(self.workers):
            self._fork()
        while self.children:
            poller = select.poll()  # no limit on descriptor numbers, unlike select()
            watched = {c.fileno(): c for c in self.channels.values()}
            if self.ready and not self.stopping:
                watched[self.sock.fileno()] = self.sock
            for fd in watched:
                poller.register(fd, select.POLLIN)
            with contextlib.suppress(InterruptedError):
                for fd, _events in poller.poll(200):
                    ready = watched[fd]
                    if ready is self.sock:
                        self._hand_over()
                    elif any(ready is c for c in self.channels.values()):  # not dropped since
                        self._hear(ready, on_ready)
            while self.waiting and self._send(self.waiting[0]):
                self.waiting.popleft()
            self._reap()
            self._restart()
        self.sock.close()

    def _pid_of(self, channel: socket.socket) -> int:
        return next(p for p, c in self.channels.items() if c is channel)

    def _hear(self, channel: socket.socket, on_ready: Callable[[], None]) -> None:
        """Every message a worker has sent: it is ready, it took connections, or (at end of
        file) it is gone."""
        pid = self._pid_of(channel)
        while True:
            try:
                message = channel.recv(64)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                message = b""
            if not message:
                self._drop(pid)
                return
            if message.startswith(TOOK):
                self._took(pid, len(message))
            elif pid not in self.ready:
                self.ready.append(pid)
                if len(self.ready) == self.workers and not self.announced:
                    self.announced = True
                    on_ready()

    def _took(self, pid: int, n: int) -> None:
        """Worker ``pid`` holds its ``n`` oldest pending connections: close the master's
        copies."""
        for _ in range(n):
            if self.pending[pid]:
                self.pending[pid].popleft().close()

    def _hand_over(self) -> None:
        """Accept every waiting connection and send each to the next ready worker."""
        for _ in range(256):
            try:
                conn, _addr = self.sock.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError as error:  # out of descriptors, say: leave it in the backlog
                LOG.warning("accept failed: %s", error)
                return
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            if not self._send(conn):
                self._hold(conn)

    def _send(self, conn: socket.socket) -> bool:
        """Send ``conn`` to the next ready worker that takes it; the master keeps its copy
        until the worker says it took it (see :meth:`_drop`). A worker with
        :data:`MAX_PENDING` connections not yet taken is passed over (it is stuck)."""
        for _turn in range(len(self.ready)):
            if not self.ready:  # every worker was dropped meanwhile
                break
            pid = self.ready.pop(0)
            self.ready.append(pid)
            if len(self.pending[pid]) >= MAX_PENDING:
                continue
            try:
                socket.send_fds(self.channels[pid], [b"c"], [conn.fileno()])
            except (BlockingIOError, InterruptedError):
                continue  # that worker is behind: the next one takes it
            except OSError:
                self._drop(pid)
                continue
            self.pending[pid].append(conn)
            return True
        return False

    def _hold(self, conn: socket.socket) -> None:
        """Keep ``conn`` until a worker can take it (its request waits in the socket)."""
        if len(self.waiting) >= MAX_WAITING:
            LOG.warning("no worker can take a connection; it is closed")
            conn.close()
        else:
            self.waiting.append(conn)

    def _drop(self, pid: int) -> None:
        """Send nothing more to worker ``pid`` (it has exited or is exiting), and hand the
        connections it had not taken to the others: nothing of them has been read, so
        another worker serves them as if they had just arrived."""
        if pid in self.ready:
            self.ready.remove(pid)
        channel = self.channels.pop(pid, None)
        if channel is not None:
            while True:  # the receipts it sent before it went: those it did take
                try:
                    message = channel.recv(64)
                except OSError:
                    break
                if not message:
                    break
                if message.startswith(TOOK):
                    self._took(pid, len(message))
            channel.close()
        for conn in self.pending.pop(pid, ()):
            if not self._send(conn):
                self._hold(conn)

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
            self._drop(pid)
            if not self.stopping:
                LOG.warning("worker %d exited (status %d); starting another", pid, status)
                self.restarts.append(time.monotonic() + RESTART_PAUSE_S)

    def _restart(self) -> None:
        """Fork the workers whose restart is due (none once stopping)."""
        now = time.monotonic()
        due = [t for t in self.restarts if t <= now]
        self.restarts = [t for t in self.restarts if t > now]
        for _ in due:
            if not self.stopping:
                self._fork()
