"""Planning many independent requests on one network state with every core.

:func:`plan_batch` plans each request against the same network, drone, wind and pad calendar,
committing nothing (the requests do not see each other's stops), and returns the plans in the
order of the requests. Worker processes are forked from the caller, so the context (network,
calendar, price caches and compiled kernels) is shared copy-on-write and never pickled; only
request indices go out and plans come back. Each worker is pinned to a core of its own when
there are enough. Where ``fork`` is not available the requests are planned in this process.
"""

from __future__ import annotations

import multiprocessing
import os
import traceback
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from typing import Any

from skyroute.errors import ValidationError
from skyroute.model.evaluate import Context
from skyroute.model.plan import Plan
from skyroute.model.request import Request
from skyroute.planners.base import Planner


def available_workers() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _work(
    planner: Planner,
    ctx: Context,
    requests: Sequence[Request],
    todo: Any,
    conn: Connection,
    core: int | None,
) -> None:
    """Worker loop: take chunks of indices until the sentinel, send back (index, plan).

    ``core``: the one core this worker runs on (so that a planner which threads by the cores
    it may use, such as ``optimal``, does not start more threads than there are cores).
    """
    try:
        if core is not None and hasattr(os, "sched_setaffinity"):
            os.sched_setaffinity(0, {core})
        while True:
            chunk = todo.get()
            if chunk is None:
                break
            conn.send([(i, planner.plan(ctx, requests[i])) for i in chunk])
        conn.send(None)
    except BaseException:  # report any failure to the parent, which re-raises it
        conn.send(("error", traceback.format_exc()))
    finally:
        conn.close()


def plan_batch(
    planner: Planner,
    ctx: Context,
    requests: Sequence[Request],
    workers: int | None = None,
    chunk: int = 4,
    progress: Callable[[int, int], None] | None = None,
) -> list[Plan]:
    """Plan independent requests in parallel processes; plans in request order.

    Parameters
    ----------
    planner
        Any planner; each request is planned exactly as ``planner.plan(ctx, request)``.
    ctx
        The network state every request is planned against (nothing is reserved).
    requests
        The requests.
    workers
        Processes to use (default: every available core); 1 plans in this process.
    chunk
        Requests handed to a worker at a time.
    progress
        Called as ``progress(done, total)`` whenever plans come back (None: not called).

    Returns
    -------
    list of Plan
        ``plans[i]`` answers ``requests[i]``; each plan's ``compute_ms`` is its own planning
        time in its worker.
    """
    if workers is None:
        workers = available_workers()
    if workers < 1:
        raise ValidationError(f"workers: got {workers}, expected an integer >= 1")
    if chunk < 1:
        raise ValidationError(f"chunk: got {chunk}, expected an integer >= 1")
    workers = min(workers, max(1, len(requests)))
    methods = multiprocessing.get_all_start_methods()
    if workers == 1 or "fork" not in methods:
        out = []
        for r in requests:
            out.append(planner.plan(ctx, r))
            if progress is not None:
                progress(len(out), len(requests))
        return out
    mp = multiprocessing.get_context("fork")
    todo = mp.Queue()
    for start in range(0, len(requests), chunk):
        todo.put(list(range(start, min(start + chunk, len(requests)))))
    for _ in range(workers):
        todo.put(None)
    pipes, procs = [], []
    cores = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    for i in range(workers):
        recv, send = mp.Pipe(duplex=False)
        core = cores[i] if len(cores) >= workers else None
        proc = mp.Process(
            target=_work, args=(planner, ctx, requests, todo, send, core), daemon=True
        )
        proc.start()
        send.close()
        pipes.append(recv)
        procs.append(proc)
    plans: list[Plan | None] = [None] * len(requests)
    done = 0
    error = ""
    try:
        from multiprocessing.connection import wait

        open_pipes = list(pipes)
        while open_pipes:
            for conn in wait(open_pipes):
                assert isinstance(conn, Connection)
                try:
                    msg = conn.recv()
                except EOFError:
                    open_pipes.remove(conn)
                    continue
                if msg is None:
                    open_pipes.remove(conn)
                elif isinstance(msg, tuple):
                    error = str(msg[1])
                    open_pipes.remove(conn)
                else:
                    for i, plan in msg:
                        plans[i] = plan
                    done += len(msg)
                    if progress is not None:
                        progress(done, len(requests))
    finally:
        for proc in procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.terminate()
                proc.join()
        for conn in pipes:
            conn.close()
        todo.close()
    if error:
        raise RuntimeError(f"a planning worker failed:\n{error}")
    missing = [i for i, p in enumerate(plans) if p is None]
    if missing:
        raise RuntimeError(f"planning workers returned no plan for requests {missing[:5]}")
    return [p for p in plans if p is not None]
