"""A worker's copy of the booked pads and flights that follows the database (PostgreSQL).

Planning a booking needs every live reservation and booked leg that could delay it. Reading
all of them and building the in-memory calendars again for every booking costs CPU in
proportion to everything booked (with a few thousand booked legs, tens of ms per booking).
:class:`CalendarMirror` keeps one :class:`~skyroute.model.pads.MemoryPadCalendar` and one
:class:`~skyroute.model.airspace.MemoryAirspaceCalendar` per worker, and before each booking
reads only the rows that changed since its last read (:meth:`CalendarMirror.sync`).

Which rows changed is PostgreSQL's own bookkeeping: every row version carries the id of the
transaction that wrote it (``xmin``), and a statement's snapshot knows the oldest transaction
still running (``pg_snapshot_xmin``). A transaction older than that had finished when the
statement ran, so its rows were in the statement's answer. Each read therefore asks for the
rows written by transactions at or after the previous read's oldest running one: that
catches a row committed late by a transaction that was open during an earlier read (row ids
alone would not: ids are drawn at insert, commits come in any order), and an ``UPDATE`` too
(a cancellation writes a new row version), so cancelled pads and flights leave the mirror.
Rows read twice are recognised by their id. The comparison is ``age(xmin) <= age(cursor)``,
which is safe across transaction id wrap-around.

The mirror is a cache: the database still arbitrates. A plan made against it is written in
its own transaction, which PostgreSQL's exclusion constraints refuse if it overlaps a
committed row (:mod:`.booking`). While a booking of this worker is between planning and
commit, its stops and flights are held in the mirror (:meth:`CalendarMirror.hold`), so the
worker's next bookings plan around them; they are released if the write fails
(:meth:`CalendarMirror.drop`) and matched to their rows when the commit is read back. A
committed row of another worker that overlaps a held stop means that booking will be refused
by the database, so its held stop is evicted. Anything else the mirror cannot follow (a row
that overlaps what it holds, a deleted row) makes it load everything again at the next sync;
it also does so every ``max_age_s`` seconds, which drops rows that ended before then.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import defaultdict
from collections.abc import Iterable
from typing import Any

from sqlalchemy import Connection, text
from sqlalchemy.orm import Session

from skyroute.errors import ValidationError
from skyroute.model.airspace import BookedLeg, MemoryAirspaceCalendar
from skyroute.model.crossings import Crossings
from skyroute.model.levels import corridor_key
from skyroute.model.network import Network
from skyroute.model.pads import MemoryPadCalendar

LOG = logging.getLogger("skyroute.service")

XID_WRAP = 2**32
"""Transaction ids (``xid``) are 32-bit; ``pg_snapshot_xmin`` gives a 64-bit ``xid8``."""

_SNAPSHOT = "(SELECT pg_snapshot_xmin(pg_current_snapshot())::text::bigint AS x) AS s"

RESERVATION_ROWS = text(
    f"SELECT s.x, r.id, r.booking_id, r.station, r.pad, r.start_s, r.end_s, r.cancelled "
    f"FROM {_SNAPSHOT} LEFT JOIN reservations AS r ON "
    "(CASE WHEN :full THEN NOT r.cancelled AND r.end_s > :since_s "
    "ELSE age(r.xmin) <= age(CAST(:cursor AS xid)) END) "
    "ORDER BY r.start_s"
)
"""The oldest running transaction of the statement's snapshot, and the reservation rows: the
live ones ending after ``since_s`` (a full load) or those written since ``cursor``. A LEFT JOIN,
so the snapshot comes back even when no row does."""

LEG_ROWS = text(
    f"SELECT s.x, l.id, l.booking_id, l.origin, l.target, l.depart_s, l.arrive_s, l.cancelled "
    f"FROM {_SNAPSHOT} LEFT JOIN airspace_legs AS l ON "
    "(CASE WHEN :full THEN NOT l.cancelled AND l.arrive_s > :since_s "
    "ELSE age(l.xmin) <= age(CAST(:cursor AS xid)) END)"
)
"""As :data:`RESERVATION_ROWS`, for the booked legs."""

Held = tuple[int, int, float, float]
"""A held stop in the mirror's pad calendar: ``(station index, pad, start_s, end_s)``."""


