"""Proof under load and faults: 8 client processes x 50 bookings against 2 server workers.

Checked from the database itself, not from what the server says: no two live reservations of
one pad overlap (a SQL self-join), every booking holds exactly the pads its plan's stops use,
every idempotent retry returned the same booking; ``kill -9`` of the whole server mid-load
leaves only whole bookings, and a restarted server serves and honours the keys.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx
import pytest

from .support import (
    Server,
    airspace_conflicts,
    auth,
    expected_reservations,
    interval_conflicts,
    make_tokens,
    overlap_count,
    same_reservations,
    stored_bookings,
)

pytestmark = pytest.mark.xdist_group("service-load")

CLIENT = Path(__file__).with_name("load_client.py")
CLIENTS = 8
PER_CLIENT = 50


def database(kind: str, tmp_path: Path, request: pytest.FixtureRequest) -> str:
    if kind == "sqlite":
        return f"sqlite:///{tmp_path / 'load.db'}"
    make: Callable[[], str] = request.getfixturevalue("pg_database")
    return make()


def start_clients(
    server: Server, tokens: list[str], tmp_path: Path, count: int, *extra: str
) -> list[tuple[subprocess.Popen[bytes], Path]]:
    procs = []
    for k, token in enumerate(tokens):
        out = tmp_path / f"client{k}.json"
        cmd = [sys.executable, str(CLIENT), server.url, token, "--client", str(k)]
        cmd += ["--count", str(count), "--out", str(out), *extra]
        procs.append((subprocess.Popen(cmd), out))
    return procs


def finish(procs: list[tuple[subprocess.Popen[bytes], Path]]) -> list[dict[str, Any]]:
    entries: list[dict[str, Any]] = []
    for proc, out in procs:
        assert proc.wait() == 0
        entries.extend(json.loads(out.read_text()))
    return entries


def check_store(db_url: str) -> list[dict[str, Any]]:
    """The invariants read from the database; returns the stored bookings."""
    assert overlap_count(db_url) == 0
    stored = stored_bookings(db_url)
    for b in stored:
        assert b["status"] == "booked"
        want = expected_reservations(b["plan"])
        assert same_reservations(b["reservations"], want), b["id"]
    return stored


@pytest.mark.parametrize("kind", ["sqlite", "postgresql"])
def test_concurrent_bookings_never_double_book_a_pad(
    kind: str, tmp_path: Path, grid_path: Path, request: pytest.FixtureRequest
) -> None:
    url = database(kind, tmp_path, request)
    names = {f"operator{k % 4}": False for k in range(CLIENTS)}
    tokens = make_tokens(url, names)
    with Server(url, grid_path, workers=2).start(tmp_path / "server.log") as server:
        procs = start_clients(
            server, [tokens[f"operator{k % 4}"] for k in range(CLIENTS)], tmp_path, PER_CLIENT
        )
        entries = finish(procs)
    assert len(entries) == CLIENTS * PER_CLIENT
    failed = [e for e in entries if e["status"] not in (200, 201)]
    assert not failed, failed[:3]
    stored = check_store(url)
    by_key = {b["key"]: b for b in stored}
    assert len(stored) == len(by_key) == CLIENTS * PER_CLIENT
    for e in entries:
        b = by_key[e["key"]]
        assert b["id"] == e["id"]
        got = [(r["station"], r["pad"], r["start_s"], r["end_s"]) for r in e["reservations"]]
        assert same_reservations(got, b["reservations"])
        if "replay_status" in e:
            assert (e["replay_status"], e["replay_id"]) == (200, e["id"])
    assert sum(1 for e in entries if "replay_status" in e) > 50
    # The pads were contended: many plans wait for a pad, and every stop holds one.
    waits = [leg["wait_s"] for b in stored for leg in b["plan"]["legs"] if leg["kind"] == "stop"]
    assert len(waits) > CLIENTS * PER_CLIENT / 2
    assert sum(w > 0 for w in waits) > 20


MEET_CLIENTS = 16
MEET_PER_CLIENT = 6


@pytest.mark.parametrize("kind", ["sqlite", "postgresql"])
def test_concurrent_bookings_that_would_meet_are_planned_apart(
    kind: str, tmp_path: Path, grid_path: Path, request: pytest.FixtureRequest
) -> None:
    """16 clients book head-on and crossing neighbour deliveries released within 10 minutes:
    every booking commits, and self-joins over the stored legs and intervals find no two
    that meet (corridor and station rules) and no pad overlap; many were held on the ground."""
    url = database(kind, tmp_path, request)
    names = {f"operator{k % 4}": False for k in range(MEET_CLIENTS)}
    tokens = make_tokens(url, names)
    with Server(url, grid_path, workers=2).start(tmp_path / "server.log") as server:
        procs = start_clients(
            server,
            [tokens[f"operator{k % 4}"] for k in range(MEET_CLIENTS)],
            tmp_path,
            MEET_PER_CLIENT,
            "--mix",
            "meet",
            "--spread-s",
            "600",
        )
        entries = finish(procs)
    assert len(entries) == MEET_CLIENTS * MEET_PER_CLIENT
    failed = [e for e in entries if e["status"] not in (200, 201)]
    assert not failed, failed[:3]
    stored = check_store(url)
    assert len(stored) == MEET_CLIENTS * MEET_PER_CLIENT
    assert airspace_conflicts(url, 5.0) == 0
    assert interval_conflicts(url) == 0
    release = {e["key"]: e["body"]["release_s"] for e in entries}
    delayed = 0
    for b in stored:
        flights = [leg for leg in b["plan"]["legs"] if leg["kind"] == "flight"]
        delayed += flights[0]["depart_s"] > release[b["key"]] + 1e-6
    assert delayed > len(stored) / 4, delayed


@pytest.mark.parametrize("kind", ["sqlite", "postgresql"])
def test_kill_9_mid_load_leaves_whole_bookings_and_the_restarted_server_serves(
    kind: str, tmp_path: Path, grid_path: Path, request: pytest.FixtureRequest
) -> None:
    url = database(kind, tmp_path, request)
    token = make_tokens(url, {"fleet": False})["fleet"]
    server = Server(url, grid_path, workers=2).start(tmp_path / "server.log")
    procs = start_clients(server, [token] * 4, tmp_path, PER_CLIENT)
    while len(stored_bookings(url)) < 40:  # mid-load: wait for 40 committed bookings
        assert any(proc.poll() is None for proc, _ in procs), "the clients ended early"
        time.sleep(0.2)
    server.kill9()
    entries = finish(procs)
    assert any(e["tries"][-1:] == ["transport"] for e in entries), "the kill cut the load"
    before = check_store(url)
    assert len(before) >= 40
    with Server(url, grid_path, workers=2).start(tmp_path / "server2.log") as again:
        headers = auth(token)
        with httpx.Client(base_url=again.url, headers=headers, timeout=None) as c:
            for e in entries:
                key = {"Idempotency-Key": e["key"]}
                r = c.post("/v1/bookings", json=e["body"], headers=key)
                if e["id"] is not None:
                    assert (r.status_code, r.json()["id"]) == (200, e["id"])
                else:  # in flight at the kill: committed whole, or not at all
                    assert r.status_code in (200, 201), r.text
            fresh = c.post(
                "/v1/bookings",
                json={"source": "S00", "destination": "S22", "payload_kg": 0.3, "release_s": 2e9},
            )
            assert fresh.status_code == 201
    after = check_store(url)
    assert len({b["key"] for b in after if b["key"]}) == len(entries)
