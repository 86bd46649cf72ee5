"""The planning service under load: bookings per second and latency, against pgbench.

For each database (SQLite file, PostgreSQL on 127.0.0.1:5432) a fresh database is made and
``skyroute serve --workers 2`` started on a free loopback port; then for 1, 4 and 16
concurrent clients (threads, one keep-alive connection each) a seeded stream of deliveries on
the embedded network is booked (200, 400 and 800 bookings; 60, 120 and 240 with ``--quick``),
and on PostgreSQL pgbench runs one booking's transaction (:data:`PGBENCH_SCRIPT`) on a fresh
database with the same schema, with as many clients, in the same run: the ratio is the share
of what the database allows that the service reaches.

The server's CPU per booking is the CPU time of its processes over the run (``/proc``) divided
by the bookings; the client's is this process's CPU time over the run divided by the bookings.
The load generator shares the server's cores, as pgbench (a C program) shares the database's,
so it is kept light: ``http.client`` on bodies encoded beforehand, connections opened before
the clock starts (about 0.25 ms of CPU per booking; httpx cost 1.3-3.8 ms). Bounded: a fixed
number of bookings per run, a time limit per client, a fixed pgbench duration. Each database
is served twice, with airspace reservations on (bookings planned around the booked flights,
their legs and intervals written) and off (``--no-airspace``, pads only), so the two rows of
a client count compare the cost of the airspace in the same run. The in-process line plans
and commits a stream in one process against an in-memory calendar
(:func:`skyroute.simulation.simulator.commit`), with the same planner.
"""

from __future__ import annotations

import http.client
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from common import pct, table

from skyroute.io.geojson import load_network
from skyroute.model.drones import get_drone
from skyroute.model.evaluate import Context
from skyroute.model.pads import MemoryPadCalendar
from skyroute.planners import get_planner
from skyroute.service.security import create_token
from skyroute.simulation.simulator import commit

NETWORK = "sydney-cbd"
SCALE = 10.0
DRONE = "m200v2"
T0 = 1_800_000_000.0
SPREAD_S = 2 * 3600.0
PG_ADMIN = "postgresql+psycopg://postgres@127.0.0.1:5432/postgres"


def _stream(n: int, seed: int) -> list[dict[str, Any]]:
    net = load_network(NETWORK)
    rng = np.random.default_rng(seed)
    ok = np.flatnonzero(net.pads > 0)
    out = []
    for _ in range(n):
        a, b = (int(v) for v in rng.choice(ok, 2, replace=False))
        out.append(
            {
                "source": net.ids[a],
                "destination": net.ids[b],
                "payload_kg": 0.5,
                "release_s": T0 + float(rng.uniform(0.0, SPREAD_S)),
            }
        )
    return out


def _in_process(bodies: list[dict[str, Any]]) -> tuple[float, float]:
    """Bookings per second and median ms per booking, planned and committed in-process."""
    from skyroute.model.request import Request

    net = load_network(NETWORK).scaled(SCALE)
    ctx = Context(net, get_drone(DRONE))
    calendar = MemoryPadCalendar.for_network(net.pads)
    planner = get_planner("optimal")
    warm = Request("w", bodies[0]["source"], bodies[0]["destination"], 0.0, 0.5)
    planner.plan(ctx.with_calendar(calendar.copy()), warm)
    times = []
    t_all = time.perf_counter()
    for k, b in enumerate(bodies):
        t = time.perf_counter()
        req = Request(f"r{k}", b["source"], b["destination"], b["release_s"], b["payload_kg"])
        plan = planner.plan(ctx.with_calendar(calendar), req)
        commit(calendar, net, plan)
        times.append(time.perf_counter() - t)
    total = time.perf_counter() - t_all
    return len(bodies) / total, float(np.median(times)) * 1000.0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def _token(db_url: str) -> str:
    from sqlalchemy.orm import sessionmaker

    from skyroute.service.db import open_database, write_session
    from skyroute.service.migrate import upgrade

    engine = open_database(db_url)
    upgrade(engine)
    with write_session(sessionmaker(engine)) as session:
        token = create_token(session, "bench")
    engine.dispose()
    return token


def _serve(db_url: str, log: Path, airspace: bool = True) -> tuple[subprocess.Popen[bytes], str]:
    port = _free_port()
    cmd = [sys.executable, "-m", "skyroute.cli", "serve", "--db", db_url, "--port", str(port)]
    cmd += ["--workers", "2", "--network", NETWORK, "--distance-scale", str(SCALE)]
    cmd += ["--drone", DRONE, "--log-level", "warning"]
    cmd += ["--airspace" if airspace else "--no-airspace"]
    with open(log, "ab") as f:
        proc = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"server exited: {log.read_text()[-2000:]}")
        try:
            if httpx.get(f"{url}/v1/health", timeout=2).status_code == 200:
                return proc, url
        except httpx.TransportError:
            pass
        time.sleep(0.3)
    os.killpg(proc.pid, signal.SIGKILL)
    raise RuntimeError("server did not start")


