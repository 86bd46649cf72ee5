"""The dispatcher's map page: one HTML page for the planning service and for static reports.

:func:`map_data` gathers what the page draws (stations, no-fly zones with their vertical
limits, segments, the drone, the wind, the planners); :func:`render_page` fills the page
template with it. Served by ``skyroute serve`` at ``/`` (the page loads its script, styles
and the vendored Leaflet from ``/static``), or written whole by ``skyroute plan --html``:
then scripts, styles and plans are inlined, so the file opens from disk with no server and
no network. The map has no tile layer: the background is the network's own data, plus an
optional GeoJSON of outlines (buildings, coastline) the user passes.
"""

from __future__ import annotations

import json
import math
from importlib import resources
from typing import Any, Literal

from skyroute.model.network import Network

Mode = Literal["service", "standalone"]

STATIC_FILES = (
    "app.js",
    "airspace.js",
    "style.css",
    "vendor/leaflet/leaflet.js",
    "vendor/leaflet/leaflet.css",
)
"""Files of the package's ``web/static`` folder the page uses (``airspace.js``, the booked
flights' timeline, in service mode only: a standalone page has no booked flights)."""


def static_text(name: str) -> str:
    """A file of the page's static folder, as text."""
    return resources.files("skyroute.web").joinpath("static", name).read_text(encoding="utf-8")


def map_data(
    network: Network,
    *,
    planners: list[str],
    wind: tuple[float, float] | None = None,
    drone_name: str = "",
    capacity_j: float = 0.0,
    max_payload_kg: float = 0.0,
    outlines: dict[str, Any] | None = None,
    lead_time_s: float = 0.0,
) -> dict[str, Any]:
    """Everything the page draws, as JSON-ready values.

    Parameters
    ----------
    network
        The network (its stations, no-fly zones and segments).
    planners
        Planner names offered in the page ("all" compares them).
    wind
        ``(speed [m/s], direction it blows from [deg clockwise from north])`` for the arrow.
    drone_name, capacity_j, max_payload_kg
        The drone flown: name, battery capacity [J] (energy is shown as % of it) and
        largest payload [kg].
    outlines
        Optional GeoJSON FeatureCollection drawn under everything (buildings, coastline).
    lead_time_s
        The release the form starts with: this long after the page opens [s] (a booking
        released now would have started by the time it is made, and could not be cancelled).
    """
    zones = []
    for zone in network.zones:
        lim = zone.limits
        zones.append(
            {
                "type": "Feature",
                "geometry": _mapping(zone.polygon_lonlat),
                "properties": {
                    "name": zone.name,
                    "reason": zone.reason,
                    "lower_m": lim.lower_m,
                    "lower_reference": lim.lower_reference,
                    "upper_m": lim.upper_m,
                    "upper_reference": lim.upper_reference,
                },
            }
        )
    seg = network.segments
    return {
        "network": {
            "name": network.name,
            "distance_scale": network.distance_scale,
            "stations": [
                {
                    "id": network.ids[i],
                    "name": network.names[i],
                    "lon": float(network.lon[i]),
                    "lat": float(network.lat[i]),
                    "altitude_m": float(network.altitude_m[i]),
                    "pads": int(network.pads[i]),
                }
                for i in range(network.n_stations)
            ],
            "no_fly_zones": {"type": "FeatureCollection", "features": zones},
            "segments": [
                [network.ids[int(u)], network.ids[int(v)]]
                for u, v in zip(seg.src, seg.dst, strict=True)
            ],
            "drone": {
                "name": drone_name,
                "capacity_j": capacity_j,
                "max_payload_kg": max_payload_kg,
            },
        },
        "planners": list(planners),
        "wind": None if wind is None else {"speed_mps": wind[0], "from_deg": wind[1]},
        "outlines": outlines,
        "lead_time_s": float(lead_time_s),
    }


def _mapping(polygon: Any) -> dict[str, Any]:
    import shapely.geometry

    return dict(shapely.geometry.mapping(polygon))


def _json_for_script(value: Any) -> str:
    """JSON safe inside a ``<script>`` element (no ``</script>``, no HTML comment openers)."""
    text = json.dumps(value, allow_nan=False, default=_finite)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _finite(value: Any) -> Any:
    raise TypeError(f"not JSON serialisable: {value!r}")


def _clean(value: Any) -> Any:
    """NaN and infinities as null (the page treats them as missing)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def render_page(
    data: dict[str, Any],
    *,
    mode: Mode,
    plans: list[dict[str, Any]] | None = None,
    static_url: str = "/static",
) -> str:
    """The page's HTML.

    Parameters
    ----------
    data
        From :func:`map_data`.
    mode
        ``"service"``: the page talks to the /v1 API and loads its files from ``static_url``;
        ``"standalone"``: scripts, styles and ``plans`` are inlined (one self-contained file).
    plans
        Plans to show (standalone), as ``skyroute plan --json`` prints them.
    """
    payload = _clean({**data, "mode": mode, "plans": plans or []})
    html = static_text("index.html")
    if mode == "service":
        head = (
            f'<link rel="stylesheet" href="{static_url}/vendor/leaflet/leaflet.css">\n'
            f'<link rel="stylesheet" href="{static_url}/style.css">'
        )
        body = (
            f'<script src="{static_url}/vendor/leaflet/leaflet.js"></script>\n'
            f'<script src="{static_url}/airspace.js"></script>\n'
            f'<script src="{static_url}/app.js"></script>'
        )
    else:
        head = (
            f"<style>\n{static_text('vendor/leaflet/leaflet.css')}\n</style>\n"
            f"<style>\n{static_text('style.css')}\n</style>"
        )
        body = (
            f"<script>\n{_inline_script(static_text('vendor/leaflet/leaflet.js'))}\n</script>\n"
            f"<script>\n{_inline_script(static_text('app.js'))}\n</script>"
        )
    return (
        html.replace("<!--ASSETS_HEAD-->", head)
        .replace("<!--ASSETS_BODY-->", body)
        .replace("<!--DATA-->", _json_for_script(payload))
    )


def _inline_script(code: str) -> str:
    """Script text that cannot close its ``<script>`` element early."""
    return code.replace("</script", "<\\/script")