class SharedAirspace(MemoryAirspaceCalendar):
    """An airspace calendar whose sorted lists may be shared with copies: copy on write.

    Copying every corridor's and point's list for each booking cost a quarter of a booking's
    CPU with a few hundred booked flights, while a booking adds only its few legs. A
    :meth:`share` gives a copy that shares every list; from then on either side copies a
    list before it first inserts into it, so each sees only its own changes.
    (:meth:`~MemoryAirspaceCalendar.release` builds new lists and never writes a shared one.)
    """

    _mine: set[tuple[str, object]]
    """The lists this calendar may write in place (``("corridor", key)``, ``("point", p)``)."""

    @classmethod
    def empty(cls, network: Network, crossings: Crossings, headway_s: float) -> SharedAirspace:
        """An empty calendar."""
        out = cls(network, crossings, headway_s)
        out._mine = set()
        return out

    def share(self) -> SharedAirspace:
        """A copy sharing this calendar's lists; neither writes them in place from now on."""
        other = SharedAirspace.empty(self.network, self.crossings, self.headway_s)
        other._corridor = defaultdict(list, self._corridor)
        other._points = defaultdict(list, self._points)
        other._longest = dict(self._longest)
        other._legs = dict(self._legs)  # book() gives a new owner a list of its own
        self._mine.clear()
        return other

    def _insert(self, leg: BookedLeg) -> None:
        seg = self.network.segments
        u, v = int(seg.src[leg.segment]), int(seg.dst[leg.segment])
        key = corridor_key(self.network, u, v)  # one direction's own with flight levels
        if ("corridor", key) not in self._mine:
            self._corridor[key] = list(self._corridor.get(key, ()))
            self._mine.add(("corridor", key))
        crossed = self.crossings.on(leg.segment, self.network.n_stations)
        for point in [u, v, *(p for p, _f in crossed)]:
            if ("point", point) not in self._mine:
                self._points[point] = list(self._points.get(point, ()))
                self._mine.add(("point", point))
        super()._insert(leg)


