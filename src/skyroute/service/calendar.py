"""A :class:`~skyroute.model.pads.PadCalendar` backed by the reservations table.

The calendar reads the pads' live reservations inside the caller's transaction, answers the
planners' questions from that snapshot (through a :class:`MemoryPadCalendar`, so every planner
and the evaluator run unchanged), and turns :meth:`DatabasePadCalendar.reserve` and
:meth:`~DatabasePadCalendar.release` into rows of the same transaction. Whether the snapshot is
still true at commit is the database's business: SQLite holds the write lock for the whole
transaction, PostgreSQL's exclusion constraint refuses an overlap (:mod:`.booking`). A row
that breaks the calendar's rules (it overlaps another, names a pad the station lacks, or is
empty) is skipped with a warning in the log: it is no client's doing.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator, Sequence

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from skyroute.errors import StationNotFound, ValidationError
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar, PadCalendar, Reservation
from skyroute.service.tables import PadReservation

LOG = logging.getLogger("skyroute.service")


class DatabasePadCalendar:
    """The pad calendar of one transaction.

    Parameters
    ----------
    session
        Session whose transaction reads and writes the reservations.
    network
        The network whose stations the rows name (by station id).
    since_s
        Only reservations ending after this time are read [s]: a plan for a request released
        at ``t`` never uses a pad before ``t``, so older rows cannot change it.
    booking_id
        Booking that new reservations belong to (None: background traffic).
    """

    def __init__(
        self,
        session: Session,
        network: Network,
        since_s: float = -math.inf,
        booking_id: str | None = None,
    ) -> None:
        self.session = session
        self.network = network
        self.booking_id = booking_id
        self._memory = MemoryPadCalendar.for_network(network.pads)
        self._row_of: dict[int, PadReservation] = {}
        query = select(PadReservation).where(PadReservation.cancelled.is_(False))
        if math.isfinite(since_s):
            query = query.where(PadReservation.end_s > since_s)
        for row in session.scalars(query.order_by(PadReservation.start_s)):
            try:
                station = network.index(row.station, "reservation station")
            except StationNotFound:  # a station of another network cannot delay this one
                continue
            try:
                res = self._memory.reserve(station, row.pad, row.start_s, row.end_s, str(row.id))
            except ValidationError as error:
                # A row no booking could have written (an overlap, a missing pad, an empty
                # interval) is the database's fault, not the client's: skip it and say so.
                LOG.warning("reservation row %s skipped: %s", row.id, error)
                continue
            self._row_of[res.id] = row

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
        """Add a reservation row to the transaction (checked against the snapshot first).

        Raises
        ------
        ValidationError
            If the pad does not exist, the interval is empty, or it overlaps the snapshot.
        """
        mem = self._memory.reserve(station, pad, start_s, end_s, owner)
        row = PadReservation(
            booking_id=self.booking_id,
            station=self.network.ids[station],
            pad=int(pad),
            start_s=float(start_s),
            end_s=float(end_s),
            cancelled=False,
        )
        self.session.add(row)
        self._row_of[mem.id] = row
        return mem

    def release(self, reservation_id: int) -> None:
        """Mark a reservation cancelled (its pad is free again when the transaction commits)."""
        row = self._row_of.pop(reservation_id, None)
        if row is None:
            raise ValidationError(f"reservation id: {reservation_id} is not in the calendar")
        self._memory.release(reservation_id)
        row.cancelled = True

    def reservations(self) -> Iterator[Reservation]:
        """Every live reservation of the snapshot, by station, pad and start."""
        return self._memory.reservations()

    def copy(self) -> PadCalendar:
        """An independent in-memory copy of the snapshot (writes to it reach no database)."""
        return self._memory.copy()
