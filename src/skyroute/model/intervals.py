"""Free time between forbidden intervals: the closed complement of sorted open intervals.

The airspace calendar (:mod:`skyroute.model.airspace`) forbids open intervals of departure
times; the safe departures of a window are the closed gaps between them. A departure at the
very end of a forbidden interval is safe (the intervals are open).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence


def safe_within(
    los: Sequence[float], his: Sequence[float], i: int, lo_s: float, hi_s: float
) -> Iterator[tuple[float, float]]:
    """The closed complement in ``[lo_s, hi_s]`` of sorted disjoint open intervals.

    Parameters
    ----------
    los, his
        Starts and ends of the open intervals ``(los[j], his[j])`` [s], sorted, disjoint.
    i
        First interval to look at: the first whose end is after ``lo_s`` (earlier ones
        cannot meet the window).
    lo_s, hi_s
        The window [s].

    Yields
    ------
    tuple of float
        The free closed intervals ``(start, end)`` in time order [s].
    """
    t = lo_s
    n = len(los)
    while i < n:
        lo, hi = los[i], his[i]
        if lo >= hi_s:
            break
        if lo >= t:
            yield t, lo
        if hi > t:
            t = hi
        if t > hi_s:
            return
        i += 1
    yield t, hi_s
