"""Real servers and real databases for the service tests.

:class:`Server` runs ``skyroute serve`` as a child process in its own process group on a free
loopback port, so a test can stop it cleanly or ``kill -9`` it with all its workers.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import httpx

BIN = Path(sys.executable).parent
SKYROUTE = [sys.executable, "-m", "skyroute.cli"]
LON0, LAT0 = 151.2, -33.87
GRID_SCALE = 25.0
"""Distance scale that makes the grid's corner-to-corner deliveries stop to recharge."""
STOP_GRACE_S = 120.0
"""How long a stopped server may take to shut down before it is killed [s] (it fails no test)."""


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def write_grid_network(path: Path, pads: int = 1, isolated: bool = True) -> Path:
    """A 3 x 3 grid of stations about 400 m apart (one pad each) and, far away, an island.

    At :data:`GRID_SCALE` a delivery across the grid needs one or more charging stops, so
    concurrent bookings compete for the few pads. The island ``ISLAND`` is out of line-of-
    sight range of everything: no plan reaches it.
    """
    features: list[dict[str, Any]] = []
    for i in range(3):
        for j in range(3):
            features.append(
                {
                    "type": "Feature",
                    "geometry": {
                        "type": "Point",
                        "coordinates": [LON0 + i * 0.0045, LAT0 + j * 0.0036],
                    },
                    "properties": {
                        "id": f"S{i}{j}",
                        "name": f"Grid {i}{j}",
                        "altitude_m": 30.0,
                        "pads": pads,
                    },
                }
            )
    if isolated:
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [LON0 + 0.1, LAT0]},
                "properties": {"id": "ISLAND", "name": "Island", "altitude_m": 10.0, "pads": 1},
            }
        )
    data = {
        "type": "FeatureCollection",
        "properties": {"name": "grid9", "los_range_m": 600.0},
        "features": features,
    }
    path.write_text(json.dumps(data))
    return path


