"""Other operators' pad use, written once into the database so every worker sees the same.

The background process of :func:`skyroute.model.pads.add_background_traffic` is generated per
UTC day (seeded by the service seed and the day number) for the day the service starts and the
next one. A day is filled once: the fact is recorded in ``service_meta`` in the same
transaction, which takes the write lock (SQLite) or an advisory lock (PostgreSQL) first, so
concurrent workers do not fill it twice. Background charges that would overlap a reservation
already booked are left out.
"""

from __future__ import annotations

import math

from sqlalchemy import Engine, text
from sqlalchemy.orm import Session, sessionmaker

from skyroute.errors import ValidationError
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
from skyroute.service.calendar import DatabasePadCalendar
from skyroute.service.db import write_session
from skyroute.service.tables import Setting

DAY_S = 86_400.0
BACKGROUND_LOCK = 7_290_412_002
"""PostgreSQL advisory lock key held while filling background traffic."""


def fill_background(
    engine: Engine,
    sessions: sessionmaker[Session],
    network: Network,
    utilisation: float,
    seed: int,
    now_s: float,
    days: int = 2,
) -> int:
    """Fill the days from ``now_s``'s UTC day on with background charges; returns rows added."""
    if utilisation <= 0.0:
        return 0
    first = math.floor(now_s / DAY_S)
    added = 0
    with write_session(sessions) as session:
        if engine.dialect.name == "postgresql":
            session.execute(text("SELECT pg_advisory_xact_lock(:k)"), {"k": BACKGROUND_LOCK})
        for day in range(first, first + days):
            key = f"background/{seed}/{utilisation!r}/{day}"
            if session.get(Setting, key) is not None:
                continue
            horizon = (day * DAY_S, (day + 1) * DAY_S)
            fresh = MemoryPadCalendar.for_network(network.pads)
            add_background_traffic(fresh, seed * 100_003 + day, utilisation, horizon)
            calendar = DatabasePadCalendar(session, network, since_s=horizon[0])
            for res in fresh.reservations():
                try:
                    calendar.reserve(res.station, res.pad, res.start_s, res.end_s, "background")
                except ValidationError:  # a booking already holds the pad then
                    continue
                added += 1
            calendar.write()
            session.add(Setting(key=key, value=str(added)))
            session.flush()
    return added
