"""The booked flights in the database: the airspace snapshot planning reads and the rows a
booking writes.

A booking reads the live legs of ``airspace_legs`` into a
:class:`~skyroute.model.airspace.MemoryAirspaceCalendar` (a snapshot, like the pads'
:class:`~skyroute.service.calendar.DatabasePadCalendar`), plans around them, and writes its own
legs and their airspace intervals (migration 0003) in the transaction that writes its pads.
The database arbitrates between concurrent bookings: PostgreSQL's exclusion constraints (or
SQLite's triggers) refuse an interval that meets a committed one, and the booking is planned
again (:mod:`.booking`).

The intervals map the model's conflict rules (:mod:`skyroute.model.airspace`) to ranges, with
``w = h - 2 TIME_TOLERANCE_S`` (the headway less a margin for rounding, so the database is
never stricter than the model; docs/service.md, "Airspace in the database"):

* corridor (both directions one resource): ``[entry, exit + w)`` with the direction flown;
  two rows overlap in opposite directions exactly when the legs meet head-on;
* point (each station a leg leaves or reaches, each crossing it passes): ``[t, t + w)``;
  two rows overlap exactly when the passes are less than the headway apart. A leg's ends are
  stations, so this also catches two legs of one direction entering or leaving less than
  ``h`` apart.
"""

from __future__ import annotations

import math
from typing import Any

from sqlalchemy import insert, select
from sqlalchemy.orm import Session

from skyroute.model.airspace import TIME_TOLERANCE_S, MemoryAirspaceCalendar
from skyroute.model.crossings import Crossings
from skyroute.model.levels import corridor_key
from skyroute.model.network import Network
from skyroute.model.plan import Plan
from skyroute.service.tables import AirspaceInterval, AirspaceLeg, Booking


def window_s(headway_s: float) -> float:
    """Length a pass holds a point for, and a corridor is held past the exit [s]."""
    return headway_s - 2.0 * TIME_TOLERANCE_S


def interval_rows(
    network: Network,
    crossings: Crossings,
    headway_s: float,
    booking_id: str,
    segment: int,
    depart_s: float,
    arrive_s: float,
) -> list[dict[str, Any]]:
    """The ``airspace_intervals`` rows of one leg on directed ``segment`` (column values)."""
    w = window_s(headway_s)
    seg = network.segments
    u, v = int(seg.src[segment]), int(seg.dst[segment])
    a, b = corridor_key(network, u, v)  # with flight levels: one resource per direction
    rows = [
        {
            "booking_id": booking_id,
            "kind": "corridor",
            "resource": f"corridor:{a}-{b}",
            "direction": 1 if u < v else -1,
            "start_s": depart_s,
            "end_s": arrive_s + w,
            "cancelled": False,
        }
    ]
    d = arrive_s - depart_s
    passes = [(u, depart_s), (v, arrive_s)]
    passes += [(p, depart_s + f * d) for p, f in crossings.on(segment, network.n_stations)]
    for point, t in passes:
        rows.append(
            {
                "booking_id": booking_id,
                "kind": "point",
                "resource": f"point:{point}",
                "direction": 0,
                "start_s": t,
                "end_s": t + w,
                "cancelled": False,
            }
        )
    return rows


INSERT_LEGS = insert(AirspaceLeg)
"""Booked leg rows (Core; built once)."""

INSERT_INTERVALS = insert(AirspaceInterval)
"""Airspace interval rows (Core; built once)."""


