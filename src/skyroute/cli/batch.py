"""``skyroute batch``: plan many independent deliveries on every core."""

from __future__ import annotations

import math
import time

import click

from skyroute.cli._options import (
    _load,
    drone_options,
    make_drone,
    network_option,
    output_file,
    overwrite_option,
    planner_tuning,
    planner_tuning_options,
    planning_bar,
    resolve_wind,
    wind_file_option,
    wind_options,
)
from skyroute.cli._types import SEED, Finite
from skyroute.cli.plan import prepare_kernels


@click.command("batch")
@network_option
@drone_options
@click.option(
    "--requests",
    "requests_path",
    required=True,
    metavar="FILE.csv",
    help="Requests: columns source, destination, payload_kg [kg], and optionally id and "
    "release_s [s].",
)
@click.option(
    "--out",
    "out_path",
    required=True,
    metavar="FILE.csv",
    help="Plans, one row per request (written when every request is planned).",
)
@wind_options
@wind_file_option
@click.option(
    "--planner", "planner_name", default="optimal", show_default=True, help="Planner name."
)
@planner_tuning_options
@click.option(
    "--background",
    type=Finite(0.0, 0.95),
    default=0.0,
    show_default=True,
    help="Other operators' share of pad time (0 to 0.95), drawn with --seed.",
)
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of --background.")
@click.option(
    "--workers",
    type=click.IntRange(1, 1024),
    default=None,
    help="Worker processes [default: every core this process may run on].",
)
@overwrite_option
def batch_cmd(
    network_path: str | None,
    drone: str,
    energy_model: str | None,
    distance_scale: float,
    requests_path: str,
    out_path: str,
    wind_speed: float | None,
    wind_from: float | None,
    wind_file: str | None,
    planner_name: str,
    charging: str,
    top_k: int,
    background: float,
    seed: int,
    workers: int | None,
    overwrite: bool,
) -> None:
    """Plan many independent deliveries on every core.

    Every request is planned against the same network state (the pads' background use, if
    any); nothing is reserved, so the requests do not see each other's stops. For a fleet
    whose stops share the pads, use 'skyroute experiment'.
    """
    from skyroute.errors import SkyrouteError, ValidationError
    from skyroute.io.files import atomic_write_text
    from skyroute.io.requests_csv import plans_csv, read_requests
    from skyroute.model.evaluate import Context
    from skyroute.model.pads import MemoryPadCalendar, add_background_traffic
    from skyroute.model.request import validate_request
    from skyroute.planners import get_planner
    from skyroute.planners.base import Planner
    from skyroute.planners.batch import available_workers, plan_batch

    output_file(out_path, overwrite, "--out", (".csv",))
    planner: Planner = get_planner(planner_name, **planner_tuning(planner_name, charging, top_k))
    requests = read_requests(requests_path)
    net = _load(network_path, distance_scale)
    spec = make_drone(drone, energy_model)
    first = min(r.release_s for r in requests)
    last = max(r.release_s for r in requests)
    wind = resolve_wind(
        wind_speed, wind_from, wind_file, first, f"--requests {requests_path}: earliest release_s"
    )
    for r in requests:
        try:
            validate_request(r, net, spec)
        except SkyrouteError as exc:
            raise ValidationError(
                f"--requests {requests_path}: request {r.id!r}: {exc}"
            ) from None
    calendar = MemoryPadCalendar.for_network(net.pads)
    if background > 0.0:
        add_background_traffic(calendar, seed, background, (first, last + 24 * 3600.0))
    ctx = Context(net, spec, wind, calendar)
    n_workers = workers or available_workers()
    prepare_kernels()  # compile or load the kernels once, before the workers fork
    t0 = time.perf_counter()
    with planning_bar() as bar:
        task = bar.add_task("planning", total=len(requests))

        def tick(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        plans = plan_batch(planner, ctx, requests, workers=n_workers, progress=tick)
    wall = time.perf_counter() - t0
    atomic_write_text(out_path, plans_csv(plans), exclusive=not overwrite)
    delivered = [p for p in plans if p.delivered]
    times = sorted(p.delivery_time_s for p in delivered)
    median = times[len(times) // 2] if times else math.nan
    compute = sum(p.compute_ms for p in plans) / 1000.0
    click.echo(
        f"{len(delivered)}/{len(plans)} delivered by {planner.name}; median delivery time "
        f"{median:.0f} s; planning {compute:.1f} s of compute in {wall:.1f} s on "
        f"{min(n_workers, len(requests))} workers"
    )
    click.echo(f"wrote {out_path}")
