"""Heading sectors and their flight levels: the settings and the sector of a track.

The sector of a compass track (degrees clockwise from north) among ``count`` sectors is
``floor(heading / (360 / count))``, sectors half-open; level ``k`` is at ``base + k * spacing``
(:mod:`skyroute.model.levels` applies them to a network; docs/model.md, "Flight levels").
This module knows nothing of networks, so :class:`~skyroute.model.network.Network` can hold a
:class:`LevelAssignment`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from skyroute.errors import ValidationError

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]

DEFAULT_LEVEL_SPACING_M = 30.0
"""Vertical distance between two adjacent levels [m]: twice the 15 m vertical separation
minimum of the BlueSky cross-check (docs/bluesky.md), so that a drone holding its level within
+-7.5 m never comes within 15 m of one on the next level."""

MAX_LEVELS = 36
"""Most levels: sectors of 10 degrees; 36 levels at the default spacing span 1050 m."""

MAX_LEVEL_SPACING_M = 1000.0
"""Largest level spacing accepted [m]."""

BOUNDARY_TOLERANCE_DEG = 1e-9
"""A track this close to a sector boundary is on the boundary [deg]."""


@dataclass(frozen=True, slots=True)
class FlightLevels:
    """How many heading sectors, and how far apart their levels are.

    Attributes
    ----------
    count
        Number of sectors (and levels), 1 to :data:`MAX_LEVELS`; 1 is one level for every
        track.
    spacing_m
        Vertical distance between adjacent levels [m], in (0, :data:`MAX_LEVEL_SPACING_M`].

    Raises
    ------
    ValidationError
        For a count that is not a whole number in range (0, -1, 1.5, 10**9, True) or a
        spacing that is not a finite number in range.
    """

    count: int
    spacing_m: float = DEFAULT_LEVEL_SPACING_M

    def __post_init__(self) -> None:
        check_level_count(self.count)
        s = self.spacing_m
        if (
            isinstance(s, bool)
            or not isinstance(s, int | float)
            or not math.isfinite(s)
            or not 0.0 < s <= MAX_LEVEL_SPACING_M
        ):
            raise ValidationError(
                f"level_spacing_m: got {s!r}, expected a number > 0 and at most "
                f"{MAX_LEVEL_SPACING_M:g} [m]"
            )

    @property
    def sector_deg(self) -> float:
        """Width of one heading sector [deg]."""
        return 360.0 / self.count

    def as_dict(self) -> dict[str, float | int]:
        """``{"count": ..., "spacing_m": ...}`` (for plan files and reports)."""
        return {"count": int(self.count), "spacing_m": float(self.spacing_m)}


def check_level_count(count: object, field: str = "levels") -> int:
    """``count`` as an int if it is a whole number from 1 to :data:`MAX_LEVELS`.

    Raises
    ------
    ValidationError
        Naming ``field``, the value and the expected range.
    """
    if (
        isinstance(count, int | np.integer)
        and not isinstance(count, bool)
        and 1 <= int(count) <= MAX_LEVELS
    ):
        return int(count)
    raise ValidationError(
        f"{field}: got {count!r}, expected a whole number of heading sectors from 1 to {MAX_LEVELS}"
    )


@dataclass(frozen=True, eq=False)
class LevelAssignment:
    """The levels of one network's directed segments (``Network.levels``).

    Attributes
    ----------
    levels
        The sectors and spacing.
    base_m
        Altitude of level 0 [m above ground].
    segment_level
        Level of every directed segment of the levelled network.
    """

    levels: FlightLevels
    base_m: float
    segment_level: IntArray

    def altitude_m(self, level: int) -> float:
        """Altitude of ``level`` [m above ground]."""
        return self.base_m + int(level) * self.levels.spacing_m

    @property
    def segment_altitude_m(self) -> FloatArray:
        """Cruise altitude of every directed segment [m above ground]."""
        spacing = self.levels.spacing_m
        return np.asarray(self.base_m + self.segment_level * spacing, dtype=np.float64)

    @property
    def directed_corridors(self) -> bool:
        """True when a segment's two directions are on different levels (``count >= 2``)."""
        return self.levels.count >= 2


def compass_heading_deg(heading_rad: FloatArray) -> FloatArray:
    """Compass track, degrees clockwise from north in [0, 360), of ``beta = atan2(dy, dx)``."""
    deg = np.mod(90.0 - np.degrees(np.asarray(heading_rad, dtype=np.float64)), 360.0)
    return np.where(deg >= 360.0, 0.0, deg)


def sector_of(heading_deg: FloatArray | float, count: int) -> IntArray:
    """Sector (level) of compass tracks ``heading_deg`` [deg] among ``count`` sectors.

    Sector ``k`` holds the tracks in ``[k * 360 / count, (k + 1) * 360 / count)``; a track
    within :data:`BOUNDARY_TOLERANCE_DEG` of a boundary is on it (so it starts the next
    sector).
    """
    n = check_level_count(count)
    width = 360.0 / n
    h = np.mod(np.asarray(heading_deg, dtype=np.float64), 360.0)
    x = h / width
    nearest = np.round(x)
    x = np.where(np.abs(x - nearest) * width <= BOUNDARY_TOLERANCE_DEG, nearest, x)
    return (np.floor(x).astype(np.int64) % n).astype(np.int64)
