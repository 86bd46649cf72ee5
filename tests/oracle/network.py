"""The oracle's own network geometry, read from the network GeoJSON (SPEC sections 1-2).

The file is read with :mod:`json`; stations are projected with pyproj into an azimuthal
equidistant projection centred on the mean station position (docs/model.md "Units and
frames"), or on a centre the caller names. A directed segment u -> v exists iff the file
lists the pair (LineString features with ``from``/``to``), or, when it lists none, iff the
stations are at most ``los_range_m`` apart (unscaled); in both cases the straight line must
miss every no-fly zone grown by ``clearance_m`` (shapely). Length ``hypot(dx, dy)``, heading
``beta = atan2(dy, dx)`` (east 0, north +90 deg), climb = altitude(v) - altitude(u); the
flown length is the geometric one times ``distance_scale``.

Vertical zone limits and cruise altitudes (docs/model.md "Network") are not modelled here:
a file that uses them is refused.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from pyproj import Transformer
from shapely.geometry import shape

DEFAULT_LOS_RANGE_M = 1000.0
"""docs/model.md "Network": line-of-sight range when the file sets none [m]."""
DEFAULT_CLEARANCE_M = 20.0
"""docs/model.md "Network": no-fly clearance when the file sets none [m]."""
_UNMODELLED = ("cruise_altitude_m", "lower_limit_m", "upper_limit_m")


@dataclass(frozen=True)
class Link:
    """One directed segment: stations, geometric length [m], heading [rad], climb [m]."""

    u: int
    v: int
    length_m: float
    heading_rad: float
    climb_m: float


@dataclass(frozen=True)
class Network:
    """Stations and segments of one network file (see the module docstring)."""

    ids: tuple[str, ...]
    altitude_m: tuple[float, ...]
    pads: tuple[int, ...]
    x: tuple[float, ...]
    y: tuple[float, ...]
    los_range_m: float
    explicit: frozenset[tuple[int, int]] | None
    grown_zones: Any
    distance_scale: float = 1.0
    _cache: dict[tuple[int, int], Link | None] = field(default_factory=dict, compare=False,
                                                      repr=False)

    @classmethod
    def from_geojson(cls, source: str | Path | dict[str, Any], *, distance_scale: float = 1.0,
                     centre: tuple[float, float] | None = None) -> Network:
        """Read a network file (a path, or the file's parsed JSON)."""
        data = source if isinstance(source, dict) else json.loads(Path(source).read_text())
        props = data.get("properties") or {}
        stations, zones, pairs = [], [], []
        for feat in data["features"]:
            geom, fp = feat["geometry"], feat.get("properties") or {}
            if any(k in fp for k in _UNMODELLED):
                raise NotImplementedError(f"the oracle does not model {sorted(fp)}")
            if geom["type"] == "Point":
                lon, lat = geom["coordinates"][:2]
                stations.append((str(fp["id"]), float(lon), float(lat),
                                 float(fp.get("altitude_m", 0.0)), int(fp.get("pads", 0))))
            elif geom["type"] in ("Polygon", "MultiPolygon"):
                zones.append(shape(geom))
            elif geom["type"] == "LineString":
                pairs.append((str(fp["from"]), str(fp["to"])))
        if "cruise_altitude_m" in props:
            raise NotImplementedError("the oracle does not model cruise altitudes")
        ids = tuple(s[0] for s in stations)
        lons = [s[1] for s in stations]
        lats = [s[2] for s in stations]
        lon0, lat0 = centre or (sum(lons) / len(lons), sum(lats) / len(lats))
        fwd = Transformer.from_crs(
            "EPSG:4326", f"+proj=aeqd +lat_0={lat0!r} +lon_0={lon0!r} +datum=WGS84 +units=m",
            always_xy=True)
        xs, ys = fwd.transform(lons, lats)
        clearance = float(props.get("clearance_m", DEFAULT_CLEARANCE_M))
        def project(coords: np.ndarray) -> np.ndarray:
            return np.column_stack(fwd.transform(coords[:, 0], coords[:, 1]))

        grown = [shapely.transform(z, project).buffer(clearance) for z in zones]
        union = shapely.union_all(grown) if grown else None
        if union is not None:
            shapely.prepare(union)
        index = {sid: i for i, sid in enumerate(ids)}
        explicit = None
        if pairs:
            explicit = frozenset(p for a, b in pairs
                                 for p in ((index[a], index[b]), (index[b], index[a])))
        return cls(ids, tuple(s[3] for s in stations), tuple(s[4] for s in stations),
                   tuple(float(v) for v in xs), tuple(float(v) for v in ys),
                   float(props.get("los_range_m", DEFAULT_LOS_RANGE_M)), explicit, union,
                   float(distance_scale))

    def scaled(self, distance_scale: float) -> Network:
        """The same network flown at another distance scale."""
        return dataclasses.replace(self, distance_scale=float(distance_scale), _cache={})

    @property
    def n(self) -> int:
        """Number of stations."""
        return len(self.ids)

    def index(self, station_id: str) -> int:
        """Index of a station id."""
        return self.ids.index(station_id)

    def link(self, u: int, v: int) -> Link | None:
        """The segment u -> v, or None if there is none."""
        key = (u, v)
        if key not in self._cache:
            self._cache[key] = self._derive(u, v)
        return self._cache[key]

    def _derive(self, u: int, v: int) -> Link | None:
        if u == v:
            return None
        dx, dy = self.x[v] - self.x[u], self.y[v] - self.y[u]
        length = math.hypot(dx, dy)
        if self.explicit is not None:
            if (u, v) not in self.explicit:
                return None
        elif length > self.los_range_m:
            return None
        if self.grown_zones is not None:
            line = shapely.LineString([(self.x[u], self.y[u]), (self.x[v], self.y[v])])
            if self.grown_zones.intersects(line):
                if self.explicit is not None:
                    raise ValueError(f"listed segment {self.ids[u]}-{self.ids[v]} crosses a "
                                     "grown no-fly zone")
                return None
        return Link(u, v, length, math.atan2(dy, dx), self.altitude_m[v] - self.altitude_m[u])

    def links(self) -> list[Link]:
        """Every segment, by origin then target index."""
        return [lk for u in range(self.n) for v in range(self.n)
                if (lk := self.link(u, v)) is not None]

    def flown_m(self, link: Link) -> float:
        """Flown length of a segment: geometric length times the distance scale [m]."""
        return link.length_m * self.distance_scale