def run_cli(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    """Run the real ``skyroute`` command line."""
    proc = subprocess.run([*SKYROUTE, *args], capture_output=True, text=True, check=False)
    if check and proc.returncode != 0:
        raise AssertionError(f"skyroute {' '.join(args)} failed: {proc.stderr}")
    return proc


def create_token(db_url: str, operator: str, admin: bool = False) -> str:
    """A new token from ``skyroute token create``."""
    extra = ["--admin"] if admin else []
    out = run_cli("token", "create", "--db", db_url, "--operator", operator, *extra).stdout
    return out.strip()


def make_tokens(db_url: str, operators: dict[str, bool]) -> dict[str, str]:
    """Tokens made in-process (faster than the CLI): operator -> token, admin flags given."""
    from sqlalchemy.orm import sessionmaker

    from skyroute.service.db import open_database, write_session
    from skyroute.service.migrate import upgrade
    from skyroute.service.security import create_token as make

    engine = open_database(db_url)
    try:
        upgrade(engine)
        with write_session(sessionmaker(engine)) as session:
            return {name: make(session, name, admin) for name, admin in operators.items()}
    finally:
        engine.dispose()


class Server:
    """``skyroute serve`` on a free port; use as a context manager.

    Parameters
    ----------
    db_url
        Database URL.
    network
        Network file.
    workers
        uvicorn worker processes.
    extra
        More ``skyroute serve`` options.
    """

    def __init__(
        self, db_url: str, network: Path, workers: int = 2, extra: tuple[str, ...] = ()
    ) -> None:
        self.db_url = db_url
        self.network = network
        self.workers = workers
        self.extra = extra
        self.port = 0
        self.proc: subprocess.Popen[bytes] | None = None
        self.log_path: Path | None = None

    @property
    def url(self) -> str:
        """Base URL, e.g. ``http://127.0.0.1:PORT``."""
        return f"http://127.0.0.1:{self.port}"

    def start(self, log_path: Path, port: int | None = None) -> Server:
        """Start (on ``port``, or a free one) and wait until every worker answers ``/v1/health``.

        There is no time limit here: a loaded machine only makes the start slower, and the
        test's own limit (pytest-timeout, ``pyproject.toml``) ends a server that never comes up.
        A request sent before the workers listen fails at once (connection refused) and is
        repeated; one sent while a worker is still starting waits for it.
        """
        self.port = free_port() if port is None else port
        self.log_path = log_path
        cmd = [
            *SKYROUTE,
            "serve",
            "--db",
            self.db_url,
            "--port",
            str(self.port),
            "--workers",
            str(self.workers),
            "--network",
            str(self.network),
            "--distance-scale",
            str(GRID_SCALE),
            "--log-level",
            "warning",
            *self.extra,
        ]
        with open(log_path, "ab") as log:
            self.proc = subprocess.Popen(
                cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
            )
        while True:
            if self.proc.poll() is not None:
                raise AssertionError(f"server exited: {log_path.read_text()[-3000:]}")
            try:
                # Every worker must be up: ask a few times over separate connections.
                if all(
                    httpx.get(f"{self.url}/v1/health", timeout=None).status_code == 200
                    for _ in range(self.workers * 2)
                ):
                    return self
            except httpx.TransportError:
                time.sleep(0.1)  # not listening yet: poll again

    def stop(self) -> None:
        """SIGTERM the process group and wait; SIGKILL if it lingers."""
        if self.proc is None or self.proc.poll() is not None:
            return
        os.killpg(self.proc.pid, signal.SIGTERM)
        try:
            self.proc.wait(timeout=STOP_GRACE_S)
        except subprocess.TimeoutExpired:
            self.kill9()

    def kill9(self) -> None:
        """``kill -9`` the server and every worker at once."""
        if self.proc is None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait()

    def __enter__(self) -> Server:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.stop()


def auth(token: str) -> dict[str, str]:
    """The Authorization header of a token."""
    return {"Authorization": f"Bearer {token}"}


def count(db_url: str, sql: str, **params: float) -> int:
    """The one integer a ``SELECT count(*) ...`` query returns, on a connection of its own."""
    from sqlalchemy import create_engine, text

    from skyroute.service.db import normalise_url

    engine = create_engine(normalise_url(db_url))
    try:
        with engine.connect() as conn:
            n = conn.execute(text(sql), params).scalar_one()
    finally:
        engine.dispose()
    return int(n)


def overlap_count(db_url: str) -> int:
    """Pairs of live reservations of one pad whose time ranges overlap (SQL self-join)."""
    return count(
        db_url,
        "SELECT count(*) FROM reservations a JOIN reservations b "
        "ON a.station = b.station AND a.pad = b.pad AND a.id < b.id "
        "AND a.start_s < b.end_s AND b.start_s < a.end_s "
        "WHERE NOT a.cancelled AND NOT b.cancelled",
    )


def interval_conflicts(db_url: str) -> int:
    """Pairs of live airspace intervals of different bookings the schema's guard forbids
    (SQL self-join: one resource, overlapping windows, corridors in opposite directions)."""
    return count(
        db_url,
        "SELECT count(*) FROM airspace_intervals a JOIN airspace_intervals b "
        "ON a.resource = b.resource AND a.kind = b.kind AND a.id < b.id "
        "AND a.booking_id <> b.booking_id AND a.start_s < b.end_s AND b.start_s < a.end_s "
        "AND (a.kind = 'point' OR a.direction <> b.direction) "
        "WHERE NOT a.cancelled AND NOT b.cancelled",
    )


def airspace_conflicts(db_url: str, headway_s: float, tol_s: float = 1e-6) -> int:
    """Pairs of live booked legs of different bookings that meet by the model's rules on a
    corridor or at a station (SQL self-joins over ``airspace_legs``, not over the intervals
    the service derives from them): head-on while both are on it or less than the headway
    apart; one direction with entries or exits less than the headway apart, or overtaking;
    two passes of one station less than the headway apart."""
    gap = headway_s - tol_s
    corridor = count(
        db_url,
        "SELECT count(*) FROM airspace_legs a JOIN airspace_legs b ON a.id < b.id "
        "AND a.booking_id <> b.booking_id WHERE NOT a.cancelled AND NOT b.cancelled AND ("
        "(a.origin = b.target AND a.target = b.origin "
        " AND a.depart_s < b.arrive_s + :gap AND b.depart_s < a.arrive_s + :gap) OR "
        "(a.origin = b.origin AND a.target = b.target AND ("
        " abs(a.depart_s - b.depart_s) < :gap OR abs(a.arrive_s - b.arrive_s) < :gap "
        " OR (a.depart_s - b.depart_s) * (a.arrive_s - b.arrive_s) < 0)))",
        gap=gap,
    )
    passes = (
        "(SELECT id, booking_id, origin AS station, depart_s AS t FROM airspace_legs "
        "WHERE NOT cancelled UNION ALL SELECT id, booking_id, target, arrive_s "
        "FROM airspace_legs WHERE NOT cancelled)"
    )
    station = count(
        db_url,
        f"SELECT count(*) FROM {passes} a JOIN {passes} b ON a.station = b.station "
        "AND a.booking_id < b.booking_id AND abs(a.t - b.t) < :gap",
        gap=gap,
    )
    return corridor + station


def expected_reservations(plan: dict[str, Any]) -> list[tuple[str, int, float, float]]:
    """The pads a plan's stops hold, read from the plan JSON alone.

    A stop that charges holds its pad from the end of its wait to its departure.
    """
    out = []
    for leg in plan["legs"]:
        if leg["kind"] == "stop" and leg["pad"] >= 0 and leg["charge_s"] > 0:
            start = leg["arrive_s"] + leg["wait_s"]
            out.append((leg["station"], int(leg["pad"]), start, float(leg["depart_s"])))
    return sorted(out)


def stored_bookings(db_url: str) -> list[dict[str, Any]]:
    """Every booking with its plan and live reservations, read straight from the database."""
    from sqlalchemy import create_engine, text

    from skyroute.service.db import normalise_url

    engine = create_engine(normalise_url(db_url))
    try:
        with engine.connect() as conn:
            bookings = conn.execute(
                text("SELECT id, status, plan_json, idempotency_key FROM bookings")
            ).all()
            rows = conn.execute(
                text(
                    "SELECT booking_id, station, pad, start_s, end_s FROM reservations "
                    "WHERE NOT cancelled AND booking_id IS NOT NULL"
                )
            ).all()
    finally:
        engine.dispose()
    held: dict[str, list[tuple[str, int, float, float]]] = {}
    for bid, station, pad, start, end in rows:
        held.setdefault(bid, []).append((station, int(pad), float(start), float(end)))
    return [
        {
            "id": bid,
            "status": status,
            "plan": json.loads(plan),
            "key": key,
            "reservations": sorted(held.get(bid, [])),
        }
        for bid, status, plan, key in bookings
    ]


def same_reservations(
    got: list[tuple[str, int, float, float]], want: list[tuple[str, int, float, float]]
) -> bool:
    """Equal station and pad, times within 1 microsecond."""
    return len(got) == len(want) and all(
        g[0] == w[0] and g[1] == w[1] and abs(g[2] - w[2]) < 1e-6 and abs(g[3] - w[3]) < 1e-6
        for g, w in zip(sorted(got), sorted(want), strict=True)
    )


def one_operator(url: str, grid_path: Path, attempts: int = 8) -> tuple[Any, Any, Any, int]:
    """A migrated database with one operator, and the planning state of the grid network."""
    from sqlalchemy.orm import sessionmaker

    from skyroute.service.db import make_engine, write_session
    from skyroute.service.migrate import upgrade
    from skyroute.service.planning import PlanningState
    from skyroute.service.security import create_token
    from skyroute.service.settings import ServiceSettings
    from skyroute.service.tables import Token

    settings = ServiceSettings(
        db_url=url, network=str(grid_path), distance_scale=GRID_SCALE, max_attempts=attempts
    )
    state = PlanningState.from_settings(settings)
    engine = make_engine(url)
    upgrade(engine)
    sessions = sessionmaker(engine, expire_on_commit=False)
    with write_session(sessions) as session:
        create_token(session, "acme")
    with sessions() as session:
        operator_id = session.query(Token).one().operator_id
    return state, engine, sessions, operator_id
