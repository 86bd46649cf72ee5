"""Wind: conventions, constant wind and piecewise-constant wind series.

Conventions (SPEC section 1)
----------------------------
Users give wind as a speed [m/s] and the direction it blows FROM, in degrees clockwise from
north, as weather stations report it. Internally the direction the air moves TOWARD is used,
as a mathematical angle in the local east/north frame::

    theta = 270 deg - from_deg   (mod 360)

so that a wind *from* 270 deg (a westerly) moves the air *toward* the east (theta = 0). The
relative wind on a segment of heading ``beta`` is ``alpha = theta - beta`` wrapped to
(-180, 180] degrees: 0 is a pure tailwind, +-180 a pure headwind and +-90 a crosswind
(Shahzaad et al., equation 1).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from skyroute.errors import ValidationError, show
from skyroute.model._files import read_csv_rows
from skyroute.model.bounds import MAX_TIME_S

MAX_WIND_FILE_BYTES = 64 * 1024 * 1024
"""Largest wind file read [bytes]."""
MAX_WIND_ROWS = 1_000_000
"""Most rows of a wind series file."""

FloatArray = NDArray[np.float64]


def toward_angle_rad(from_deg: ArrayLike) -> FloatArray:
    """Direction the air moves toward, as an angle in the east/north frame.

    Parameters
    ----------
    from_deg
        Meteorological wind direction: where the wind blows FROM, clockwise from north [deg].

    Returns
    -------
    numpy.ndarray
        ``theta = 270 deg - from_deg`` [rad], in [0, 2 pi).
    """
    deg = np.mod(270.0 - np.asarray(from_deg, dtype=np.float64), 360.0)
    return np.asarray(np.radians(deg), dtype=np.float64)


def wind_vector(speed_mps: ArrayLike, from_deg: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """East and north components of the air's velocity [m/s].

    Parameters
    ----------
    speed_mps
        Wind speed [m/s].
    from_deg
        Direction the wind blows from, clockwise from north [deg].
    """
    theta = toward_angle_rad(from_deg)
    speed = np.asarray(speed_mps, dtype=np.float64)
    return speed * np.cos(theta), speed * np.sin(theta)


def wrap_deg(angle_deg: ArrayLike) -> FloatArray:
    """Wrap angles to the half-open interval (-180, 180] degrees."""
    a = np.mod(np.asarray(angle_deg, dtype=np.float64), 360.0)
    return np.where(a > 180.0, a - 360.0, a)


def relative_wind_deg(from_deg: ArrayLike, heading_rad: ArrayLike) -> FloatArray:
    """Relative wind angle alpha = theta - beta, wrapped to (-180, 180] [deg].

    Parameters
    ----------
    from_deg
        Direction the wind blows from, clockwise from north [deg].
    heading_rad
        Segment heading beta = atan2(dy, dx) in the east/north frame [rad].

    Returns
    -------
    numpy.ndarray
        0 for a tailwind, +-180 for a headwind, +-90 for a crosswind [deg].
    """
    theta = np.degrees(toward_angle_rad(from_deg))
    return wrap_deg(theta - np.degrees(np.asarray(heading_rad, dtype=np.float64)))


def _check_wind(speed_mps: float, from_deg: float, where: str) -> None:
    if not math.isfinite(speed_mps) or speed_mps < 0:
        raise ValidationError(
            f"{where}wind speed_mps: got {speed_mps!r}, expected a finite number >= 0"
        )
    if not math.isfinite(from_deg):
        raise ValidationError(
            f"{where}wind from_deg: got {from_deg!r}, expected a finite angle in degrees"
        )


@runtime_checkable
class Wind(Protocol):
    """Wind field over time (uniform in space).

    ``state_at`` returns an integer that changes exactly when the wind changes, so callers can
    cache per-state quantities (for example the priced segments of a network).
    """

    def at(self, t_s: float) -> tuple[float, float]:
        """Wind ``(speed_mps, from_deg)`` in force at time ``t_s`` [s]."""
        ...

    def state_at(self, t_s: float) -> int:
        """Index of the piecewise-constant wind state in force at ``t_s``."""
        ...


@dataclass(frozen=True, slots=True)
class ConstantWind:
    """Wind of constant speed and direction.

    Parameters
    ----------
    speed_mps
        Wind speed [m/s], >= 0.
    from_deg
        Direction it blows FROM, clockwise from north [deg].
    """

    speed_mps: float = 0.0
    from_deg: float = 0.0

    def __post_init__(self) -> None:
        _check_wind(self.speed_mps, self.from_deg, "")

    def at(self, t_s: float) -> tuple[float, float]:
        """Wind ``(speed_mps, from_deg)``; the same at every time."""
        return self.speed_mps, self.from_deg

    def state_at(self, t_s: float) -> int:
        """Always state 0."""
        return 0


@dataclass(frozen=True, slots=True)
class WindSeries:
    """Piecewise-constant wind: row ``i`` holds from ``times_s[i]`` until ``times_s[i+1]``.

    Before the first time the first row holds; after the last, the last row.

    Parameters
    ----------
    times_s
        Strictly increasing start times of each wind state [s].
    speeds_mps
        Wind speeds [m/s].
    from_degs
        Directions the wind blows from [deg clockwise from north].
    """

    times_s: tuple[float, ...]
    speeds_mps: tuple[float, ...]
    from_degs: tuple[float, ...]

    def __post_init__(self) -> None:
        n = len(self.times_s)
        if n == 0:
            raise ValidationError("wind series: got 0 rows, expected at least one")
        if len(self.speeds_mps) != n or len(self.from_degs) != n:
            raise ValidationError("wind series: times, speeds and directions differ in length")
        for i in range(n):
            t = self.times_s[i]
            if not math.isfinite(t) or abs(t) > MAX_TIME_S:
                raise ValidationError(
                    f"wind series row {i + 1} time_s: got {t!r}, expected a time in "
                    f"[-{MAX_TIME_S:g}, {MAX_TIME_S:g}] s"
                )
            if i and self.times_s[i] <= self.times_s[i - 1]:
                raise ValidationError(
                    f"wind series row {i + 1} time_s: got {self.times_s[i]!r}, expected a time "
                    f"after the previous row's {self.times_s[i - 1]!r}"
                )
            _check_wind(self.speeds_mps[i], self.from_degs[i], f"wind series row {i + 1} ")

    def state_at(self, t_s: float) -> int:
        """Index of the row in force at ``t_s``."""
        return max(bisect_right(self.times_s, t_s) - 1, 0)

    def check_covers(self, t_s: float, field: str = "release_s") -> None:
        """Refuse a time before the series' first row (its wind there is unknown).

        Raises
        ------
        ValidationError
            When ``t_s`` is before ``times_s[0]``; names ``field`` and both times.
        """
        if t_s < self.times_s[0]:
            raise ValidationError(
                f"{field}: got {t_s:g} s, before the wind series' first row at "
                f"{self.times_s[0]:g} s; the series must start at or before the release "
                "(add a row for that time)"
            )

    def at(self, t_s: float) -> tuple[float, float]:
        """Wind ``(speed_mps, from_deg)`` in force at ``t_s`` [s]."""
        i = self.state_at(t_s)
        return self.speeds_mps[i], self.from_degs[i]

    @classmethod
    def from_csv(cls, path: str | Path) -> WindSeries:
        """Read a wind series from CSV.

        Columns: ``time_s`` (seconds) or ``time`` (ISO 8601), ``speed_mps``, ``from_deg``.
        ISO times are converted to seconds since midnight of the first row's date (in the
        timestamps' own offset), which is the origin of simulation time.
        """
        path = Path(path)
        what = f"wind file {path}"
        fields, rows = read_csv_rows(path, what, MAX_WIND_FILE_BYTES)
        if len(rows) > MAX_WIND_ROWS:
            raise ValidationError(f"{what}: {len(rows)} rows, expected at most {MAX_WIND_ROWS}")
        for col in ("speed_mps", "from_deg"):
            if col not in fields:
                raise ValidationError(
                    f"wind file {path}: missing column {col!r}; found {show(fields)}"
                )
        if "time_s" not in fields and "time" not in fields:
            raise ValidationError(
                f"wind file {path}: missing column 'time_s' or 'time'; found {show(fields)}"
            )
        times: list[float] = []
        speeds: list[float] = []
        dirs: list[float] = []
        origin: datetime | None = None
        for i, row in enumerate(rows, start=2):
            try:
                if "time_s" in fields:
                    col = "time_s"
                    t = float(row["time_s"])
                else:
                    col = "time"
                    stamp = datetime.fromisoformat(row["time"])
                    if origin is None:
                        origin = stamp.replace(hour=0, minute=0, second=0, microsecond=0)
                    t = (stamp - origin).total_seconds()
                col = "speed_mps"
                s = float(row["speed_mps"])
                col = "from_deg"
                d = float(row["from_deg"])
            except (TypeError, ValueError) as exc:
                raise ValidationError(
                    f"wind file {path} line {i} column {col}: got {show(row.get(col))}, "
                    "expected a number" + (" or ISO 8601 time" if col == "time" else "")
                ) from exc
            times.append(t)
            speeds.append(s)
            dirs.append(d)
        try:
            return cls(tuple(times), tuple(speeds), tuple(dirs))
        except ValidationError as exc:
            raise ValidationError(f"wind file {path}: {exc}") from exc
