"""Recharging pads: per-station calendars of committed reservations, and background traffic.

A pad is busy over ``[charge start, departure)``. A drone arriving at ``t`` that needs a charge
of length ``c`` starts at the earliest ``t' >= t`` such that some pad is free over
``[t', t' + c)``; gaps between reservations are used only if the whole charge fits (no
preemption, no overtaking of committed reservations) (SPEC section 4).

:class:`PadCalendar` is the small interface planners and the simulator use;
:class:`MemoryPadCalendar` keeps it in memory. Another store (a database) can implement the
same protocol.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from skyroute.errors import ValidationError


@dataclass(frozen=True, slots=True)
class Reservation:
    """A committed use of one pad.

    Attributes
    ----------
    id
        Unique within its calendar.
    station
        Station index.
    pad
        Pad number at that station (0-based).
    start_s, end_s
        The pad is busy over ``[start_s, end_s)`` [s].
    owner
        Who holds it (a request id, or ``"background"``).
    """

    id: int
    station: int
    pad: int
    start_s: float
    end_s: float
    owner: str = ""


@runtime_checkable
class PadCalendar(Protocol):
    """Reservations of the recharging pads of every station."""

    def station_count(self) -> int:
        """Number of stations."""
        ...

    def pad_count(self, station: int) -> int:
        """Number of pads at a station."""
        ...

    def earliest_start(self, station: int, t_s: float, duration_s: float) -> tuple[float, int]:
        """Earliest start ``>= t_s`` of a charge of ``duration_s`` and the pad it uses.

        Returns ``(inf, -1)`` if the station has no pad.
        """
        ...

    def reserve(
        self, station: int, pad: int, start_s: float, end_s: float, owner: str = ""
    ) -> Reservation:
        """Commit a reservation; raises if it overlaps one already on that pad."""
        ...

    def release(self, reservation_id: int) -> None:
        """Remove a reservation."""
        ...

    def busy(self, station: int, pad: int) -> tuple[Sequence[float], Sequence[float]]:
        """Sorted starts and ends of the reservations on one pad [s]."""
        ...

    def reservations(self) -> Iterator[Reservation]:
        """Every reservation, by station, pad and start."""
        ...

    def copy(self) -> PadCalendar:
        """An independent copy (for running planners on the same state)."""
        ...


def earliest_fit(
    starts: Sequence[float], ends: Sequence[float], t_s: float, duration_s: float
) -> float:
    """Earliest ``t' >= t_s`` with ``[t', t' + duration_s)`` free of the busy intervals.

    Parameters
    ----------
    starts, ends
        Sorted, non-overlapping busy intervals ``[start, end)`` of one pad [s].
    """
    k = bisect_right(ends, t_s)
    cand = t_s
    n = len(starts)
    while k < n:
        if starts[k] >= cand + duration_s:
            break
        cand = max(cand, ends[k])
        k += 1
    return cand


def earliest_stay(
    calendar: PadCalendar, station: int, t_s: float, charge_s: float, depart_s: float
) -> tuple[float, int]:
    """Earliest start of a stay that charges ``charge_s`` and holds until ``depart_s``.

    A drone landing at ``t_s`` needs a pad over ``[t', max(t' + charge_s, depart_s))``; ``t'``
    is the earliest time ``>= t_s`` at which some pad is free for that whole stay (no
    preemption; ties to the lowest pad). In one free interval ``[g0, g1)`` of a pad the best
    start is ``max(t_s, g0)``, feasible when both the charge's end and ``depart_s`` are
    ``<= g1`` (docs/model.md, airspace).

    Returns
    -------
    tuple of float and int
        ``(t', pad)``, or ``(inf, -1)`` when the station has no pad.
    """
    best, best_pad = math.inf, -1
    for pad in range(calendar.pad_count(station)):
        starts, ends = calendar.busy(station, pad)
        k = bisect_right(ends, t_s)  # reservations ending by t_s leave the pad free after
        gap_start = ends[k - 1] if k else -math.inf
        while True:
            begin = max(t_s, gap_start)
            if begin >= best:
                break
            s = starts[k] if k < len(starts) else math.inf
            if begin + charge_s <= s and depart_s <= s:
                best, best_pad = begin, pad
                break
            gap_start = ends[k]
            k += 1
    return best, best_pad


@dataclass(slots=True)
class MemoryPadCalendar:
    """In-memory pad calendar.

    Parameters
    ----------
    pads
        Number of pads per station index.
    """

    pads: tuple[int, ...]
    _starts: dict[tuple[int, int], list[float]] = field(default_factory=dict, repr=False)
    _ends: dict[tuple[int, int], list[float]] = field(default_factory=dict, repr=False)
    _by_id: dict[int, Reservation] = field(default_factory=dict, repr=False)
    _next_id: int = 0
    _version: int = 0
    _flat: tuple[int, tuple[np.ndarray, ...]] | None = field(default=None, repr=False)

    @classmethod
    def for_network(cls, pads: Sequence[int] | np.ndarray) -> MemoryPadCalendar:
        """An empty calendar for stations with these pad counts."""
        return cls(tuple(int(p) for p in pads))

    def station_count(self) -> int:
        """Number of stations."""
        return len(self.pads)

    def pad_count(self, station: int) -> int:
        """Number of pads at a station."""
        return self.pads[station]

    def busy(self, station: int, pad: int) -> tuple[Sequence[float], Sequence[float]]:
        """Sorted starts and ends of one pad's reservations [s]."""
        key = (station, pad)
        return self._starts.get(key, []), self._ends.get(key, [])

    def earliest_start(self, station: int, t_s: float, duration_s: float) -> tuple[float, int]:
        """Earliest start of a charge of ``duration_s`` at or after ``t_s``; lowest pad on ties."""
        best, best_pad = math.inf, -1
        for pad in range(self.pads[station]):
            starts, ends = self.busy(station, pad)
            start = earliest_fit(starts, ends, t_s, duration_s) if starts else t_s
            if start < best:
                best, best_pad = start, pad
                if start == t_s:
                    break
        return best, best_pad

    def reserve(
        self, station: int, pad: int, start_s: float, end_s: float, owner: str = ""
    ) -> Reservation:
        """Commit a reservation of ``pad`` over ``[start_s, end_s)``.

        Raises
        ------
        ValidationError
            If the pad does not exist, the interval is empty or not finite, or it overlaps a
            reservation already committed on that pad.
        """
        if not 0 <= pad < self.pads[station]:
            raise ValidationError(
                f"reservation pad: got {pad} at station {station}, "
                f"which has {self.pads[station]} pads"
            )
        if not (math.isfinite(start_s) and math.isfinite(end_s)) or end_s <= start_s:
            raise ValidationError(
                f"reservation interval: got [{start_s}, {end_s}), expected finite start < end"
            )
        key = (station, pad)
        starts = self._starts.setdefault(key, [])
        ends = self._ends.setdefault(key, [])
        k = bisect_right(starts, start_s)
        if (k > 0 and ends[k - 1] > start_s) or (k < len(starts) and starts[k] < end_s):
            raise ValidationError(
                f"reservation [{start_s}, {end_s}) overlaps another on station {station} pad {pad}"
            )
        starts.insert(k, start_s)
        ends.insert(k, end_s)
        res = Reservation(self._next_id, station, pad, float(start_s), float(end_s), owner)
        self._by_id[res.id] = res
        self._next_id += 1
        self._version += 1
        return res

    def release(self, reservation_id: int) -> None:
        """Remove a reservation by id."""
        res = self._by_id.pop(reservation_id, None)
        if res is None:
            raise ValidationError(f"reservation id: {reservation_id} is not in the calendar")
        key = (res.station, res.pad)
        k = self._starts[key].index(res.start_s)
        del self._starts[key][k]
        del self._ends[key][k]
        self._version += 1

    def flat_arrays(self) -> tuple[np.ndarray, ...]:
        """``(pad_base, iv_ptr, iv_start, iv_end)``: all busy intervals as flat arrays.

        Pad ``p`` of station ``v`` is slot ``pad_base[v] + p``; its sorted intervals are
        ``iv_start[iv_ptr[slot]:iv_ptr[slot + 1]]`` and the matching ``iv_end`` [s]. Cached
        until the next reservation or release (compiled planners read these).
        """
        if self._flat is not None and self._flat[0] == self._version:
            return self._flat[1]
        flat = flatten_calendar(self)
        self._flat = (self._version, flat)
        return flat

    def reservations(self) -> Iterator[Reservation]:
        """Every reservation, by station, pad and start."""
        yield from sorted(self._by_id.values(), key=lambda r: (r.station, r.pad, r.start_s))

    def copy(self) -> MemoryPadCalendar:
        """An independent copy."""
        return MemoryPadCalendar(
            self.pads,
            {k: list(v) for k, v in self._starts.items()},
            {k: list(v) for k, v in self._ends.items()},
            dict(self._by_id),
            self._next_id,
            self._version,
            self._flat,
        )

    def utilisation(self, t0_s: float, t1_s: float) -> float:
        """Busy fraction of all pads over ``[t0_s, t1_s)``."""
        total = sum(self.pads) * (t1_s - t0_s)
        if total <= 0:
            return 0.0
        busy = 0.0
        for res in self._by_id.values():
            busy += max(0.0, min(res.end_s, t1_s) - max(res.start_s, t0_s))
        return busy / total


def flatten_calendar(calendar: PadCalendar) -> tuple[np.ndarray, ...]:
    """``(pad_base, iv_ptr, iv_start, iv_end)``: every pad's busy intervals as flat arrays.

    Pad ``p`` of station ``v`` is slot ``pad_base[v] + p``; its sorted intervals are
    ``iv_start[iv_ptr[slot]:iv_ptr[slot + 1]]`` and the matching ``iv_end`` [s]. Works for any
    :class:`PadCalendar`; compiled planners read these arrays.
    """
    n = calendar.station_count()
    counts = np.array([calendar.pad_count(v) for v in range(n)], dtype=np.int64)
    pad_base = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=pad_base[1:])
    starts: list[float] = []
    ends: list[float] = []
    iv_ptr = np.zeros(int(pad_base[-1]) + 1, dtype=np.int64)
    slot = 0
    for v in np.flatnonzero(counts):
        for p in range(int(counts[v])):
            s, e = calendar.busy(int(v), p)
            starts.extend(s)
            ends.extend(e)
            slot = int(pad_base[v]) + p + 1
            iv_ptr[slot] = len(starts)
    return pad_base, iv_ptr, np.asarray(starts, dtype=np.float64), np.asarray(ends, np.float64)


