"""Vertical limits of no-fly zones and the altitude bands that segments occupy.

A zone closes the airspace between a lower and an upper limit, each given above ground level
(AGL) or above mean sea level (AMSL), as UAS geographical zones are published (EUROCAE
ED-269). Station altitudes in a network are heights above the ground [m]; an AMSL limit is
turned into one by subtracting the network's ``ground_elevation_m`` (the ground's height
above mean sea level, taken as flat over the network).

A segment u->v occupies the band from ``min(alt_u, alt_v, cruise)`` to
``max(alt_u, alt_v, cruise)`` (``cruise`` left out when the network has no cruise altitude:
the drone flies the straight line between the rooftops). A zone blocks a segment only if the
segment's band meets the zone's band (closed intervals); the horizontal test (the segment's
line against the zone grown by the clearance) is unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from skyroute.errors import ValidationError

REFERENCES = ("AGL", "AMSL")
"""Vertical references a limit may use."""


@dataclass(frozen=True, slots=True)
class VerticalLimits:
    """The altitude band a no-fly zone closes.

    Attributes
    ----------
    lower_m
        Lower limit [m], or None for the surface.
    lower_reference
        ``"AGL"`` or ``"AMSL"``.
    upper_m
        Upper limit [m], or None for no upper limit.
    upper_reference
        ``"AGL"`` or ``"AMSL"``.
    """

    lower_m: float | None = None
    lower_reference: str = "AGL"
    upper_m: float | None = None
    upper_reference: str = "AGL"

    def __post_init__(self) -> None:
        for label, value in (("lower", self.lower_m), ("upper", self.upper_m)):
            if value is not None and (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
            ):
                raise ValidationError(f"{label} limit: got {value!r}, expected a finite number [m]")
        for label, ref in (("lower", self.lower_reference), ("upper", self.upper_reference)):
            if ref not in REFERENCES:
                raise ValidationError(
                    f"{label} limit reference: got {ref!r}, expected one of {', '.join(REFERENCES)}"
                )
        if (
            self.lower_m is not None
            and self.upper_m is not None
            and self.lower_reference == self.upper_reference
            and self.lower_m > self.upper_m
        ):
            raise ValidationError(
                f"vertical limits: lower {self.lower_m} m is above upper {self.upper_m} m "
                f"({self.lower_reference})"
            )

    @property
    def unlimited(self) -> bool:
        """True when the zone closes everything from the surface up."""
        return self.lower_m is None and self.upper_m is None

    @property
    def uses_amsl(self) -> bool:
        """True when a limit is given above mean sea level."""
        return (self.lower_m is not None and self.lower_reference == "AMSL") or (
            self.upper_m is not None and self.upper_reference == "AMSL"
        )

    def band_m(self, ground_elevation_m: float | None) -> tuple[float, float]:
        """``(lower, upper)`` above the ground [m]; ``-inf``/``inf`` for open ends.

        Raises
        ------
        ValidationError
            If a limit is AMSL and ``ground_elevation_m`` is None.
        """
        if self.uses_amsl and ground_elevation_m is None:
            raise ValidationError(
                "ground_elevation_m: a zone limit is given AMSL, so the ground's height above "
                "mean sea level is needed to compare it with rooftop heights"
            )
        ground = ground_elevation_m or 0.0

        def conv(value: float | None, ref: str, open_end: float) -> float:
            if value is None:
                return open_end
            return float(value) - ground if ref == "AMSL" else float(value)

        return (
            conv(self.lower_m, self.lower_reference, -math.inf),
            conv(self.upper_m, self.upper_reference, math.inf),
        )

    def describe(self) -> str:
        """Short text such as ``"60 m AGL - 120 m AGL"`` or ``"SFC - UNL"`` (SFC: surface)."""
        if self.lower_m is None or (self.lower_m == 0 and self.lower_reference == "AGL"):
            lo = "SFC"
        else:
            lo = f"{round(self.lower_m, 1):g} m {self.lower_reference}"
        hi = (
            "UNL"
            if self.upper_m is None
            else f"{round(self.upper_m, 1):g} m {self.upper_reference}"
        )
        return f"{lo} - {hi}"


UNLIMITED = VerticalLimits()
"""The band of a zone closed from the surface up, without limit."""


def segment_bands(
    alt_u: NDArray[np.float64], alt_v: NDArray[np.float64], cruise_altitude_m: float | None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lowest and highest altitude of each segment's flight [m above ground]."""
    lo = np.minimum(alt_u, alt_v)
    hi = np.maximum(alt_u, alt_v)
    if cruise_altitude_m is not None:
        lo = np.minimum(lo, cruise_altitude_m)
        hi = np.maximum(hi, cruise_altitude_m)
    return lo, hi


def bands_meet(
    seg_lo: NDArray[np.float64],
    seg_hi: NDArray[np.float64],
    zone_lo: NDArray[np.float64],
    zone_hi: NDArray[np.float64],
) -> NDArray[np.bool_]:
    """Element-wise: does ``[seg_lo, seg_hi]`` meet ``[zone_lo, zone_hi]`` (closed)?"""
    return (seg_lo <= zone_hi) & (seg_hi >= zone_lo)


def points_in_zones(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    altitude_m: NDArray[np.float64],
    zones_m: Sequence[shapely.Polygon],
    zone_lo: NDArray[np.float64],
    zone_hi: NDArray[np.float64],
    clearance_m: float,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """``(point, zone)`` index pairs: points within ``clearance_m`` of a zone, in its band.

    Positions are in the local projection [m], altitudes above the ground [m]. Pairs are
    sorted by point, then zone.
    """
    if not len(zones_m) or not x.shape[0]:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    tree = shapely.STRtree(list(zones_m))
    points = shapely.points(np.column_stack([x, y]))
    hit = tree.query(points, predicate="dwithin", distance=clearance_m)
    pi, zi = hit[0].astype(np.int64), hit[1].astype(np.int64)
    keep = bands_meet(altitude_m[pi], altitude_m[pi], zone_lo[zi], zone_hi[zi])
    pi, zi = pi[keep], zi[keep]
    order = np.lexsort((zi, pi))
    return pi[order], zi[order]
