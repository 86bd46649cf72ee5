"""A :class:`~skyroute.model.pads.PadCalendar` backed by the reservations table.

The calendar reads the pads' live reservations in the caller's transaction, answers the
planners' questions from that snapshot (through a :class:`MemoryPadCalendar`, so every planner
and the evaluator run unchanged), and turns :meth:`DatabasePadCalendar.reserve` and
:meth:`~DatabasePadCalendar.release` into rows written by :meth:`~DatabasePadCalendar.write`.
Whether the snapshot is still true at the write is the database's business: its guard refuses
an overlap (:mod:`.booking`). A row
that breaks the calendar's rules (it overlaps another, names a pad the station lacks, or is
empty) is skipped with a warning in the log: it is no client's doing.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
from sqlalchemy import insert, select, update
from sqlalchemy.orm import Session

from skyroute.errors import ValidationError
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar, PadCalendar, Reservation
from skyroute.service.tables import PadReservation

LOG = logging.getLogger("skyroute.service")


INSERT_RESERVATIONS = insert(PadReservation)
"""Reservation rows (Core; built once)."""


class DatabasePadCalendar:
    """The pad calendar of a snapshot of the reservations table.

    Reads go straight to the rows (one query, plain tuples, no ORM objects); reservations and
    releases are kept in memory, checked against the snapshot, and written by :meth:`write`
    in whichever transaction the caller chooses (one multi-row INSERT, one UPDATE).

    Parameters
    ----------
    session
        Session whose transaction reads the reservations (and, by default, writes them).
    network
        The network whose stations the rows name (by station id).
    since_s
        Only reservations ending after this time are read [s]: a plan for a request released
        at ``t`` never uses a pad before ``t``, so older rows cannot change it.
    booking_id
        Booking that new reservations belong to (None: background traffic).
    memory
        A calendar to plan against and reserve in instead of reading the table (a worker's
        :class:`~skyroute.service.mirror.CalendarMirror`; ``session`` is then not read).
    """

    def __init__(
        self,
        session: Session | None,
        network: Network,
        since_s: float = -math.inf,
        booking_id: str | None = None,
        *,
        memory: MemoryPadCalendar | None = None,
    ) -> None:
        self.session = session
        self.network = network
        self.booking_id = booking_id
        self._row_of: dict[int, int | None] = {}
        self._new: dict[int, dict[str, Any]] = {}
        self._released: list[int] = []
        if memory is not None:
            self._memory = memory
            return
        if session is None:
            raise ValueError("session: needed to read the reservations (or give memory)")
        self._memory = MemoryPadCalendar.for_network(network.pads)
        table = PadReservation.__table__.c
        query = select(table.id, table.station, table.pad, table.start_s, table.end_s)
        query = query.where(table.cancelled.is_(False))
        if math.isfinite(since_s):
            query = query.where(table.end_s > since_s)
        index = {sid: k for k, sid in enumerate(network.ids)}
        memory = self._memory
        for row_id, station_id, pad, start_s, end_s in session.connection().execute(
            query.order_by(table.start_s)
        ):
            station = index.get(station_id)
            if station is None:  # a station of another network cannot delay this one
                continue
            try:
                res = memory.reserve(station, pad, start_s, end_s, str(row_id))
            except ValidationError as error:
                # A row no booking could have written (an overlap, a missing pad, an empty
                # interval) is the database's fault, not the client's: skip it and say so.
                LOG.warning("reservation row %s skipped: %s", row_id, error)
                continue
            self._row_of[res.id] = row_id

    def station_count(self) -> int:
        """Number of stations."""
        return self._memory.station_count()

    def pad_count(self, station: int) -> int:
        """Number of pads at a station."""
        return self._memory.pad_count(station)

    def earliest_start(self, station: int, t_s: float, duration_s: float) -> tuple[float, int]:
        """Earliest start ``>= t_s`` of a charge of ``duration_s`` [s] and the pad it uses."""
        return self._memory.earliest_start(station, t_s, duration_s)

    def busy(self, station: int, pad: int) -> tuple[Sequence[float], Sequence[float]]:
        """Sorted starts and ends of one pad's reservations [s]."""
        return self._memory.busy(station, pad)

    def flat_arrays(self) -> tuple[np.ndarray, ...]:
        """The snapshot as the flat arrays compiled planners read (cached per version)."""
        return self._memory.flat_arrays()

    def reserve(
        self, station: int, pad: int, start_s: float, end_s: float, owner: str = ""
    ) -> Reservation:
        """Add a reservation, to be written by :meth:`write` (checked against the snapshot).

        Raises
        ------
        ValidationError
            If the pad does not exist, the interval is empty, or it overlaps the snapshot.
        """
        mem = self._memory.reserve(station, pad, start_s, end_s, owner)
        self._new[mem.id] = {
            "booking_id": self.booking_id,
            "station": self.network.ids[station],
            "pad": int(pad),
            "start_s": float(start_s),
            "end_s": float(end_s),
            "cancelled": False,
        }
        return mem

    def release(self, reservation_id: int) -> None:
        """Free a reservation (its row is marked cancelled by :meth:`write`)."""
        if reservation_id in self._new:
            del self._new[reservation_id]
        elif reservation_id in self._row_of:
            row_id = self._row_of.pop(reservation_id)
            if row_id is not None:
                self._released.append(row_id)
        else:
            raise ValidationError(f"reservation id: {reservation_id} is not in the calendar")
        self._memory.release(reservation_id)

    def new_stops(self) -> list[tuple[int, tuple[int, int, float, float]]]:
        """The reservations not yet written: ``(memory id, (station index, pad, start_s,
        end_s))`` each."""
        index = {sid: k for k, sid in enumerate(self.network.ids)}
        return [
            (mem_id, (index[row["station"]], row["pad"], row["start_s"], row["end_s"]))
            for mem_id, row in self._new.items()
        ]

    def pending(self) -> list[dict[str, Any]]:
        """The reservations :meth:`write` will insert, as column values, by start."""
        return sorted(self._new.values(), key=lambda row: (row["start_s"], row["station"]))

    def write(self, session: Session | None = None) -> list[dict[str, Any]]:
        """Insert the new reservations and cancel the released ones, in ``session``'s
        transaction (default: the one read from); returns the rows inserted.

        The database's guard (PostgreSQL's exclusion constraint, SQLite's triggers) refuses
        the statement if a committed row now overlaps one of them.
        """
        target = self.session if session is None else session
        if target is None:
            raise ValueError("session: needed to write the reservations")
        rows = self.pending()
        if rows:
            target.connection().execute(INSERT_RESERVATIONS, rows)  # Core, not the ORM's
        if self._released:
            released = PadReservation.id.in_(self._released)
            target.connection().execute(
                update(PadReservation).where(released).values(cancelled=True)
            )
        self._new.clear()
        self._released.clear()
        return rows

    def reservations(self) -> Iterator[Reservation]:
        """Every live reservation of the snapshot, by station, pad and start."""
        return self._memory.reservations()

    def copy(self) -> PadCalendar:
        """An independent in-memory copy of the snapshot (writes to it reach no database)."""
        return self._memory.copy()
