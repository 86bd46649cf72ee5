"""``skyroute serve``: run the planning service (uvicorn, one or more worker processes)."""

from __future__ import annotations

import sys

import click

from skyroute.cli._options import (
    ENERGY_MODEL_FILE,
    NETWORK_FILE,
    WIND_FILE,
    drone_options,
    file_options,
    levels_options,
    wind_options,
)
from skyroute.cli._types import SEED, Finite
from skyroute.errors import ValidationError
from skyroute.model.airspace import DEFAULT_HEADWAY_S


def require_service() -> None:
    """Fail with one line if the ``service`` extra is not installed."""
    import importlib.util

    missing = [
        name
        for name in ("fastapi", "uvicorn", "sqlalchemy", "alembic", "psycopg")
        if importlib.util.find_spec(name) is None
    ]
    if missing:
        raise ValidationError(
            f"service: {', '.join(missing)} not installed; "
            'install the service extra: pip install "skyroute[service]"'
        )


@click.command("serve")
@click.option(
    "--db",
    "db_url",
    default="sqlite:///skyroute.db",
    show_default=True,
    help="Database URL: sqlite:///FILE (embedded) or postgresql://user@host/db.",
)
@click.option("--host", default="127.0.0.1", show_default=True, help="Address to bind.")
@click.option(
    "--port", type=click.IntRange(0, 65535), default=8000, show_default=True, help="TCP port."
)
@click.option(
    "--workers", type=click.IntRange(1, 64), default=1, show_default=True, help="Worker processes."
)
@click.option(
    "--network",
    "network_path",
    default=None,
    metavar="NAME|FILE",
    help="GeoJSON network file, or an embedded name (default sydney-cbd).",
)
@drone_options
@wind_options
@click.option("--wind-file", default=None, metavar="CSV", help="Piecewise-constant wind series.")
@click.option(
    "--background-utilisation",
    type=Finite(0.0, 1.0, high_open=True),
    default=0.0,
    show_default=True,
    help="Busy fraction of every pad taken by other operators, in [0, 1).",
)
@click.option("--seed", type=SEED, default=0, show_default=True, help="Background traffic seed.")
@click.option(
    "--max-attempts",
    type=click.IntRange(1, 100),
    default=8,
    show_default=True,
    help="Plan-and-commit attempts of a booking before it is refused with 503.",
)
@click.option("--static-dir", default=None, metavar="DIR", help="Directory served under /static.")
@click.option(
    "--outlines",
    default=None,
    metavar="FILE.geojson",
    help="GeoJSON outlines (buildings, coastline) drawn under the map at /.",
)
@click.option(
    "--max-body-bytes",
    type=click.IntRange(1, 1 << 30),
    default=1_048_576,
    show_default=True,
    help="Largest request body; a larger one gets 413 before it is read.",
)
@click.option(
    "--read-timeout",
    type=Finite(0.0, 3600.0, low_open=True),
    default=30.0,
    show_default=True,
    help="Seconds a request head or body may pause before the request is dropped (408).",
)
@click.option(
    "--idle-timeout",
    type=Finite(0.0, 3600.0, low_open=True),
    default=5.0,
    show_default=True,
    help="Seconds an idle keep-alive connection stays open.",
)
@click.option(
    "--release-tolerance",
    type=Finite(0.0, 86_400.0),
    default=60.0,
    show_default=True,
    help="Seconds a booking's release may lie in the past before it is refused (422).",
)
@click.option(
    "--lead-time",
    type=Finite(0.0, 7 * 86_400.0),
    default=600.0,
    show_default=True,
    help="The map's default release: this many seconds after the page opens.",
)
@click.option(
    "--headway-s",
    "headway_s",
    type=Finite(0.0, 3600.0, low_open=True),
    default=DEFAULT_HEADWAY_S,
    show_default=True,
    help="Seconds between two booked drones on a corridor, station or crossing.",
)
@click.option(
    "--pool-size",
    type=click.IntRange(1, 1000),
    default=5,
    show_default=True,
    help="Database connections each worker keeps open (at least --threads).",
)
@click.option(
    "--threads",
    type=click.IntRange(1, 1000),
    default=2,
    show_default=True,
    help="Threads per worker for blocking work (token checks, bookings, reads).",
)
@click.option(
    "--airspace/--no-airspace",
    default=True,
    show_default=True,
    help="Plan bookings around the booked flights and reserve their airspace.",
)
@levels_options
@click.option(
    "--log-level",
    type=click.Choice(["critical", "error", "warning", "info", "debug"]),
    default="info",
    show_default=True,
)
def serve(
    db_url: str,
    host: str,
    port: int,
    workers: int,
    network_path: str | None,
    drone: str,
    energy_model: str | None,
    distance_scale: float,
    wind_speed: float | None,
    wind_from: float | None,
    wind_file: str | None,
    background_utilisation: float,
    seed: int,
    max_attempts: int,
    static_dir: str | None,
    outlines: str | None,
    max_body_bytes: int,
    read_timeout: float,
    idle_timeout: float,
    release_tolerance: float,
    lead_time: float,
    headway_s: float,
    pool_size: int,
    threads: int,
    airspace: bool,
    levels: int | None,
    level_spacing_m: float,
    log_level: str,
) -> None:
    """Serve the booking API (OpenAPI at /openapi.json, docs at /docs).

    Prints one line when every worker accepts connections.
    """
    require_service()
    from skyroute.service.db import open_database
    from skyroute.service.migrate import upgrade
    from skyroute.service.planning import PlanningState
    from skyroute.service.server import serve as run_server
    from skyroute.service.settings import ServiceSettings

    if wind_file is not None and (wind_speed is not None or wind_from is not None):
        raise ValidationError("wind: give --wind-speed/--wind-from or --wind-file, not both")
    settings = ServiceSettings(
        db_url=db_url,
        network=network_path,
        drone=drone,
        energy_model=energy_model,
        distance_scale=distance_scale,
        wind_speed_mps=0.0 if wind_speed is None else wind_speed,
        wind_from_deg=0.0 if wind_from is None else wind_from,
        wind_file=wind_file,
        background_utilisation=background_utilisation,
        seed=seed,
        max_attempts=max_attempts,
        static_dir=static_dir,
        outlines=outlines,
        max_body_bytes=max_body_bytes,
        read_timeout_s=read_timeout,
        idle_timeout_s=idle_timeout,
        release_tolerance_s=release_tolerance,
        lead_time_s=lead_time,
        headway_s=headway_s,
        pool_size=pool_size,
        threads=threads,
        airspace=airspace,
        levels=levels,
        level_spacing_m=level_spacing_m,
    )
    if outlines is not None:
        from skyroute.cli.plan import read_outlines

        read_outlines(outlines)  # a bad file: one line, exit 2, before the server starts
    with file_options(
        ("--network", network_path, NETWORK_FILE),
        ("--energy-model", energy_model, ENERGY_MODEL_FILE),
        ("--wind-file", wind_file, WIND_FILE),
    ):
        PlanningState.from_settings(settings)  # bad network, drone or wind: one line, exit 2
    engine = open_database(settings.db_url, settings.busy_timeout_s)
    upgrade(engine)
    engine.dispose()
    click.echo(f"skyroute: starting on http://{host}:{port} ({settings.dialect})")

    def ready() -> None:
        click.echo(f"skyroute: ready on http://{host}:{port} ({workers} worker(s))")
        sys.stdout.flush()

    run_server(settings, host, port, workers, log_level, ready)
