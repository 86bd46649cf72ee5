"""The HTTP API against a real server (2 workers) on SQLite and on PostgreSQL.

Each test plans in its own time window (``window(k)``) so tests sharing a server do not meet
on the pads.
"""

from __future__ import annotations

import json
import time
from datetime import UTC, datetime
from typing import Any

import httpx
import pytest

from .conftest import Running
from .support import (
    GRID_SCALE,
    auth,
    create_token,
    expected_reservations,
    run_cli,
    same_reservations,
)

pytestmark = pytest.mark.xdist_group("service-api")

T0 = 4_102_473_600.0
"""2100-01-01T08:00:00Z [s since the Unix epoch]: far in the future, so a booking made in a
test window has not started and may be cancelled."""


def window(k: int) -> float:
    """Start of the k-th test's private time window (a day apart) [s]."""
    return T0 + 86_400.0 * k


def body(t: float, /, **over: Any) -> dict[str, Any]:
    out: dict[str, Any] = {
        "source": "S00",
        "destination": "S22",
        "payload_kg": 0.5,
        "release_s": t,
    }
    out.update(over)
    return out


def client(running: Running, who: str | None = "alpha") -> httpx.Client:
    headers = auth(running.tokens[who]) if who else {}
    return httpx.Client(base_url=running.server.url, headers=headers, timeout=None)


def test_health_needs_no_token_and_names_the_database(running: Running) -> None:
    with client(running, None) as c:
        r = c.get("/v1/health")
    assert r.status_code == 200
    assert r.json() == {"status": "ok", "database": running.kind}


@pytest.mark.parametrize(
    ("method", "path"),
    [
        ("GET", "/v1/network"),
        ("GET", "/v1/bookings"),
        ("GET", "/v1/bookings/abc"),
        ("DELETE", "/v1/bookings/abc"),
        ("POST", "/v1/bookings"),
        ("POST", "/v1/plans"),
        ("GET", "/v1/reservations"),
        ("GET", "/v1/airspace"),
        ("GET", "/v1/operators"),
    ],
)
def test_every_v1_route_but_health_needs_a_valid_token(
    running: Running, method: str, path: str
) -> None:
    payload = body(window(0)) if method == "POST" else None
    with client(running, None) as c:
        assert c.request(method, path, json=payload).status_code == 401
        bad = {"Authorization": "Bearer sky_not-a-token"}
        assert c.request(method, path, json=payload, headers=bad).status_code == 401
        basic = {"Authorization": "Basic YWxwaGE6YWxwaGE="}
        assert c.request(method, path, json=payload, headers=basic).status_code == 401


def test_admin_route_is_403_for_an_operator_token(running: Running) -> None:
    with client(running, "alpha") as c:
        assert c.get("/v1/operators").status_code == 403
    with client(running, "admin") as c:
        r = c.get("/v1/operators")
    assert r.status_code == 200
    assert {"alpha", "beta", "root"} <= {o["name"] for o in r.json()}


def test_revoked_token_is_refused(running: Running) -> None:
    token = create_token(running.db_url, "gamma")
    with httpx.Client(base_url=running.server.url, headers=auth(token)) as c:
        assert c.get("/v1/bookings").status_code == 200
        run_cli("token", "revoke", "--db", running.db_url, token)
        assert c.get("/v1/bookings").status_code == 401


def test_network_has_what_a_map_needs(running: Running, grid_path: Any) -> None:
    from skyroute.io.geojson import load_network

    net = load_network(grid_path)
    with client(running) as c:
        r = c.get("/v1/network")
    assert r.status_code == 200
    data = r.json()
    assert [s["id"] for s in data["stations"]] == list(net.ids)
    first = data["stations"][0]
    assert set(first) == {"id", "name", "lon", "lat", "altitude_m", "pads"}
    assert (first["lon"], first["lat"], first["pads"]) == (151.2, -33.87, 1)
    assert data["segment_count"] == net.n_segments == len(data["segments"])
    assert data["no_fly_zones"]["type"] == "FeatureCollection"
    assert data["distance_scale"] == GRID_SCALE
    assert data["drone"]["name"]


