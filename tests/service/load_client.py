"""One load-test client process: books deliveries over HTTP and writes what it saw as JSON.

Run as ``python load_client.py URL TOKEN --client K --count N --out FILE``. Every booking has
its own Idempotency-Key; a 503 or a broken connection is retried with the same key (bounded);
about one booking in four is sent again after it succeeded, to check that the replay returns
the same booking. ``--mix meet`` books neighbour deliveries that meet head-on or cross.
Bounded in count; no time limit of its own (a loaded machine only makes it slower; the
calling test's limit, pytest-timeout, ends a run that hangs).
"""

from __future__ import annotations

import argparse
import json
import random
import time
from typing import Any

import httpx

STATIONS = [f"S{i}{j}" for i in range(3) for j in range(3)]
FAR = [
    (a, b)
    for a in STATIONS
    for b in STATIONS
    if abs(int(a[1]) - int(b[1])) == 2 or abs(int(a[2]) - int(b[2])) == 2
]
"""Pairs two grid cells apart: at the test scale most of them must stop to recharge."""
MEET = [
    pair
    for a, b, c, d in [
        ("S00", "S10", "S10", "S00"),  # head-on on one corridor
        ("S01", "S11", "S11", "S01"),
        ("S00", "S11", "S10", "S01"),  # two diagonals crossing mid-square
        ("S01", "S12", "S11", "S02"),
        ("S10", "S21", "S20", "S11"),
    ]
    for pair in ((a, b), (c, d))
]
"""Neighbour deliveries that meet head-on or cross when released together (``--mix meet``)."""


def order(rng: random.Random, t0: float, spread_s: float, pairs: list[Any]) -> dict[str, Any]:
    """A random delivery of ``pairs`` released within ``spread_s`` of ``t0``."""
    source, destination = rng.choice(pairs)
    return {
        "source": source,
        "destination": destination,
        "payload_kg": round(rng.uniform(0.0, 1.0), 3),
        "release_s": t0 + rng.uniform(0.0, spread_s),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("url")
    ap.add_argument("token")
    ap.add_argument("--client", type=int, required=True)
    ap.add_argument("--count", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--t0", type=float, default=1_900_000_000.0)
    ap.add_argument("--spread-s", type=float, default=3 * 3600.0)
    ap.add_argument("--retries", type=int, default=30)
    ap.add_argument("--mix", choices=["far", "meet"], default="far")
    args = ap.parse_args()
    rng = random.Random(args.client)
    headers = {"Authorization": f"Bearer {args.token}"}
    results: list[dict[str, Any]] = []
    with httpx.Client(base_url=args.url, headers=headers, timeout=None) as client:
        for i in range(args.count):
            key = f"client{args.client}-{i}"
            body = order(rng, args.t0, args.spread_s, FAR if args.mix == "far" else MEET)
            entry: dict[str, Any] = {"key": key, "body": body, "status": None, "id": None}
            statuses = []
            for _ in range(args.retries):
                try:
                    r = client.post("/v1/bookings", json=body, headers={"Idempotency-Key": key})
                except httpx.TransportError:
                    statuses.append("transport")
                    time.sleep(0.2)
                    continue
                statuses.append(r.status_code)
                if r.status_code in (200, 201):
                    entry["status"] = r.status_code
                    entry["id"] = r.json()["id"]
                    entry["reservations"] = r.json()["reservations"]
                    break
                if r.status_code != 503:
                    entry["status"] = r.status_code
                    entry["error"] = r.text[:500]
                    break
                time.sleep(0.05)
            entry["tries"] = statuses
            if statuses and all(s == "transport" for s in statuses):
                results.append(entry)
                break  # the server is gone: stop instead of hammering a closed port
            if entry["id"] is not None and rng.random() < 0.25:
                try:
                    again = client.post("/v1/bookings", json=body, headers={"Idempotency-Key": key})
                    entry["replay_status"] = again.status_code
                    entry["replay_id"] = again.json().get("id")
                except httpx.TransportError:
                    entry["replay_status"] = "transport"
            results.append(entry)
    with open(args.out, "w") as f:
        json.dump(results, f)


if __name__ == "__main__":
    main()
