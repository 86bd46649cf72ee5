"""Close approaches on the planned tracks: what the airspace rules allow at real distances.

The airspace rules (:mod:`skyroute.model.airspace`) keep passing times apart, not distances.
This module measures the distances: each delivered leg is flown at constant velocity between
its stations over ``[depart_s, arrive_s]``, at the positions the BlueSky export uses (offsets
from the projection centre times the distance scale), at its level's altitude on a network
with flight levels (:func:`skyroute.model.levels.leg_cruise_altitude_m`), else at the cruise
altitude, else along the straight line between the rooftops. Climbs and descents at the
stations take no time, as in the flight times. Two legs of different plans of one fleet make a
*close approach* when they are closer than the separation minima horizontally and vertically
at once (50 m and 15 m by default, those of the BlueSky cross-check, docs/bluesky.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from skyroute.errors import ValidationError
from skyroute.model.levels import leg_cruise_altitude_m
from skyroute.model.network import Network
from skyroute.model.plan import Plan

SEPARATION_M = 50.0
"""Horizontal separation minimum of the planned-track check [m] (the BlueSky cross-check's)."""
VERTICAL_SEPARATION_M = 15.0
"""Vertical separation minimum of the planned-track check [m] (the BlueSky cross-check's)."""

Where = Literal["corridor", "station", "crossing"]


@dataclass(frozen=True, slots=True)
class CloseApproach:
    """Two planned legs of one fleet closer than both separation minima at once.

    Attributes
    ----------
    request_a, request_b
        The two plans' requests (in the order of the plans).
    leg_a, leg_b
        The legs, ``"S01->S02"``.
    where
        ``"corridor"`` (one segment, either direction), ``"station"`` (two segments with a
        common station) or ``"crossing"`` (no common station).
    time_s
        When they are closest horizontally while vertically too close [s].
    horizontal_m, vertical_m
        Their horizontal and vertical distance then [m].
    """

    request_a: str
    request_b: str
    leg_a: str
    leg_b: str
    where: Where
    time_s: float
    horizontal_m: float
    vertical_m: float


def _tracks(
    plans: Sequence[Plan], network: Network
) -> list[tuple[float, float, NDArray[np.float64], NDArray[np.float64], int, str, str, str]]:
    """Per leg: start, end [s], position at start and velocity (x, y, z) [m, m/s], plan index,
    request id, origin and target."""
    scale = network.distance_scale
    out = []
    for i, plan in enumerate(plans):
        if not plan.delivered:
            continue
        for f in plan.flights:
            u, v = network.index(f.origin), network.index(f.target)
            k = network.segment_index(u, v)
            cruise = leg_cruise_altitude_m(network, k) if k >= 0 else network.cruise_altitude_m
            z0 = float(network.altitude_m[u]) if cruise is None else cruise
            z1 = float(network.altitude_m[v]) if cruise is None else cruise
            p0 = np.array([network.x[u] * scale, network.y[u] * scale, z0])
            p1 = np.array([network.x[v] * scale, network.y[v] * scale, z1])
            d = f.arrive_s - f.depart_s
            vel = (p1 - p0) / d if d > 0 else np.zeros(3)
            out.append((f.depart_s, f.arrive_s, p0, vel, i, plan.request.id, f.origin, f.target))
    out.sort(key=lambda r: (r[0], r[4]))
    return out


def close_approaches(
    plans: Sequence[Plan],
    network: Network,
    separation_m: float = SEPARATION_M,
    vertical_separation_m: float = VERTICAL_SEPARATION_M,
) -> list[CloseApproach]:
    """Pairs of one fleet's planned legs closer than ``separation_m`` horizontally while
    closer than ``vertical_separation_m`` vertically, found exactly on the planned tracks.

    Each leg is flown at constant velocity from its start station to its end station over
    ``[depart_s, arrive_s]`` at the export's positions (offsets from the projection centre
    times the distance scale): at its level's altitude on a network with flight levels
    (:func:`skyroute.model.levels.leg_cruise_altitude_m`), at the cruise altitude, or along the
    line between the rooftops. Climbs and descents at the stations take no time (as in the
    flight times). Two legs' relative position is then linear in time: the times their
    vertical distance is below the minimum are one interval, and on it the horizontal distance
    is smallest at the vertex of a quadratic or an end. One approach per pair of legs of two
    different plans.
    """
    for label, value in (
        ("separation_m", separation_m),
        ("vertical_separation_m", vertical_separation_m),
    ):
        if not math.isfinite(value) or value <= 0:
            raise ValidationError(f"{label}: got {value!r}, expected a finite number > 0 [m]")
    tracks = _tracks(plans, network)
    found: list[CloseApproach] = []
    for a in range(len(tracks)):
        ta0, ta1, pa, va, ia, _ra, oa, da = tracks[a]
        for b in range(a + 1, len(tracks)):
            tb0, tb1, pb, vb, ib, _rb, ob, db = tracks[b]
            if tb0 >= ta1:
                break
            if ia == ib:
                continue
            hit = _closest(ta0, ta1, pa, va, tb0, tb1, pb, vb, vertical_separation_m)
            if hit is None or hit[1] >= separation_m:
                continue
            t, horizontal, vertical = hit
            shared = {oa, da} & {ob, db}
            where: Where = (
                "corridor" if {oa, da} == {ob, db} else "station" if shared else "crossing"
            )
            first, second = (a, b) if ia < ib else (b, a)
            found.append(
                CloseApproach(
                    tracks[first][5],
                    tracks[second][5],
                    f"{tracks[first][6]}->{tracks[first][7]}",
                    f"{tracks[second][6]}->{tracks[second][7]}",
                    where,
                    t,
                    horizontal,
                    vertical,
                )
            )
    return found


def _closest(
    ta0: float,
    ta1: float,
    pa: NDArray[np.float64],
    va: NDArray[np.float64],
    tb0: float,
    tb1: float,
    pb: NDArray[np.float64],
    vb: NDArray[np.float64],
    vertical_m: float,
) -> tuple[float, float, float] | None:
    """``(time, horizontal, vertical)`` of the horizontally closest moment of two legs while
    their vertical distance is below ``vertical_m``, or None if it never is."""
    lo, hi = max(ta0, tb0), min(ta1, tb1)
    if hi < lo:
        return None
    # relative position r(t) = r0 + w (t - lo)
    r0 = (pa + va * (lo - ta0)) - (pb + vb * (lo - tb0))
    w = va - vb
    # vertical: |r0z + wz s| < vertical_m for s in [0, hi - lo]
    s0, s1 = 0.0, hi - lo
    if w[2] == 0.0:
        if abs(r0[2]) >= vertical_m:
            return None
    else:
        e0, e1 = sorted(((-vertical_m - r0[2]) / w[2], (vertical_m - r0[2]) / w[2]))
        s0, s1 = max(s0, e0), min(s1, e1)
        if s1 <= s0:
            return None
    wh2 = float(w[0] ** 2 + w[1] ** 2)
    s = s0 if wh2 == 0.0 else min(max(-float(r0[0] * w[0] + r0[1] * w[1]) / wh2, s0), s1)
    r = r0 + w * s
    return lo + s, float(math.hypot(r[0], r[1])), float(abs(r[2]))