def test_plan_is_the_cli_plan_and_reserves_nothing(running: Running, grid_path: Any) -> None:
    release = window(1)
    with client(running) as c:
        first = c.post("/v1/plans", json=body(release))
        again = c.post("/v1/plans", json=body(release))
        held = c.get("/v1/reservations", params={"from_s": release, "to_s": release + 86_400})
    assert first.status_code == 200, first.text
    assert held.json() == []
    cli = run_cli(
        "plan",
        "--network",
        str(grid_path),
        "--distance-scale",
        str(GRID_SCALE),
        "--source",
        "S00",
        "--destination",
        "S22",
        "--payload-kg",
        "0.5",
        "--release-s",
        repr(release),
        "--planner",
        "optimal",
        "--json",
    )
    want = json.loads(cli.stdout)[0]
    got, got_again = first.json(), again.json()
    for plan in (want, got, got_again):
        plan.pop("compute_ms")
        plan.pop("request")
    want.pop("context")  # the CLI's record of its options; the service's are its settings
    assert got == want
    assert got_again == want
    assert want["stops"] >= 1


def test_booking_holds_its_stops_and_cancelling_frees_them(running: Running) -> None:
    release = window(2)
    with client(running) as c:
        one = c.post("/v1/bookings", json=body(release))
        assert one.status_code == 201, one.text
        b1 = one.json()
        assert b1["status"] == "booked"
        assert b1["operator"] == "alpha"
        want = expected_reservations(b1["plan"])
        assert want, "the grid at this scale must make the drone stop"
        got = sorted((r["station"], r["pad"], r["start_s"], r["end_s"]) for r in b1["reservations"])
        assert same_reservations(got, want)
        # The answer spliced from the stored plan is the response model's document.
        assert one.headers["content-type"] == "application/json"
        assert c.get(f"/v1/bookings/{b1['id']}").json() == b1
        # The same delivery at the same time cannot use the same pads at the same times.
        two = c.post("/v1/bookings", json=body(release)).json()
        busy = {(r["station"], r["pad"]): (r["start_s"], r["end_s"]) for r in b1["reservations"]}
        for r in two["reservations"]:
            if (r["station"], r["pad"]) in busy:
                s, e = busy[(r["station"], r["pad"])]
                assert r["end_s"] <= s or r["start_s"] >= e
        assert two["plan"]["delivery_time_s"] > b1["plan"]["delivery_time_s"]
        # Cancelling frees the pads: a new booking gets the first one's plan again.
        gone = c.delete(f"/v1/bookings/{b1['id']}")
        assert gone.status_code == 200
        assert gone.json()["status"] == "cancelled"
        assert gone.json()["reservations"] == []
        ids = {r.get("booking_id") for r in c.get("/v1/reservations").json()}
        assert b1["id"] not in ids
        assert two["id"] in ids
        c.delete(f"/v1/bookings/{two['id']}")
        three = c.post("/v1/bookings", json=body(release)).json()
        c.delete(f"/v1/bookings/{three['id']}")
    assert three["plan"]["legs"] == b1["plan"]["legs"]


def test_a_booking_whose_flight_has_started_is_not_cancelled(running: Running) -> None:
    # released half a minute ago (within the release tolerance): the drone is flying
    started = round(time.time()) - 30.0
    with client(running) as c:
        made = c.post("/v1/bookings", json=body(started))
        assert made.status_code == 201, made.text
        booking = made.json()
        assert booking["reservations"], "the grid at this scale must make the drone stop"
        refused = c.delete(f"/v1/bookings/{booking['id']}")
        assert refused.status_code == 409, refused.text
        answer = refused.json()
        assert answer["booking"] == booking["id"]
        assert answer["start_s"] == started
        when = datetime.fromtimestamp(started, UTC).isoformat(timespec="seconds")
        assert f"booking {booking['id']}: its flight started at {when}" in answer["detail"]
        # nothing changed: still booked, and its pads are still held
        kept = c.get(f"/v1/bookings/{booking['id']}").json()
        assert kept["status"] == "booked"
        assert kept["reservations"] == booking["reservations"]
        held = c.get("/v1/reservations", params={"from_s": started, "to_s": started + 86_400})
        assert booking["id"] in {r.get("booking_id") for r in held.json()}
        # a booking that starts later is cancelled as before
        later = c.post("/v1/bookings", json=body(round(time.time()) + 3_600.0)).json()
        assert c.delete(f"/v1/bookings/{later['id']}").json()["status"] == "cancelled"