class CalendarMirror:
    """The booked pads and flights of one worker, following the database.

    Parameters
    ----------
    network, crossings
        The network the rows name (by station id) and its crossing points.
    headway_s
        Headway between two drones [s].
    airspace
        Whether booked flights are followed too (False: pads only).
    horizon_s
        How far before now a full load starts [s]: rows that ended earlier cannot delay a
        booking (a booking's release is at most the release tolerance in the past).
    max_age_s
        A full load at least this often [s] (drops rows that ended long ago).

    Notes
    -----
    Threads: :meth:`sync` reads the database one thread at a time; everything that reads or
    changes the calendars (applying rows, planning, holding, dropping) runs under
    :attr:`lock`.
    """

    def __init__(
        self,
        network: Network,
        crossings: Crossings,
        headway_s: float,
        *,
        airspace: bool = True,
        horizon_s: float = 3600.0,
        max_age_s: float = 300.0,
    ) -> None:
        self.network = network
        self.crossings = crossings
        self.headway_s = headway_s
        self.airspace = airspace
        self.horizon_s = horizon_s
        self.max_age_s = max_age_s
        self.lock = threading.Lock()
        self._reading = threading.Lock()
        self._reads_started = 0  # reads of the database begun, and the last one finished
        self._reads_done = 0
        self._index = {sid: k for k, sid in enumerate(network.ids)}
        self.epoch = 0
        self.full_loads = 0
        self._reset()

    def _reset(self) -> None:
        """Empty calendars, to be filled by a full load at the next :meth:`sync`."""
        self.pads = MemoryPadCalendar.for_network(self.network.pads)
        self.air = SharedAirspace.empty(self.network, self.crossings, self.headway_s)
        self.epoch += 1
        self._rows: dict[int, int | None] = {}  # reservation row -> memory id (None: not held)
        self._legs: dict[int, bool] = {}  # leg row -> live
        self._held: dict[str, dict[int, Held]] = {}  # booking -> its memory ids not yet read
        self._held_air: set[str] = set()
        self._cursor: tuple[int, int] | None = None  # (reservations, legs); None: load all
        self._loaded_s = -math.inf

    def sync(self, db: Session | Connection, now_s: float | None = None) -> None:
        """Bring the mirror up to the database's committed state (one or two statements).

        A thread that waited while another thread's read ran, begun after this call, uses
        that read instead of making its own: either way the calendars then hold every row
        committed before this call.

        Parameters
        ----------
        db
            A connection (or session) reading with autocommit (each statement its own
            snapshot).
        now_s
            The time [s since the Unix epoch]; None: the clock's.
        """
        now = time.time() if now_s is None else now_s
        need = self._reads_started + 1  # a read that starts from now on will do
        with self._reading:
            if self._reads_done >= need:  # one did while this thread waited its turn
                return
            self._reads_started += 1
            with self.lock:
                cursor = self._cursor if now - self._loaded_s < self.max_age_s else None
            full = cursor is None
            params: dict[str, Any] = {
                "full": full,
                "since_s": now - self.horizon_s,
                "cursor": "0" if cursor is None else str(cursor[0] % XID_WRAP),
            }
            conn = db.connection() if isinstance(db, Session) else db
            res_rows = conn.execute(RESERVATION_ROWS, params).all()
            leg_rows: list[Any] = []
            if self.airspace:
                params["cursor"] = "0" if cursor is None else str(cursor[1] % XID_WRAP)
                leg_rows = list(conn.execute(LEG_ROWS, params).all())
            with self.lock:
                if full:
                    self._reset()
                    self._loaded_s = now
                    self.full_loads += 1
                consistent = self._apply_reservations(
                    sorted(res_rows, key=lambda row: not row[7]), full
                )
                consistent = self._apply_legs(leg_rows) and consistent
                x_legs = int(leg_rows[0][0]) if leg_rows else int(res_rows[0][0])
                self._cursor = (int(res_rows[0][0]), x_legs) if consistent else None
            self._reads_done = self._reads_started

    def _apply_reservations(self, rows: Iterable[Any], full: bool) -> bool:
        """Apply reservation rows; False if the mirror can no longer follow them.

        Cancellations first (a new row may reuse a pad another row of the same read frees).
        """
        for _x, row_id, booking_id, station_id, pad, start_s, end_s, cancelled in rows:
            if row_id is None:  # the LEFT JOIN's row when nothing changed
                continue
            known = self._rows.get(row_id, -1)
            if known == -1:
                station = self._index.get(station_id)
                if station is None:  # a station of another network cannot delay this one
                    self._rows[row_id] = None
                    continue
                # This worker's own booking, read back: its stop is in the calendar already.
                known = self._settle(booking_id, (station, pad, start_s, end_s))
                if known == -1 and not cancelled:
                    try:
                        known = self._reserve(station, pad, start_s, end_s, booking_id)
                    except ValidationError as error:
                        if not full:
                            LOG.info("calendar mirror: row %s does not fit (%s); reloading",
                                     row_id, error)
                            return False
                        # A row no booking could write: skip it and say so.
                        LOG.warning("reservation row %s skipped: %s", row_id, error)
                        known = None
                self._rows[row_id] = known
            if cancelled:  # cancelling is final
                if known is not None and known >= 0:
                    self.pads.release(known)
                self._rows[row_id] = None
        return True

    def _settle(self, booking_id: str | None, stop: Held) -> int:
        """The memory id of a held stop of ``booking_id`` equal to ``stop`` (no longer held
        from now on), or -1."""
        if booking_id is None or booking_id not in self._held:
            return -1
        held = self._held[booking_id]
        match = next((m for m, h in held.items() if h == stop), -1)
        if match != -1:
            del held[match]
            if not held:
                del self._held[booking_id]
        return match

    def _reserve(
        self, station: int, pad: int, start_s: float, end_s: float, owner: str | None
    ) -> int:
        """Reserve a committed row, evicting held stops it overlaps (their bookings will be
        refused by the database); returns the memory id."""
        try:
            return self.pads.reserve(station, pad, start_s, end_s, owner or "").id
        except ValidationError:
            evicted = False
            for held in self._held.values():
                for mem_id, (s, p, t0, t1) in list(held.items()):
                    if s == station and p == pad and t0 < end_s and start_s < t1:
                        self.pads.release(mem_id)
                        del held[mem_id]
                        evicted = True
            if not evicted:
                raise
            return self.pads.reserve(station, pad, start_s, end_s, owner or "").id

    def _apply_legs(self, rows: Iterable[Any]) -> bool:
        """Apply booked-leg rows (always followable: flights are booked unchecked)."""
        net = self.network
        new: dict[str, list[tuple[int, float, float]]] = {}
        settled: set[str] = set()
        for _x, row_id, owner, origin, target, depart_s, arrive_s, cancelled in rows:
            if row_id is None:
                continue
            known = self._legs.get(row_id)
            if known is None:
                u, v = self._index.get(origin), self._index.get(target)
                k = -1 if u is None or v is None else net.segment_index(u, v)
                known = k >= 0  # a leg of another network cannot meet this one's flights
                self._legs[row_id] = known
                if owner in self._held_air:  # this worker's own, read back: in already
                    settled.add(owner)
                elif known and not cancelled:
                    new.setdefault(owner, []).append((k, depart_s, arrive_s))
            if cancelled:  # a booking's legs are cancelled together
                if known:
                    new.pop(owner, None)
                    self.air.release(owner)
                self._legs[row_id] = False
        # A booking's legs commit together, so they are read back together.
        self._held_air -= settled
        for owner, legs in new.items():
            self.air.book(owner, legs, check=False)
        return True

    def copy(self) -> tuple[MemoryPadCalendar, MemoryAirspaceCalendar]:
        """Independent copies of the calendars to plan against without holding :attr:`lock`
        (copying the pads' sorted lists costs far less than building them from rows; the
        airspace's are shared until written, :class:`SharedAirspace`)."""
        with self.lock:
            return self.pads.copy(), self.air.share()

    def adopt(
        self,
        booking_id: str,
        stops: Iterable[Held],
        legs: list[tuple[int, float, float]] | None,
    ) -> int | None:
        """Add a booking planned against a :meth:`copy` to the calendars, checked, and hold
        it until it is committed; returns the epoch to :meth:`drop` it from, or None (nothing
        added) if a row read or a booking held since the copy overlaps one of its stops, or
        one of its flights (``legs``: ``(segment, depart_s, arrive_s)``) meets a booked one.
        """
        with self.lock:
            added: list[tuple[int, Held]] = []
            try:
                for stop in stops:
                    added.append((self.pads.reserve(*stop, booking_id).id, stop))
                if legs:
                    self.air.book(booking_id, legs)  # checked; adds nothing if one meets
            except ValidationError:
                for mem_id, _stop in added:
                    self.pads.release(mem_id)
                return None
            self.hold(booking_id, added, legs is not None)
            return self.epoch

    def hold(self, booking_id: str, stops: Iterable[tuple[int, Held]], flights: bool) -> None:
        """Record a booking's stops (memory ids and what they hold) and, if ``flights``, its
        flights, just added to the calendars and not yet committed. Call under :attr:`lock`."""
        held = dict(stops)
        if held:
            self._held[booking_id] = held
        if flights:
            self._held_air.add(booking_id)

    def drop(self, booking_id: str, epoch: int) -> None:
        """Release a held booking whose write failed (nothing if the mirror was reloaded
        since ``epoch``, which dropped it already)."""
        with self.lock:
            if epoch != self.epoch:
                return
            for mem_id in self._held.pop(booking_id, {}):
                self.pads.release(mem_id)
            if booking_id in self._held_air:
                self._held_air.discard(booking_id)
                self.air.release(booking_id)
