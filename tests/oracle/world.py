"""Everything the oracle needs besides the request: network, drone, wind, pad reservations.

:func:`world_from_context` turns a skyroute planning context into the oracle's world by
reading only plain input data off it, the values a user would put in files or options:

* the network's stations (ids, lon/lat, altitudes, pads), its no-fly zones as lon/lat
  outlines, its line-of-sight range, clearance, distance scale, the centre of its local
  projection and, for networks with listed segments, the listed pairs. Everything derived
  from them (projection, lengths, headings, climbs, which segments exist) is the oracle's;
* the drone's catalogue name and the settings a user may change on it (battery size,
  reserve, speed policy and speed, airspeed limit, the charging curve's parameters from its
  ``to_dict()``); masses, Liu coefficients, climb efficiency and stop costs come from
  ``drones.toml``. A drone with another energy model is refused;
* the wind's rows (speed, from-direction, start times);
* the committed pad reservations, pad by pad (``calendar.busy``).

It imports nothing from skyroute (the objects are read by attribute).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from oracle.charging import Charging
from oracle.drones import Drone, load_drone
from oracle.network import Network
from oracle.pads import Pads
from oracle.wind import Wind


@dataclass
class World:
    """The oracle's network state: network, drone, wind and pad calendar."""

    network: Network
    drone: Drone
    wind: Wind
    pads: Pads


def network_geojson(net: Any) -> dict[str, Any]:
    """A network file (as parsed JSON) holding a skyroute network's plain input data."""
    feats: list[dict[str, Any]] = []
    for i, sid in enumerate(net.ids):
        feats.append({"type": "Feature",
                      "geometry": {"type": "Point",
                                   "coordinates": [float(net.lon[i]), float(net.lat[i])]},
                      "properties": {"kind": "station", "id": sid,
                                     "altitude_m": float(net.altitude_m[i]),
                                     "pads": int(net.pads[i])}})
    for zone in net.zones:
        if zone.limits.lower_m is not None or zone.limits.upper_m is not None:
            raise NotImplementedError("the oracle does not model vertical zone limits")
        feats.append({"type": "Feature", "geometry": zone.polygon_lonlat.__geo_interface__,
                      "properties": {"kind": "no_fly_zone", "name": zone.name}})
    if net.explicit_segments:
        seen = set()
        for u, v in zip(net.segments.src.tolist(), net.segments.dst.tolist(), strict=True):
            if (v, u) not in seen:
                seen.add((u, v))
                feats.append({"type": "Feature",
                              "geometry": {"type": "LineString", "coordinates": [
                                  [float(net.lon[u]), float(net.lat[u])],
                                  [float(net.lon[v]), float(net.lat[v])]]},
                              "properties": {"from": net.ids[u], "to": net.ids[v]}})
    if net.cruise_altitude_m is not None:
        raise NotImplementedError("the oracle does not model cruise altitudes")
    return {"type": "FeatureCollection", "features": feats,
            "properties": {"los_range_m": float(net.los_range_m),
                           "clearance_m": float(net.clearance_m)}}


def charging_from(description: dict[str, Any]) -> Charging:
    """A charging curve from its plain description (``{"model": "linear", ...}``)."""
    kind = description.get("model")
    if kind == "linear":
        return Charging.linear(float(description["full_charge_s"]))
    if kind == "exponential":
        return Charging.exponential(float(description["tau_s"]),
                                    float(description["full_soc"]))
    raise NotImplementedError(f"the oracle knows linear and exponential charging, not {kind!r}")


def drone_from(spec: Any) -> Drone:
    """The oracle's drone of a skyroute drone's catalogue name, with the user's settings."""
    model = spec.energy_model.to_dict()
    if model.get("model") != "liu":
        raise NotImplementedError(f"the oracle prices the Liu model only, not {model!r}")
    return load_drone(spec.name).but(
        battery_wh=float(spec.battery_wh), reserve_fraction=float(spec.reserve_fraction),
        speed_policy=str(spec.speed_policy), cruise_speed_mps=float(spec.cruise_speed_mps),
        max_airspeed_mps=None if spec.max_airspeed_mps is None else float(spec.max_airspeed_mps),
        charging=charging_from(spec.charging.to_dict()))


def wind_from(wind: Any) -> Wind:
    """The oracle's wind from a skyroute wind's rows (constant, or a series)."""
    if hasattr(wind, "times_s"):
        return Wind.series(list(wind.times_s), list(wind.speeds_mps), list(wind.from_degs))
    return Wind.constant(float(wind.speed_mps), float(wind.from_deg))


def network_from(net: Any) -> Network:
    """The oracle's network read from a skyroute network's plain input data."""
    proj = net.projection
    return Network.from_geojson(network_geojson(net), distance_scale=net.distance_scale,
                                centre=(float(proj.lon0), float(proj.lat0)))


def world_from_context(ctx: Any, network: Network | None = None) -> World:
    """The oracle's world holding a skyroute context's plain input data (module docstring).

    ``network``: the oracle's reading of ``ctx.network`` if the caller already has it.
    """
    if ctx.hover_while_waiting:
        raise NotImplementedError("the oracle models waiting landed only")
    return world_from_parts(ctx.network, ctx.drone, ctx.wind, ctx.calendar, network)


def world_from_parts(net: Any, drone: Any, wind: Any, calendar: Any,
                     network: Network | None = None) -> World:
    """The oracle's world of a skyroute network, drone, wind and pad calendar (the plain
    input data listed in the module docstring). Pad reservations are read pad by pad when
    first needed (``calendar.busy``); no calendar means no reservations."""
    network = network or network_from(net)

    def busy(station: int, pad: int) -> list[tuple[float, float]]:
        if calendar is None:
            return []
        starts, ends = calendar.busy(station, pad)
        return list(zip(starts, ends, strict=True))

    return World(network, drone_from(drone), wind_from(wind), Pads(network.pads, busy))