def test_idempotency_key_returns_the_same_booking(running: Running) -> None:
    release = window(3)
    key = {"Idempotency-Key": "order-17"}
    with client(running) as c:
        first = c.post("/v1/bookings", json=body(release), headers=key)
        n_held = len(c.get("/v1/reservations").json())
        again = c.post("/v1/bookings", json=body(release), headers=key)
        assert first.status_code == 201
        assert again.status_code == 200
        assert again.json() == first.json()
        assert len(c.get("/v1/reservations").json()) == n_held
        assert len([b for b in c.get("/v1/bookings").json() if b["id"] == first.json()["id"]]) == 1
        other = c.post("/v1/bookings", json=body(release, payload_kg=0.2), headers=key)
        assert other.status_code == 422
        assert "Idempotency-Key" in other.text
    with client(running, "beta") as c:  # keys belong to one operator
        theirs = c.post("/v1/bookings", json=body(release + 3600), headers=key)
        assert theirs.status_code == 201
        assert theirs.json()["id"] != first.json()["id"]


def test_one_operator_cannot_read_or_cancel_another_s_booking(running: Running) -> None:
    release = window(4)
    with client(running, "alpha") as c:
        mine = c.post("/v1/bookings", json=body(release)).json()
    with client(running, "beta") as c:
        assert c.get(f"/v1/bookings/{mine['id']}").status_code == 404
        assert c.delete(f"/v1/bookings/{mine['id']}").status_code == 404
        assert mine["id"] not in {b["id"] for b in c.get("/v1/bookings").json()}
        seen = c.get("/v1/reservations", params={"from_s": release, "to_s": release + 86_400})
        assert seen.json(), "other operators' reservations are visible, without their ids"
        assert all(not r["mine"] and r.get("booking_id") is None for r in seen.json())
    with client(running, "alpha") as c:
        assert c.get(f"/v1/bookings/{mine['id']}").json()["status"] == "booked"
        seen = c.get("/v1/reservations", params={"from_s": release, "to_s": release + 86_400})
        assert all(r["mine"] and r["booking_id"] == mine["id"] for r in seen.json())
    with client(running, "admin") as c:
        seen = c.get("/v1/reservations", params={"from_s": release, "to_s": release + 86_400})
        assert {r["booking_id"] for r in seen.json()} == {mine["id"]}
        assert not any(r["mine"] for r in seen.json())


def test_release_time_in_rfc3339_is_the_same_as_release_s(running: Running) -> None:
    with client(running) as c:
        a = c.post("/v1/plans", json=body(window(5))).json()
        b = c.post(
            "/v1/plans",
            json=body(0.0, release_s=None, release_time="2100-01-06T09:00:00+01:00"),
        ).json()
    assert window(5) == 4_102_905_600.0  # 2100-01-06T08:00:00Z
    assert a["legs"] == b["legs"]


@pytest.mark.parametrize(
    ("over", "field"),
    [
        ({"payload_kg": 50.0}, "payload_kg"),
        ({"payload_kg": -1.0}, "payload_kg"),
        ({"payload_kg": "heavy"}, "payload_kg"),
        ({"payload_kg": True}, "payload_kg"),
        ({"payload_kg": "0.5"}, "payload_kg"),
        ({"release_s": "4102473600"}, "release_s"),
        ({"release_s": False}, "release_s"),
        ({"source": 1}, "source"),
        ({"source": "NOPE"}, "source"),
        ({"destination": "NOPE"}, "destination"),
        ({"destination": "S00"}, "destination"),
        ({"release_s": -5.0}, "release_s"),
        ({"release_s": 1e11}, "release_s"),
        ({"release_s": None}, "release_s"),
        ({"release_time": "2027-01-20T09:00:00+01:00"}, "release_s"),
        ({"release_s": None, "release_time": "2027-01-20T09:00:00"}, "release_time"),
        ({"release_s": None, "release_time": "next tuesday"}, "release_time"),
        ({"planner": "teleport"}, "planner"),
        ({"planner": "los", "charging": "partial"}, "charging"),
        ({"charging": "half"}, "charging"),
        ({"colour": "red"}, "colour"),
    ],
)
def test_bad_bodies_get_422_naming_the_field(
    running: Running, over: dict[str, Any], field: str
) -> None:
    with client(running) as c:
        for path in ("/v1/plans", "/v1/bookings"):
            r = c.post(path, json=body(window(6), **over))
            assert r.status_code == 422, r.text
            assert field in r.text
        assert c.get("/v1/reservations", params={"from_s": window(6)}).json() == []


