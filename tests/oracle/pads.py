"""The oracle's own pad calendar and pad rule (SPEC section 4, docs/model.md).

A station has ``pads`` identical pads; committed reservations are half-open intervals
``[start, end)`` per pad. A drone arriving at ``t`` that needs a charge of ``c`` seconds starts
at the earliest ``t' >= t`` at which some pad is free over ``[t', t' + c)``; gaps between
reservations are usable only if the whole charge fits (no preemption, no overtaking); ties
go to the lowest pad.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Sequence

Loader = Callable[[int, int], Iterable[tuple[float, float]]]
"""``(station, pad) -> [(start_s, end_s), ...]``: one pad's committed reservations."""


class Pads:
    """Committed reservations of every pad of a network.

    ``loader`` (optional) supplies a pad's reservations the first time that pad is looked at
    (a large calendar is then read only where a plan stops).
    """

    def __init__(self, pads_per_station: Sequence[int], loader: Loader | None = None) -> None:
        self.count = [int(p) for p in pads_per_station]
        self.busy: dict[tuple[int, int], list[tuple[float, float]]] = {}
        self._loader = loader

    @classmethod
    def with_reservations(cls, pads_per_station: Sequence[int],
                          reservations: Iterable[tuple[int, int, float, float]]) -> Pads:
        """A calendar holding ``(station, pad, start_s, end_s)`` reservations."""
        out = cls(pads_per_station)
        for station, pad, start, end in reservations:
            out.reserve(station, pad, start, end)
        return out

    def _load(self, station: int, pad: int) -> list[tuple[float, float]]:
        key = (station, pad)
        if key not in self.busy:
            slots = sorted((float(a), float(b)) for a, b in (
                self._loader(station, pad) if self._loader else ()))
            for (_, b), (a, _) in itertools.pairwise(slots):
                assert b <= a, f"overlapping reservations on pad {key}"
            self.busy[key] = slots
        return self.busy[key]

    def reserve(self, station: int, pad: int, start_s: float, end_s: float) -> None:
        """Commit ``[start_s, end_s)`` on one pad (it must not overlap that pad's others)."""
        assert 0 <= pad < self.count[station], (station, pad)
        slots = self._load(station, pad)
        assert all(not (a < end_s and b > start_s) for a, b in slots), (station, pad, start_s)
        slots.append((float(start_s), float(end_s)))
        slots.sort()

    def intervals(self, station: int, pad: int) -> list[tuple[float, float]]:
        """The reservations of one pad, by start."""
        return self._load(station, pad)

    def is_free(self, station: int, pad: int, start_s: float, charge_s: float) -> bool:
        """True if the pad has no reservation meeting ``[start_s, start_s + charge_s)``."""
        end = start_s + charge_s
        return all(not (a < end and b > start_s) for a, b in self.intervals(station, pad))

    def earliest_start(self, station: int, t_s: float, charge_s: float) -> tuple[float, int]:
        """Earliest ``t' >= t_s`` at which some pad is free for the whole charge, and the pad.

        On one pad the earliest feasible start is ``t_s`` itself or the end of one of its
        reservations (moving a feasible start earlier keeps it feasible until it meets
        ``t_s`` or a reservation's end), so those candidates are tried in increasing order.
        Returns ``(inf, -1)`` at a station without pads.
        """
        best, best_pad = math.inf, -1
        for pad in range(self.count[station]):
            ends = sorted(b for _, b in self.intervals(station, pad) if b > t_s)
            for cand in (t_s, *ends):
                if self.is_free(station, pad, cand, charge_s):
                    break
            else:  # pragma: no cover - after the last end the pad is free
                raise AssertionError("no start found")
            if cand < best:
                best, best_pad = cand, pad
        return best, best_pad