def _load(
    url: str, token: str, bodies: list[dict[str, Any]], clients: int, prefix: str = "b"
) -> dict[str, Any]:
    """Send every body once, from ``clients`` threads; latencies and server timings.

    Each thread holds one keep-alive connection (``http.client``, the lightest client in the
    standard library: the load generator shares the server's cores, so its CPU counts against
    the service), opened before the clock starts; the requests are encoded beforehand.
    """
    lock = threading.Lock()
    host, port = url.removeprefix("http://").split(":")
    queue = [(json.dumps(body).encode(), f"{prefix}{k}") for k, body in enumerate(bodies)][::-1]
    latency: list[float] = []
    parts: dict[str, list[float]] = {}
    statuses: dict[int, int] = {}
    ready = threading.Barrier(clients + 1)
    stop_at = time.monotonic() + 300

    def worker() -> None:
        conn = http.client.HTTPConnection(host, int(port), timeout=60)
        conn.connect()
        ready.wait()
        try:
            while time.monotonic() < stop_at:
                with lock:
                    if not queue:
                        return
                    data, key = queue.pop()
                headers = {
                    "Authorization": f"Bearer {token}",
                    "Content-Type": "application/json",
                    "Idempotency-Key": key,
                }
                for _ in range(20):  # 503: retried with the same key
                    t = time.perf_counter()
                    conn.request("POST", "/v1/bookings", data, headers)
                    r = conn.getresponse()
                    r.read()
                    dt = time.perf_counter() - t
                    if r.status != 503:
                        break
                timing = r.getheader("server-timing", "")
                with lock:
                    statuses[r.status] = statuses.get(r.status, 0) + 1
                    if r.status == 201:
                        latency.append(dt)
                        for item in timing.split(","):
                            name, _, dur = item.strip().partition(";dur=")
                            if dur:
                                parts.setdefault(name, []).append(float(dur))
        finally:
            conn.close()

    threads = [threading.Thread(target=worker) for _ in range(clients)]
    for th in threads:
        th.start()
    ready.wait()  # every connection open
    cpu0 = time.process_time()  # this process does nothing else meanwhile
    t0 = time.perf_counter()
    for th in threads:
        th.join()
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    return {"latency": latency, "parts": parts, "statuses": statuses, "wall": wall, "cpu": cpu}


def _databases(tmp: Path) -> list[tuple[str, Any]]:
    """(kind, factory of a fresh database URL, cleanup) for SQLite and PostgreSQL."""
    from sqlalchemy import create_engine, text

    made: list[str] = []
    admin = create_engine(PG_ADMIN, isolation_level="AUTOCOMMIT")

    def sqlite() -> str:
        return f"sqlite:///{tmp / (uuid.uuid4().hex + '.db')}"

    def postgres() -> str:
        name = f"skyroute_bench_{uuid.uuid4().hex[:12]}"
        with admin.connect() as conn:
            conn.execute(text(f'CREATE DATABASE "{name}"'))
        made.append(name)
        return f"postgresql://postgres@127.0.0.1:5432/{name}"

    def cleanup() -> None:
        with admin.connect() as conn:
            for name in made:
                conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()

    return [("sqlite", sqlite), ("postgresql", postgres), ("cleanup", cleanup)]


PGBENCH_SCRIPT = """\\set t random(1800000000, 1800007200)
\\set st random(1, 1000000000)
BEGIN;
SELECT t.operator_id, o.name, t.admin FROM tokens t JOIN operators o ON o.id = t.operator_id
  WHERE t.token_hash = 'TOKEN_HASH' AND t.revoked_s IS NULL;
SELECT id, station, pad, start_s, end_s FROM reservations
  WHERE NOT cancelled AND end_s > :t ORDER BY start_s;
INSERT INTO bookings (id, operator_id, status, source, destination, payload_kg, release_s,
  planner, charging, plan_json, created_s)
  VALUES (md5(random()::text), 1, 'booked', 'S01', 'S36', 0.5, :t, 'optimal', 'full',
  repeat('x', 2500), :t);
INSERT INTO reservations (station, pad, start_s, end_s, cancelled)
  VALUES ('pgbench' || :st, 0, :t + 600, :t + 1500, false),
         ('pgbench' || :st, 0, :t + 2400, :t + 3300, false);
COMMIT;
"""
"""One booking's transaction as SQL: the token check, the calendar read (every live row ending
after the release), the booking row (a plan-sized text) and two stop reservations on a station
of its own (so pgbench's transactions never conflict), in one transaction."""


