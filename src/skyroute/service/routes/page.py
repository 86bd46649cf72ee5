"""``GET /``: the dispatcher's map (:mod:`skyroute.web`), with the network's data embedded.

The page itself needs no token: it shows the network. Planning, booking and the pad
timelines call the ``/v1`` API with the token the dispatcher enters once in the page. The
page's script, styles and the vendored map library are served from ``/assets``, and so is
Swagger UI (vendored from the npm package ``swagger-ui-dist``), which ``/docs`` uses: the
interactive API docs need no network either.
"""

from __future__ import annotations

import json
import time
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from fastapi import APIRouter
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import HTMLResponse

from skyroute.errors import SkyrouteError
from skyroute.planners import planner_names
from skyroute.service.deps import StateDep
from skyroute.web.page import map_data, render_page

ASSETS_URL = "/assets"
"""Where the page's static files are served."""

router = APIRouter(include_in_schema=False)


def assets_dir() -> Path:
    """The package folder holding the page's script, styles and vendored library."""
    return Path(str(resources.files("skyroute.web").joinpath("static")))


@cache
def _outlines(path: str) -> dict[str, Any]:
    data: dict[str, Any] = json.loads(Path(path).read_text(encoding="utf-8"))
    return data


@router.get("/", response_class=HTMLResponse)
def page(state: StateDep) -> HTMLResponse:
    """The map page."""
    planning = state.planning
    try:
        wind: tuple[float, float] | None = planning.wind.at(time.time())
    except SkyrouteError:  # a wind series that does not cover the present
        wind = None
    outlines = state.settings.outlines
    data = map_data(
        planning.network,
        planners=planner_names(),
        wind=wind,
        drone_name=planning.drone.name,
        capacity_j=planning.drone.capacity_j,
        max_payload_kg=planning.drone.max_payload_kg,
        outlines=_outlines(outlines) if outlines else None,
        lead_time_s=state.settings.lead_time_s,
    )
    return HTMLResponse(render_page(data, mode="service", static_url=ASSETS_URL))


@router.get("/docs", response_class=HTMLResponse)
def docs() -> HTMLResponse:
    """Swagger UI over ``/openapi.json``, from the vendored files."""
    vendor = f"{ASSETS_URL}/vendor/swagger-ui"
    return get_swagger_ui_html(
        openapi_url="/openapi.json",
        title="skyroute API",
        swagger_js_url=f"{vendor}/swagger-ui-bundle.js",
        swagger_css_url=f"{vendor}/swagger-ui.css",
        swagger_favicon_url=f"{vendor}/favicon-32x32.png",
    )
