"""``skyroute experiment``: the seed's fleet experiment."""

from __future__ import annotations

import sys
from typing import Any

import click

from skyroute.cli._options import ENERGY_MODEL_FILE, NETWORK_FILE, file_options, planning_bar
from skyroute.cli._types import SEED, Finite
from skyroute.io.outputs import check_result_dir
from skyroute.model.bounds import (
    MAX_DISTANCE_SCALE,
    MAX_PADS_PER_STATION,
    MAX_REQUESTS,
    MAX_WIND_SPEED_MPS,
)


def _scales(text: str | None) -> tuple[float, ...] | None:
    if text is None:
        return None
    if text.strip().lower() == "none":
        return ()
    out = []
    for part in text.split(","):
        try:
            out.append(float(part))
        except ValueError:
            raise click.BadParameter(
                f"got {part.strip()!r}, expected comma-separated numbers or 'none'",
                param_hint="'--sensitivity-scales'",
            ) from None
    return tuple(out)


@click.command("experiment")
@click.option(
    "--preset",
    type=click.Choice(["paper", "paper-x50"]),
    default="paper",
    show_default=True,
    help="Settings to start from: 'paper' (distance scale 10, reserve 0, scale-sensitivity "
    "runs) or 'paper-x50' (the seed's factor 50 read literally, catalogue reserve). See the "
    "README's main-job section.",
)
@click.option(
    "--requests",
    "n_requests",
    type=click.IntRange(1, MAX_REQUESTS),
    default=None,
    help=f"Number of requests, 1 to {MAX_REQUESTS} [paper: 2000].",
)
@click.option("--seed", type=SEED, default=None, help="Random seed, 0 to 2**63 - 1 [paper: 0].")
@click.option(
    "--planners", "planner_list", default=None, help="Comma-separated planner names [paper: all]."
)
@click.option(
    "--distance-scale",
    type=Finite(0.0, MAX_DISTANCE_SCALE, low_open=True),
    default=None,
    help="Multiply every segment length by this factor [paper: 10, paper-x50: 50].",
)
@click.option("--drone", default=None, help="Drone from the catalogue [paper: m200v2].")
@click.option(
    "--speed-mps",
    type=Finite(0.0, 200.0, low_open=True),
    default=None,
    help="Commanded ground speed [m/s] [paper: 15].",
)
@click.option(
    "--full-charge-min",
    type=Finite(0.0, 100_000.0, low_open=True),
    default=None,
    help="Minutes to charge from empty to full [paper: 40].",
)
@click.option(
    "--reserve-pct",
    type=Finite(0.0, 100.0, high_open=True),
    default=None,
    help="Battery that must remain on arrival at every node [%] [paper: 0; paper-x50: the "
    "drone's catalogue reserve, 20].",
)
@click.option(
    "--pads-per-station",
    type=click.IntRange(1, MAX_PADS_PER_STATION),
    default=None,
    help="Give every station with pads this many pads [default: the network file's].",
)
@click.option(
    "--wind-speed",
    type=Finite(0.0, MAX_WIND_SPEED_MPS),
    default=None,
    help="Wind speed [m/s] [paper: 6].",
)
@click.option(
    "--wind-from",
    type=Finite(),
    default=None,
    help="Direction the wind blows FROM [deg] [paper: 45].",
)
@click.option(
    "--wind-sweep",
    is_flag=True,
    help="Give each request one of the 8 compass winds at --wind-speed.",
)
@click.option(
    "--background",
    type=Finite(0.0, 1.0, high_open=True),
    default=None,
    help="Background pad utilisation in [0, 1) [paper: 0.2].",
)
@click.option(
    "--headway-s",
    type=Finite(0.0, 86400.0, low_open=True),
    default=None,
    help="Headway below which two drones on one segment are an in-air conflict [s] [5].",
)
@click.option(
    "--requests-per-day",
    type=Finite(0.0, 1e7, low_open=True),
    default=None,
    help="Mean requests per working day [paper: 200].",
)
@click.option(
    "--sensitivity-scales",
    default=None,
    help="Comma-separated distance scales run again for the report's scale-sensitivity "
    "table, or 'none' [paper: 10,15,20,30,50; paper-x50: none].",
)
@click.option(
    "--sensitivity-requests",
    type=int,
    default=None,
    help="Requests per sensitivity scale (at most --requests) [paper: 400].",
)
@click.option(
    "--network",
    "network_path",
    default=None,
    metavar="FILE",
    help="Network file (default: the embedded sydney-cbd).",
)
@click.option("--energy-model", default=None, metavar="FILE", help="Energy model JSON.")
@click.option(
    "--out",
    "out_dir",
    default="results",
    show_default=True,
    metavar="DIR",
    help="Folder for results.csv, figures and report.md (a new or empty folder, or a previous "
    "result with --overwrite).",
)
@click.option(
    "--overwrite", is_flag=True, help="Replace a previous skyroute result in the --out folder."
)
def experiment_cmd(
    preset: str,
    n_requests: int | None,
    seed: int | None,
    planner_list: str | None,
    distance_scale: float | None,
    drone: str | None,
    speed_mps: float | None,
    full_charge_min: float | None,
    reserve_pct: float | None,
    pads_per_station: int | None,
    wind_speed: float | None,
    wind_from: float | None,
    wind_sweep: bool,
    background: float | None,
    headway_s: float | None,
    requests_per_day: float | None,
    sensitivity_scales: str | None,
    sensitivity_requests: int | None,
    network_path: str | None,
    energy_model: str | None,
    out_dir: str,
    overwrite: bool,
) -> None:
    """Run the seed's experiment: every planner on the same request stream.

    Progress goes to stderr: a bar on a terminal, otherwise one line per planner and per
    sensitivity scale.
    """
    import dataclasses
    import time

    from skyroute.model.drones import get_drone
    from skyroute.simulation.experiment import preset_config, run_experiment
    from skyroute.simulation.outputs import write_outputs
    from skyroute.simulation.report import TABLE_HEADER, summarise, table_rows

    if wind_sweep and wind_from is not None:
        raise click.UsageError("--wind-sweep and --wind-from exclude each other")
    check_result_dir(out_dir, option="--out", overwrite=overwrite)  # before any work
    if drone is not None:
        get_drone(drone)  # an unknown name fails here, listing the catalogue
    changes: dict[str, Any] = {
        "requests": n_requests,
        "seed": seed,
        "distance_scale": distance_scale,
        "drone": drone,
        "speed_mps": speed_mps,
        "full_charge_s": None if full_charge_min is None else 60.0 * full_charge_min,
        "reserve_pct": reserve_pct,
        "pads_per_station": pads_per_station,
        "wind_speed_mps": wind_speed,
        "wind_from_deg": wind_from,
        "background_utilisation": background,
        "requests_per_day": requests_per_day,
        "conflict_headway_s": headway_s,
        "sensitivity_scales": _scales(sensitivity_scales),
        "sensitivity_requests": sensitivity_requests,
        "network": network_path,
        "energy_model": energy_model,
    }
    if planner_list is not None:
        changes["planners"] = tuple(n.strip() for n in planner_list.split(",") if n.strip())
    if wind_sweep:
        changes["wind_sweep"] = True
    config = dataclasses.replace(
        preset_config(preset), **{k: v for k, v in changes.items() if v is not None}
    )
    with file_options(
        ("--network", network_path, NETWORK_FILE),
        ("--energy-model", energy_model, ENERGY_MODEL_FILE),
    ):
        config.drone_spec()  # a bad energy model file fails before the run
        config.flown_network()  # so does a bad network file
    t0 = time.perf_counter()
    terminal = sys.stderr.isatty()
    with planning_bar() as bar:
        task = bar.add_task("plan", total=config.requests * len(config.planners))

        def tick(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        def line(text: str) -> None:
            if terminal:
                bar.console.print(text)
            else:
                click.echo(text, err=True)

        line(f"running {config.requests} requests with {len(config.planners)} planners")
        result = run_experiment(config, progress=tick, log=line)
    paths = write_outputs(result, out_dir, overwrite=overwrite)
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{config.requests} requests, {len(config.planners)} planners")
    for col in TABLE_HEADER:
        table.add_column(col)
    summaries = [summarise(n, p, result.drone.capacity_j) for n, p in result.plans.items()]
    for row in table_rows(summaries):
        table.add_row(*row)
    Console(file=sys.stdout, width=160).print(table)
    click.echo(f"wrote {len(paths)} files to {out_dir}/ (report.md, results.csv, figures)")
    click.echo(f"total wall time: {time.perf_counter() - t0:.1f} s")