def _pgbench(db_url: str, clients: int, seconds: int, tmp: Path) -> tuple[float, float, float]:
    """pgbench's transactions/s and p50/p99 latency [ms] for :data:`PGBENCH_SCRIPT`."""
    from skyroute.service.db import normalise_url
    from skyroute.service.security import hash_token

    name = normalise_url(db_url).database
    token = _token(db_url)
    script = tmp / "booking.sql"
    script.write_text(PGBENCH_SCRIPT.replace("TOKEN_HASH", hash_token(token)))
    logs = tmp / f"pgbench{clients}"
    logs.mkdir(exist_ok=True)
    cmd = ["pgbench", "-n", "-h", "127.0.0.1", "-U", "postgres", "-c", str(clients)]
    cmd += ["-j", str(min(clients, 4)), "-T", str(seconds), "-f", str(script)]
    cmd += ["-l", "--log-prefix", str(logs / "tx"), str(name)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=seconds + 120)
    tps = float(out.stdout.split("tps = ")[1].split()[0])
    lines = [line for f in logs.glob("tx*") for line in f.read_text().splitlines()]
    lat = [int(line.split()[2]) / 1000.0 for line in lines]  # third field: latency [us]
    return tps, pct(lat, 50), pct(lat, 99)


def _cpu_s(pid: int) -> float:
    """User + system CPU of a process and its children still alive [s] (Linux ``/proc``)."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0.0
    children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    for p in [pid, *map(int, children)]:
        fields = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()
        total += (int(fields[11]) + int(fields[12])) / tick
    return total


def _loads(loads: tuple[float, float, float]) -> str:
    return " ".join(f"{x:.1f}" for x in loads)


def run(quick: bool = False, airspace: tuple[bool, ...] = (True, False)) -> str:
    """The service table against pgbench (see the module docstring), each database served
    with airspace reservations on and off (``airspace``), pgbench run once per client count."""
    per_client = {1: 60, 4: 120, 16: 240} if quick else {1: 200, 4: 400, 16: 800}
    bench_s = 5 if quick else 10
    load_before = os.getloadavg()
    base_rate, base_ms = _in_process(_stream(per_client[1], seed=11))
    rows = []
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        dbs = _databases(tmp)
        cleanup = dbs.pop()[1]
        try:
            pgbench: dict[tuple[str, int], tuple[float, float, float]] = {}
            for kind, fresh, air in [(k, f, a) for k, f in dbs for a in airspace]:
                url = fresh()
                token = _token(url)
                proc, base = _serve(url, tmp / "server.log", air)
                try:
                    _load(base, token, _stream(6, seed=99), 2, prefix="warm")
                    for k, clients in enumerate((1, 4, 16)):
                        per_run = per_client[clients]
                        bodies = _stream(per_run, seed=11 + k)
                        cpu0 = _cpu_s(proc.pid)
                        out = _load(base, token, bodies, clients, prefix=f"c{clients}-")
                        cpu = _cpu_s(proc.pid) - cpu0
                        lat = [x * 1000.0 for x in out["latency"]]
                        rate = len(lat) / out["wall"]
                        if (kind, clients) not in pgbench:
                            pgbench[(kind, clients)] = (
                                _pgbench(fresh(), clients, bench_s, tmp)
                                if kind == "postgresql"
                                else (float("nan"),) * 3
                            )
                        tps, p50, p99 = pgbench[(kind, clients)]
                        med = {n: float(np.median(v)) for n, v in out["parts"].items()}
                        rows.append(
                            [
                                kind,
                                "on" if air else "off",
                                clients,
                                f"{len(lat)}/{per_run}",
                                rate,
                                pct(lat, 50),
                                pct(lat, 99),
                                1000.0 * cpu / max(1, len(lat)),
                                1000.0 * out["cpu"] / max(1, len(lat)),
                                med.get("read", float("nan")),
                                med.get("plan", float("nan")),
                                med.get("write", float("nan")),
                                tps,
                                p50,
                                p99,
                                rate / tps,
                            ]
                        )
                finally:
                    os.killpg(proc.pid, signal.SIGTERM)
                    proc.wait(timeout=30)
        finally:
            cleanup()
    header = [
        "database",
        "airspace",
        "clients",
        "booked",
        "bookings/s",
        "p50 ms",
        "p99 ms",
        "server CPU ms",
        "client CPU ms",
        "read ms",
        "plan ms",
        "write ms",
        "pgbench tps",
        "pgbench p50",
        "pgbench p99",
        "vs pgbench",
    ]
    title = (
        f"booking over HTTP ({NETWORK} x{SCALE:g}, {DRONE}, optimal planner, 2 server workers; "
        f"server CPU per booking, server-side medians) against pgbench running one booking's "
        f"transaction ({bench_s} s per client count)\n"
        f"in-process baseline: {base_rate:.1f} bookings/s, median {base_ms:.2f} ms per booking\n"
        f"load average (1, 5, 15 min) at the start {_loads(load_before)}, "
        f"at the end {_loads(os.getloadavg())}\n"
    )
    return title + table(header, rows)
