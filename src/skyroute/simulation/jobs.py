"""An experiment's simulations as one task per run and planner, spread over processes.

Every planner of a run plans its own copy of the run's request stream against its own copy
of the background traffic (:func:`skyroute.simulation.simulator.simulate`), so the tasks
``(run, planner)`` are independent: :func:`run_simulations` runs them on worker processes
forked from the caller (one per core by default; the inputs are inherited, never pickled,
and only plans come back) and merges the plans in the fixed order of the runs and of each
run's planners. The plans do not depend on the number of workers or on which worker ran a
task: each task computes exactly what it computes in the sequential loop. Where ``fork`` is
not available, or with one worker, the tasks run in this process in their natural order.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from multiprocessing.connection import Connection, wait
from typing import Any

from skyroute.errors import ValidationError
from skyroute.model.drones import DroneSpec
from skyroute.model.network import Network
from skyroute.model.plan import Plan
from skyroute.model.request import Request
from skyroute.model.wind import Wind
from skyroute.planners import get_planner
from skyroute.simulation.simulator import Background, simulate

JobProgress = Callable[[int, int, str], None]
"""Called as ``progress(done, total, stage)``: planned requests over all tasks so far, their
total, and what is running (for example ``"x10 exhaustive, x30 los"``)."""

TICK_EVERY = 20
"""A worker reports its progress every this many planned requests."""

TASK_WEIGHT = {"exhaustive": 4.0, "los_recharge_aware": 2.0}
"""Relative cost per request of the planners (1 when not listed): the heaviest tasks are
handed out first, so that two workers finish at about the same time."""


@dataclass(frozen=True)
class Simulation:
    """One run's inputs: what every planner of the run is simulated on.

    Attributes
    ----------
    label
        Name of the run in progress messages (its distance scale, ``"x10"``).
    sensitivity
        Whether the run is a scale-sensitivity run (the messages say so, and one line tells
        when all its planners have finished).
    network, drone
        The network and drone flown.
    requests
        The request stream.
    winds
        Wind of each request (by id).
    background
        Other operators' pad use.
    planners
        Planner names, in the order of the results.
    options
        Planner name -> keyword options for :func:`skyroute.planners.get_planner`.
    headway_s
        Deconflict every fleet in the air with this headway [s], or None (the seed's model).
    """

    label: str
    sensitivity: bool
    network: Network
    drone: DroneSpec
    requests: Sequence[Request]
    winds: Mapping[str, Wind]
    background: Background
    planners: tuple[str, ...]
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    headway_s: float | None = None


def plan_task(
    sim: Simulation, name: str, progress: Callable[[int, int], None] | None = None
) -> list[Plan]:
    """One planner's plans over one run's request stream (in release order)."""
    winds = sim.winds

    def wind_of(r: Request) -> Wind:
        return winds[r.id]

    planner = get_planner(name, **sim.options.get(name, {}))
    plans = simulate(
        sim.network,
        sim.drone,
        wind_of,
        sim.requests,
        {name: planner},
        background=sim.background,
        progress=progress,
        headway_s=sim.headway_s,
    )
    return plans[name]


def run_simulations(
    sims: Sequence[Simulation],
    workers: int = 1,
    progress: JobProgress | None = None,
    log: Callable[[str], None] | None = None,
) -> list[dict[str, list[Plan]]]:
    """Every planner of every run; ``out[i][name]`` are run ``i``'s plans by ``name``.

    Parameters
    ----------
    sims
        The runs.
    workers
        Processes to plan on (1: this process).
    progress
        Called as planned requests accumulate (see :data:`JobProgress`).
    log
        Called with one line when a task has finished (its wall and CPU time), and when every
        planner of a sensitivity run has.
    """
    if workers < 1:
        raise ValidationError(f"workers: got {workers}, expected an integer >= 1")
    tasks = [(i, name) for i, sim in enumerate(sims) for name in sim.planners]
    total = sum(len(sims[i].requests) for i, _ in tasks)
    done = [0] * len(tasks)
    results: dict[int, list[Plan]] = {}
    running: dict[int, float] = {}

    def label(t: int) -> str:
        i, name = tasks[t]
        sim = sims[i]
        return f"{name} at {sim.label} (sensitivity)" if sim.sensitivity else name

    started: dict[int, float] = {}

    def report(t: int, n: int) -> None:
        done[t] = n
        if progress is not None:
            stage = ", ".join(label(r) for r in sorted(running)) or "planning"
            progress(sum(done), total, stage)

    def finished(t: int, plans: list[Plan], cpu_s: float) -> None:
        results[t] = plans
        start = running.pop(t)
        report(t, len(plans))
        if log is None:
            return
        now = time.perf_counter()
        log(
            f"planned {len(plans)} requests with {label(t)} in {now - start:.1f} s "
            f"({cpu_s:.1f} s CPU; {len(results)}/{len(tasks)} runs of a planner)"
        )
        i = tasks[t][0]
        started[i] = min(started.get(i, start), start)
        sim = sims[i]
        if sim.sensitivity and all(u in results for u, (j, _) in enumerate(tasks) if j == i):
            log(
                f"scale {sim.label}: {len(sim.requests)} requests, {len(sim.planners)} "
                f"planners in {now - started[i]:.1f} s"
            )

    workers = min(workers, max(1, len(tasks)))
    if workers == 1 or "fork" not in multiprocessing.get_all_start_methods():
        for t, (i, name) in enumerate(tasks):
            running[t] = time.perf_counter()
            cpu0 = time.process_time()
            plans = plan_task(sims[i], name, _every(TICK_EVERY, partial(report, t)))
            finished(t, plans, time.process_time() - cpu0)
    else:
        order = sorted(
            range(len(tasks)),
            key=lambda t: -len(sims[tasks[t][0]].requests) * TASK_WEIGHT.get(tasks[t][1], 1.0),
        )
        _fork_pool(sims, tasks, order, workers, running, report, finished)
    out: list[dict[str, list[Plan]]] = [{} for _ in sims]
    for t, (i, name) in enumerate(tasks):
        out[i][name] = results[t]
    return out


def _every(n: int, fn: Callable[[int], None]) -> Callable[[int, int], None]:
    """A ``progress(done, total)`` that calls ``fn(done)`` every ``n`` and at the end."""

    def tick(k: int, total: int) -> None:
        if k % n == 0 or k == total:
            fn(k)

    return tick


def _fork_pool(
    sims: Sequence[Simulation],
    tasks: Sequence[tuple[int, str]],
    order: Sequence[int],
    workers: int,
    running: dict[int, float],
    report: Callable[[int, int], None],
    finished: Callable[[int, list[Plan], float], None],
) -> None:
    """Run ``tasks`` on forked workers, handing out one task at a time in ``order``."""
    mp = multiprocessing.get_context("fork")
    todo = list(order)
    conns: list[Connection] = []
    procs = []
    for _ in range(workers):
        parent, child = mp.Pipe()
        proc = mp.Process(target=_work, args=(sims, tasks, child), daemon=True)
        proc.start()
        child.close()
        conns.append(parent)
        procs.append(proc)
    try:
        idle = list(conns)
        busy = 0
        while todo or busy:
            while idle and todo:
                t = todo.pop(0)
                running[t] = time.perf_counter()
                idle.pop().send(t)
                busy += 1
            for conn in wait([c for c in conns if c not in idle]):
                assert isinstance(conn, Connection)
                kind, t, payload = conn.recv()
                if kind == "error":
                    raise RuntimeError(f"planning {tasks[t]} failed in a worker:\n{payload}")
                if kind == "tick":
                    report(t, payload)
                    continue
                finished(t, *payload)
                idle.append(conn)
                busy -= 1
    finally:
        for conn in conns:
            with contextlib.suppress(OSError):
                conn.send(None)
            conn.close()
        for proc in procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.terminate()


def _work(sims: Sequence[Simulation], tasks: Sequence[tuple[int, str]], conn: Connection) -> None:
    """Worker loop: take a task index, plan it, send back its plans; ``None`` ends it."""
    t = -1
    try:
        while True:
            t = conn.recv()
            if t is None:
                break
            i, name = tasks[t]

            def tick(k: int, t: int = t) -> None:
                conn.send(("tick", t, k))

            cpu0 = time.process_time()
            plans = plan_task(sims[i], name, _every(TICK_EVERY, tick))
            conn.send(("done", t, (plans, time.process_time() - cpu0)))
    except EOFError:
        pass
    except BaseException:  # report any failure to the parent, which raises it
        conn.send(("error", t, traceback.format_exc()))
    finally:
        conn.close()