@pytest.mark.parametrize(
    "booking_id", ["%00", "abc", "%20" * 32, "A" * 32, "0" * 33, "%C3%A9" * 16, "x" * 5000]
)
def test_ids_no_booking_can_have_get_404(running: Running, booking_id: str) -> None:
    with client(running) as c:
        for method in ("GET", "DELETE"):
            r = c.request(method, f"/v1/bookings/{booking_id}")
            assert r.status_code == 404, (method, r.text)
            assert r.json()["detail"].startswith("booking: no booking")
            assert len(r.content) < 500


def test_a_booking_released_in_the_past_gets_422_naming_the_release_and_now(
    running: Running,
) -> None:
    past = round(time.time()) - 3_600.0
    with client(running) as c:
        before = time.time()
        r = c.post("/v1/bookings", json=body(past))
        after = time.time()
        assert c.post("/v1/plans", json=body(past)).status_code == 200  # planning is allowed
    assert r.status_code == 422, r.text
    (error,) = r.json()["detail"]
    assert error["loc"] == ["body", "release_s"]
    assert f"got {past:.3f}" in error["msg"]
    assert datetime.fromtimestamp(past, UTC).isoformat(timespec="seconds") in error["msg"]
    now = float(error["msg"].split("earlier than now ")[1].split()[0])
    assert before - 1 <= now <= after + 1


def test_non_finite_numbers_get_422(running: Running) -> None:
    raw = '{"source": "S00", "destination": "S22", "payload_kg": NaN, "release_s": 1e400}'
    with client(running) as c:
        r = c.post("/v1/bookings", content=raw, headers={"content-type": "application/json"})
    assert r.status_code == 422
    assert "payload_kg" in r.text
    assert "release_s" in r.text


def test_undeliverable_gets_422_with_the_planner_s_reason(running: Running) -> None:
    with client(running) as c:
        r = c.post("/v1/bookings", json=body(window(7), destination="ISLAND"))
        assert r.status_code == 422
        data = r.json()
        assert data["reason"]
        assert data["reason"] in data["detail"][0]["msg"]
        assert data["plan"]["status"] == "unsuccessful"
        ids = {b["plan"]["destination"] for b in c.get("/v1/bookings").json()}
    assert "ISLAND" not in ids


def test_airspace_lists_the_booked_legs_and_cancelling_frees_them(running: Running) -> None:
    """``GET /v1/airspace``: a booking's flights as its plan has them, booking id only to
    its operator (and admins), none once it is cancelled."""
    release = window(40)
    span = {"from_s": release, "to_s": release + 86_400}
    with client(running) as c:
        booked = c.post("/v1/bookings", json=body(release))
        assert booked.status_code == 201, booked.text
        mine = c.get("/v1/airspace", params=span).json()
        before = c.get("/v1/airspace", params={"from_s": release - 3600, "to_s": release})
        flights = [leg for leg in booked.json()["plan"]["legs"] if leg["kind"] == "flight"]
        assert len(flights) >= 2
        want = [
            {
                "origin": f["from"],
                "target": f["to"],
                "depart_s": f["depart_s"],
                "arrive_s": f["arrive_s"],
                "mine": True,
                "booking_id": booked.json()["id"],
            }
            for f in flights
        ]
        assert mine == want
        assert before.json() == []
        with client(running, "beta") as other:
            theirs = other.get("/v1/airspace", params=span).json()
        assert theirs == [{**leg, "mine": False, "booking_id": None} for leg in want]
        with client(running, "admin") as admin:
            seen = admin.get("/v1/airspace", params=span).json()
        assert seen == [{**leg, "mine": False} for leg in want]
        assert c.delete(f"/v1/bookings/{booked.json()['id']}").status_code == 200
        assert c.get("/v1/airspace", params=span).json() == []
        assert c.get("/v1/airspace", params={"from_s": "soon"}).status_code == 422
