"""Airspace reservations in the database: the schema's guard, and bookings planned apart."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import shapely
from sqlalchemy import exc, text

from skyroute.model.request import Request
from skyroute.service.db import make_engine
from skyroute.service.migrate import upgrade

from .support import (
    GRID_SCALE,
    airspace_conflicts,
    interval_conflicts,
    one_operator,
    overlap_count,
)
from .test_service_store import T0, fresh

pytestmark = pytest.mark.xdist_group("service-store")

H = 5.0


@pytest.fixture(params=["sqlite", "postgresql"])
def engine_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    return fresh(request.param, tmp_path, request)


def test_the_schema_refuses_conflicting_airspace_intervals(engine_url: str) -> None:
    """Hand-typed rows: the exclusion constraints (PostgreSQL) or triggers (SQLite) refuse a
    head-on pair on one corridor and two passes of one point; they allow one direction, one
    booking, touching windows and cancelled rows."""
    engine = make_engine(engine_url)
    upgrade(engine)
    with engine.begin() as conn:
        conn.execute(text("INSERT INTO operators (name, created_s) VALUES ('acme', 0)"))
        op_id = conn.execute(text("SELECT id FROM operators")).scalar_one()
        for b in ("a", "b"):
            conn.execute(
                text(
                    "INSERT INTO bookings (id, operator_id, status, source, destination, "
                    "payload_kg, release_s, planner, charging, plan_json, created_s) VALUES "
                    "(:id, :op, 'booked', 'S00', 'S10', 0, 0, 'optimal', 'full', '{}', 0)"
                ),
                {"id": b * 32, "op": op_id},
            )
    insert = text(
        "INSERT INTO airspace_intervals (booking_id, kind, resource, direction, start_s, "
        "end_s, cancelled) VALUES (:b, :kind, :res, :dir, :s, :e, :c)"
    )

    def add(b: str, kind: str, res: str, d: int, s: float, e: float, c: bool = False) -> None:
        with engine.begin() as conn:
            conn.execute(
                insert,
                {"b": b * 32, "kind": kind, "res": res, "dir": d, "s": s, "e": e, "c": c},
            )

    add("a", "corridor", "corridor:0-1", 1, T0, T0 + 30)
    add("b", "corridor", "corridor:0-1", 1, T0 + 10, T0 + 40)  # same direction: not here
    add("a", "corridor", "corridor:0-1", -1, T0 + 40, T0 + 42)  # touching, and own rows
    add("b", "corridor", "corridor:0-1", -1, T0 + 30, T0 + 60)  # touching [a, b) windows
    add("b", "corridor", "corridor:0-1", -1, T0 + 20, T0 + 50, c=True)  # cancelled
    add("b", "corridor", "corridor:0-2", -1, T0, T0 + 50)  # another corridor
    add("a", "point", "point:9", 0, T0, T0 + H)
    add("b", "point", "point:9", 0, T0 + H, T0 + 2 * H)  # exactly the headway apart
    add("a", "point", "point:9", 0, T0 - 2, T0 - 2 + H)  # the same booking
    refused = [
        ("b", "corridor", "corridor:0-1", -1, T0 + 29.999, T0 + 45),
        ("b", "point", "point:9", 0, T0 - 4.9, T0 + 0.1),
    ]
    for row in refused:
        with pytest.raises(exc.IntegrityError, match="airspace_"):
            add(*row)  # type: ignore[arg-type]
    with pytest.raises(exc.IntegrityError, match="airspace_"), engine.begin() as conn:
        conn.execute(text("UPDATE airspace_intervals SET cancelled = false WHERE cancelled"))
    assert interval_conflicts(engine_url) == 0
    engine.dispose()


def _crossing_time(legs: list[dict[str, Any]], coords: dict[str, tuple[float, float]]) -> float:
    """When a diagonal leg passes the centre of its grid square (shapely, lon/lat)."""
    (leg,) = legs
    a, b = coords[leg["origin"]], coords[leg["target"]]
    line = shapely.LineString([a, b])
    f = line.project(shapely.Point((a[0] + b[0]) / 2, (a[1] + b[1]) / 2), normalized=True)
    return float(leg["depart_s"] + f * (leg["arrive_s"] - leg["depart_s"]))


@pytest.mark.parametrize("kind", ["sqlite", "postgresql"])
def test_head_on_and_crossing_bookings_are_planned_apart(
    kind: str, tmp_path: Path, request: pytest.FixtureRequest, grid_path: Path
) -> None:
    """Two head-on deliveries and two crossing ones released together: the second of each
    pair waits on the ground, both commit, and no two booked legs meet."""
    from skyroute.service.booking import book, cancel
    from skyroute.service.planning import Order

    url = fresh(kind, tmp_path, request)
    state, engine, sessions, operator_id = one_operator(url, grid_path)
    coords = {sid: (float(x), float(y)) for sid, x, y in _lonlat(grid_path)}
    made: dict[str, Any] = {}
    pairs = [("S00", "S10", "S10", "S00"), ("S00", "S11", "S10", "S01")]
    for n, (a, b, c, d) in enumerate(pairs):
        release = T0 + 10_000.0 * n
        for src, dst in ((a, b), (c, d)):
            order = Order(Request("x", src, dst, release, 0.5))
            result = book(sessions, state, operator_id, order)
            assert result.created
            made[src + dst] = result.booking
    legs = _legs(url)
    first, second = legs[made["S00S10"].id], legs[made["S10S00"].id]
    assert len(first) == len(second) == 1
    assert second[0]["depart_s"] >= first[0]["arrive_s"] + H - 1e-6  # head-on: after it
    assert second[0]["depart_s"] > T0  # a ground delay
    one, two = legs[made["S00S11"].id], legs[made["S10S01"].id]
    assert two[0]["depart_s"] > T0 + 10_000.0
    assert abs(_crossing_time(two, coords) - _crossing_time(one, coords)) >= H - 1e-3
    assert airspace_conflicts(url, H) == 0
    assert interval_conflicts(url) == 0
    assert overlap_count(url) == 0
    # cancelling the first releases its airspace: the head-on delivery now leaves on time
    cancel(sessions, operator_id, made["S00S10"].id, now_s=T0 - 100.0)
    again = book(sessions, state, operator_id, Order(Request("x", "S10", "S00", T0, 0.5)))
    assert _legs(url)[again.booking.id][0]["depart_s"] == T0
    engine.dispose()


def _lonlat(path: Path) -> list[tuple[str, float, float]]:
    import json

    data = json.loads(path.read_text())
    return [(f["properties"]["id"], *f["geometry"]["coordinates"][:2]) for f in data["features"]]


def _legs(url: str) -> dict[str, list[dict[str, Any]]]:
    engine = make_engine(url)
    out: dict[str, list[dict[str, Any]]] = {}
    with engine.connect() as conn:
        for row in conn.execute(
            text(
                "SELECT booking_id, origin, target, depart_s, arrive_s FROM airspace_legs "
                "WHERE NOT cancelled ORDER BY depart_s"
            )
        ).mappings():
            out.setdefault(row["booking_id"], []).append(dict(row))
    engine.dispose()
    return out


@pytest.mark.parametrize("kind", ["sqlite", "postgresql"])
def test_head_on_bookings_on_two_flight_levels_both_leave_on_time(
    kind: str, tmp_path: Path, request: pytest.FixtureRequest, grid_path: Path
) -> None:
    """With 2 flight levels the two directions of a corridor are two resources: a head-on
    pair released together commits with no ground delay, the database's guard agreeing."""
    from skyroute.service.booking import book
    from skyroute.service.planning import Order, PlanningState
    from skyroute.service.settings import ServiceSettings

    url = fresh(kind, tmp_path, request)
    _, engine, sessions, operator_id = one_operator(url, grid_path)
    state = PlanningState.from_settings(
        ServiceSettings(db_url=url, network=str(grid_path), distance_scale=GRID_SCALE, levels=2)
    )
    made = {}
    for src, dst in (("S00", "S10"), ("S10", "S00")):
        result = book(sessions, state, operator_id, Order(Request("x", src, dst, T0, 0.5)))
        assert result.created
        made[src + dst] = result.booking.id
    legs = _legs(url)
    first, second = legs[made["S00S10"]], legs[made["S10S00"]]
    assert len(first) == len(second) == 1
    assert first[0]["depart_s"] == second[0]["depart_s"] == T0  # no ground delay
    # on one level they would meet head-on (the legs' own self-join, which knows no levels)
    assert airspace_conflicts(url, H) == 1
    assert interval_conflicts(url) == 0
    engine.dispose()
