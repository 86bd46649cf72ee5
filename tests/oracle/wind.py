"""The oracle's own wind (SPEC section 1, docs/model.md "Units and frames").

Users give the speed and the direction the wind blows FROM, clockwise from north. The air
moves toward ``theta = 270 deg - from_deg`` in the east/north frame of the segment heading
``beta = atan2(dy, dx)``; the relative wind is ``alpha = theta - beta`` wrapped to
(-180, 180]: 0 tailwind, +-180 headwind, +-90 crosswind. A series is piecewise constant: row
``i`` holds from its time until the next row's; a flight leg uses the wind at its departure.
"""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass


def toward_rad(from_deg: float) -> float:
    """Direction the air moves toward, in the heading frame [rad]."""
    return math.radians((270.0 - from_deg) % 360.0)


def velocity(speed_mps: float, from_deg: float) -> tuple[float, float]:
    """Wind velocity (east, north) [m/s]."""
    theta = toward_rad(from_deg)
    return speed_mps * math.cos(theta), speed_mps * math.sin(theta)


def wrap_deg(angle_deg: float) -> float:
    """An angle wrapped to (-180, 180] [deg]."""
    a = math.fmod(angle_deg, 360.0)
    if a > 180.0:
        a -= 360.0
    elif a <= -180.0:
        a += 360.0
    return a


def relative_deg(from_deg: float, heading_rad: float) -> float:
    """Relative wind ``alpha = theta - beta`` on a heading, wrapped to (-180, 180] [deg]."""
    return wrap_deg((270.0 - from_deg) - math.degrees(heading_rad))


@dataclass(frozen=True)
class Wind:
    """Piecewise-constant wind: ``rows`` of ``(start_s, speed_mps, from_deg)``, by time.

    A constant wind is one row starting at ``-inf``. Before the first row the wind is
    unknown (docs/model.md "Bounds": a series must start at or before the release).
    """

    rows: tuple[tuple[float, float, float], ...]

    @classmethod
    def constant(cls, speed_mps: float, from_deg: float) -> Wind:
        """The same wind at all times."""
        return cls(((-math.inf, float(speed_mps), float(from_deg)),))

    @classmethod
    def series(cls, times_s: list[float], speeds_mps: list[float],
               from_degs: list[float]) -> Wind:
        """Rows from parallel lists (times strictly increasing)."""
        rows = tuple((float(t), float(s), float(d))
                     for t, s, d in zip(times_s, speeds_mps, from_degs, strict=True))
        assert all(a[0] < b[0] for a, b in itertools.pairwise(rows)), rows
        return cls(rows)

    def at(self, t_s: float) -> tuple[float, float]:
        """``(speed_mps, from_deg)`` in force at ``t_s``."""
        i = bisect.bisect_right([r[0] for r in self.rows], t_s) - 1
        if i < 0:
            raise ValueError(f"wind unknown at t = {t_s} s, before the first row "
                             f"at {self.rows[0][0]} s")
        return self.rows[i][1], self.rows[i][2]

    def states(self) -> list[tuple[float, float]]:
        """Every ``(speed_mps, from_deg)`` the wind takes."""
        return [(s, d) for _, s, d in self.rows]
