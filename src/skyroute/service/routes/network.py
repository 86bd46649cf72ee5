"""``GET /v1/network``: stations, no-fly zones, segments and the drone, for clients and maps."""

from __future__ import annotations

import shapely
from fastapi import APIRouter

from skyroute.planners import planner_names
from skyroute.service.deps import PrincipalDep, StateDep
from skyroute.service.routes import answers
from skyroute.service.schemas import DroneOut, NetworkOut, StationOut

router = APIRouter(tags=["network"])


@router.get("/network", response_model=NetworkOut, responses=answers())
def network(state: StateDep, _principal: PrincipalDep) -> NetworkOut:
    """The network the service plans on (lengths already scaled by ``distance_scale``)."""
    net = state.planning.network
    drone = state.planning.drone
    zones = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "geometry": shapely.geometry.mapping(zone.polygon_lonlat),
                "properties": {"name": zone.name, "reason": zone.reason},
            }
            for zone in net.zones
        ],
    }
    src, dst = net.segments.src, net.segments.dst
    return NetworkOut(
        name=net.name,
        stations=[
            StationOut(
                id=net.ids[i],
                name=net.names[i],
                lon=float(net.lon[i]),
                lat=float(net.lat[i]),
                altitude_m=float(net.altitude_m[i]),
                pads=int(net.pads[i]),
            )
            for i in range(net.n_stations)
        ],
        no_fly_zones=zones,
        segment_count=net.n_segments,
        segments=[(net.ids[int(u)], net.ids[int(v)]) for u, v in zip(src, dst, strict=True)],
        drone=DroneOut(
            name=drone.name, max_payload_kg=drone.max_payload_kg, capacity_j=drone.capacity_j
        ),
        distance_scale=net.distance_scale,
        planners=planner_names(),
    )