class DatabaseAirspace:
    """A snapshot of the booked flights, and the legs a new booking adds to it.

    Parameters
    ----------
    session
        Session whose transaction reads the live legs.
    network, crossings
        The network the legs fly and its crossing points (found once per worker).
    headway_s
        Headway between two drones [s].
    since_s
        Only legs that can still meet a flight departing after this time are read [s].
    calendar
        A calendar to plan against and book in instead of reading the table (a worker's
        :class:`~skyroute.service.mirror.CalendarMirror`; ``session`` is then not read).
    """

    def __init__(
        self,
        session: Session | None,
        network: Network,
        crossings: Crossings,
        headway_s: float,
        since_s: float = -math.inf,
        *,
        calendar: MemoryAirspaceCalendar | None = None,
    ) -> None:
        self.network = network
        self._new: list[tuple[str, int, float, float]] = []
        if calendar is not None:
            self.calendar = calendar
            return
        if session is None:
            raise ValueError("session: needed to read the booked legs (or give calendar)")
        self.calendar = MemoryAirspaceCalendar(network, crossings, headway_s)
        table = AirspaceLeg.__table__.c
        query = select(table.booking_id, table.origin, table.target, table.depart_s, table.arrive_s)
        query = query.where(table.cancelled.is_(False))
        if math.isfinite(since_s):
            query = query.where(table.arrive_s > since_s - headway_s)
        index = {sid: k for k, sid in enumerate(network.ids)}
        owners: dict[str, list[tuple[int, float, float]]] = {}
        for owner, origin, target, depart_s, arrive_s in session.connection().execute(query):
            u, v = index.get(origin), index.get(target)
            k = -1 if u is None or v is None else network.segment_index(u, v)
            if k < 0:  # a leg of another network cannot meet this one's flights
                continue
            owners.setdefault(owner, []).append((k, depart_s, arrive_s))
        for owner, legs in owners.items():
            self.calendar.book(owner, legs, check=False)

    def book(self, plan: Plan) -> None:
        """Book a delivered plan's flights in the snapshot (checked), to be written.

        Raises
        ------
        ValidationError
            If a flight meets a booked one of the snapshot.
        """
        net = self.network
        legs = [
            (net.segment_index(net.index(f.origin), net.index(f.target)), f.depart_s, f.arrive_s)
            for f in plan.flights
        ]
        owner = plan.request.id
        self.calendar.book(owner, legs)
        self._new += [(owner, k, d0, d1) for k, d0, d1 in legs]

    def new_legs(self) -> list[tuple[int, float, float]]:
        """The flights not yet written: ``(segment, depart_s, arrive_s)`` each."""
        return [(k, d0, d1) for _owner, k, d0, d1 in self._new]

    def write(self, session: Session) -> int:
        """Insert the new legs and their intervals in ``session``'s transaction; returns the
        number of legs.

        The database's guard refuses the statement if a committed interval now meets one.
        """
        net, cal = self.network, self.calendar
        legs, intervals = [], []
        for owner, k, d0, d1 in self._new:
            u, v = int(net.segments.src[k]), int(net.segments.dst[k])
            legs.append(
                {
                    "booking_id": owner,
                    "origin": net.ids[u],
                    "target": net.ids[v],
                    "depart_s": d0,
                    "arrive_s": d1,
                    "cancelled": False,
                }
            )
            intervals += interval_rows(net, cal.crossings, cal.headway_s, owner, k, d0, d1)
        if legs:
            conn = session.connection()  # Core statements, not the ORM's bulk path
            conn.execute(INSERT_LEGS, legs)
            conn.execute(INSERT_INTERVALS, intervals)
        self._new.clear()
        return len(legs)


def query_airspace(
    session: Session, from_s: float = -math.inf, to_s: float = math.inf, limit: int = 10_000
) -> list[tuple[AirspaceLeg, int]]:
    """Live booked legs overlapping ``[from_s, to_s)``, by departure, with the owning
    operator's id."""
    query = (
        select(AirspaceLeg, Booking.operator_id)
        .join(Booking, AirspaceLeg.booking_id == Booking.id)
        .where(AirspaceLeg.cancelled.is_(False))
    )
    if math.isfinite(from_s):
        query = query.where(AirspaceLeg.arrive_s > from_s)
    if math.isfinite(to_s):
        query = query.where(AirspaceLeg.depart_s < to_s)
    query = query.order_by(AirspaceLeg.depart_s, AirspaceLeg.id).limit(limit)
    return [(row, op) for row, op in session.execute(query)]