def add_background_traffic(
    calendar: PadCalendar,
    seed: int,
    utilisation: float,
    horizon_s: tuple[float, float],
    mean_charge_s: float = 1800.0,
) -> int:
    """Fill the pads with other operators' charges at a target utilisation.

    Each pad alternates idle and busy periods: busy periods are uniform in
    ``[0.5, 1.5] * mean_charge_s``, idle periods exponential with mean
    ``mean_charge_s * (1 - u) / u``, so drones of other operators arrive as a Poisson stream
    and the long-run busy fraction is ``u``. Every pad starts in steady state at
    ``horizon_s[0]`` (see Notes), so the busy share is ``u`` at every time of the window.

    Parameters
    ----------
    calendar
        Calendar to add to.
    seed
        Random seed.
    utilisation
        Target busy fraction of every pad, in [0, 1).
    horizon_s
        Time window to fill [s].
    mean_charge_s
        Mean length of one background charge [s].

    Returns
    -------
    int
        Number of reservations added.

    Notes
    -----
    A pad is an alternating renewal process with busy lengths ``B`` (mean ``m``) and idle
    lengths ``I`` (mean ``m (1 - u) / u``). Seen at a time far from its start, it is busy with
    probability ``E[B] / (E[B] + E[I]) = u``. Given busy, the busy period in progress is
    length-biased, with density ``b f_B(b) / m`` (long periods cover more time), and the time
    already spent in it is uniform over its length, so the remaining busy time ``R`` has the
    equilibrium density ``P(B > r) / m`` (Cox, *Renewal Theory*, 1962; Ross, *Stochastic
    Processes*, 2nd ed., 1996, chapter 3). For ``B`` uniform on ``[m/2, 3m/2]`` the
    length-biased density is ``b / m^2`` there, with distribution function
    ``(b^2 - m^2/4) / (2 m^2)``, inverted as ``b = m sqrt(1/4 + 2 v)`` for ``v`` uniform on
    [0, 1); then ``R = U b`` with ``U`` uniform on [0, 1), so ``R`` has density ``1/m`` on
    ``[0, m/2]`` and ``(3m/2 - r) / m^2`` on ``[m/2, 3m/2]`` (mean ``13 m / 24``). Given
    idle, the remaining idle time is exponential with the idle mean, the exponential being
    memoryless. The periods after the first are drawn afresh. Starting each pad this way makes
    the process stationary from ``horizon_s[0]`` on: the busy share is ``u`` at the window
    start and at every later time.
    """
    if not 0.0 <= utilisation < 1.0:
        raise ValidationError(f"utilisation: got {utilisation!r}, expected a value in [0, 1)")
    if utilisation == 0.0:
        return 0
    if not mean_charge_s > 0:
        raise ValidationError(f"mean_charge_s: got {mean_charge_s!r}, expected > 0")
    t0, t1 = horizon_s
    rng = np.random.default_rng(seed)
    mean_idle = mean_charge_s * (1.0 - utilisation) / utilisation
    added = 0
    for station in range(calendar.station_count()):
        for pad in range(calendar.pad_count(station)):
            t, length = _initial_phase(rng, utilisation, mean_charge_s, mean_idle)
            t += t0
            while t < t1:
                start, end = max(t, t0), min(t + length, t1)
                if end > start:
                    calendar.reserve(station, pad, start, end, owner="background")
                    added += 1
                t = t + length + rng.exponential(mean_idle)
                length = rng.uniform(0.5, 1.5) * mean_charge_s
    return added


def _initial_phase(
    rng: np.random.Generator, utilisation: float, mean_charge_s: float, mean_idle_s: float
) -> tuple[float, float]:
    """Start of a pad's first busy period relative to the window start [s], and its length [s].

    Busy at the window start with probability ``utilisation``: the busy period in progress is
    drawn length-biased and the window start falls uniformly inside it, so the start is
    negative. Otherwise the first busy period starts after an exponential idle time. See
    :func:`add_background_traffic`, Notes.
    """
    if rng.random() < utilisation:
        length = mean_charge_s * math.sqrt(0.25 + 2.0 * rng.random())
        remaining = rng.random() * length
        return remaining - length, length
    return rng.exponential(mean_idle_s), rng.uniform(0.5, 1.5) * mean_charge_s
