"""``skyroute experiment``: the seed's fleet experiment."""

from __future__ import annotations

import sys
from typing import Any

import click

from skyroute.cli._options import (
    ENERGY_MODEL_FILE,
    NETWORK_FILE,
    file_options,
    levels_options,
    planning_bar,
)
from skyroute.cli._types import SEED, Finite
from skyroute.io.outputs import check_result_dir
from skyroute.model.bounds import (
    MAX_DISTANCE_SCALE,
    MAX_PADS_PER_STATION,
    MAX_REQUESTS,
    MAX_WIND_SPEED_MPS,
)

QUICK_REQUESTS = 200
"""Requests of ``--quick``."""


def _recharging(text: str | None) -> dict[str, Any]:
    if text is None:
        return {}
    word = text.strip().lower()
    if word == "none":
        return {"recharging": False}
    if word == "auto":
        return {"recharging": True, "recharging_scale": None}
    try:
        value = float(word)
    except ValueError:
        raise click.BadParameter(
            f"got {text!r}, expected a number > 0, 'auto' or 'none'",
            param_hint="'--recharging-scale'",
        ) from None
    return {"recharging": True, "recharging_scale": value}


def _scales(text: str | None, option: str = "--sensitivity-scales") -> tuple[float, ...] | None:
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
                param_hint=f"'{option}'",
            ) from None
    return tuple(out)


def _preset_levels_options(f: Any) -> Any:
    """``--levels`` and ``--level-spacing-m`` defaulting to the preset's (no levels)."""
    return levels_options(f, defaults=False)


@click.command("experiment")
@click.option(
    "--preset",
    type=click.Choice(["paper", "paper-x50", "deconflict"]),
    default="paper",
    show_default=True,
    help="Settings to start from: 'paper' (the one-battery regime x10 and the recharging "
    "regime, k and wind checks, scale-sensitivity runs), 'paper-x50' (the seed's factor 50 "
    "read literally, nothing else changed) or 'deconflict' (x10, fleets kept apart in the "
    "air). See the README's main-job section.",
)
@click.option(
    "--quick",
    is_flag=True,
    help="A first look: 200 requests and no sensitivity runs (explicit --requests and "
    "--sensitivity-scales still apply).",
)
@click.option(
    "--workers",
    type=click.IntRange(1, 256),
    default=None,
    help="Processes planning side by side (each planner of each run is one task; the "
    "results do not depend on this) [default: the cores available].",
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
    help="Battery that must remain on arrival at every node [%] [presets: 0].",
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
    help="Direction the wind blows FROM [deg] [presets: 0, the north-south axis the seed's "
    "wind findings imply].",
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
    "--deconflict/--no-deconflict",
    default=None,
    help="Keep every fleet's booked flights --headway-s apart in the air, and compare with "
    "the same requests without [deconflict preset: on; others: off].",
)
@_preset_levels_options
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
    "--recharging-scale",
    default=None,
    help="Distance scale of the recharging regime, 'auto' (the criterion of "
    "skyroute.simulation.regime.recharging_scale) or 'none' [paper: auto; paper-x50: none].",
)
@click.option(
    "--k-check",
    default=None,
    help="Comma-separated k at which the k claim is checked per regime, or 'none' "
    "[paper: 1,10,100].",
)
@click.option(
    "--exhaustive-literal",
    is_flag=True,
    help="The exhaustive planner searches Yen over every segment (the seed's top-k read "
    "literally) instead of the segments one battery flies.",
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
    quick: bool,
    workers: int | None,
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
    deconflict: bool | None,
    levels: int | None,
    level_spacing_m: float | None,
    requests_per_day: float | None,
    sensitivity_scales: str | None,
    sensitivity_requests: int | None,
    recharging_scale: str | None,
    k_check: str | None,
    exhaustive_literal: bool,
    network_path: str | None,
    energy_model: str | None,
    out_dir: str,
    overwrite: bool,
) -> None:
    """Run the seed's experiment: every planner on the same request stream.

    Progress goes to stderr: one bar over the whole job on a terminal, naming the stage
    (the runs and planners at work, then the figures and report), otherwise one line per
    planner and run.
    """
    import dataclasses
    import time

    from skyroute.model.drones import get_drone
    from skyroute.planners.batch import available_workers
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
        "deconflict": deconflict,
        "levels": levels,
        "level_spacing_m": level_spacing_m,
        "sensitivity_scales": _scales(sensitivity_scales),
        "sensitivity_requests": sensitivity_requests,
        "network": network_path,
        "energy_model": energy_model,
    }
    if quick:
        changes["requests"] = QUICK_REQUESTS if n_requests is None else n_requests
        if sensitivity_scales is None:
            changes["sensitivity_scales"] = ()
    if planner_list is not None:
        changes["planners"] = tuple(n.strip() for n in planner_list.split(",") if n.strip())
    if wind_sweep:
        changes["wind_sweep"] = True
    if exhaustive_literal:
        changes["exhaustive_literal"] = True
    changes.update(_recharging(recharging_scale))
    ks = _scales(k_check, "--k-check")
    if ks is not None:
        if any(k != int(k) or k < 1 for k in ks):
            raise click.BadParameter(
                f"got {k_check!r}, expected integers >= 1 or 'none'", param_hint="'--k-check'"
            )
        changes["k_check"] = tuple(int(k) for k in ks)
    keep_none = {"recharging_scale"}
    config = dataclasses.replace(
        preset_config(preset),
        **{k: v for k, v in changes.items() if v is not None or k in keep_none},
    )
    if level_spacing_m is not None and config.levels is None:
        raise click.BadParameter(
            f"got {level_spacing_m:g} without flight levels, expected --levels N with it",
            param_hint="'--level-spacing-m'",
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
        task = bar.add_task("planning", total=None)

        def tick(done: int, total: int, stage: str) -> None:
            bar.update(task, completed=done, total=total, description=f"planning: {stage}")

        def line(text: str) -> None:
            if terminal:
                bar.console.print(text)
            else:
                click.echo(text, err=True)

        line(f"running {config.requests} requests with {len(config.planners)} planners")
        result = run_experiment(
            config, progress=tick, log=line, workers=workers or available_workers()
        )
        bar.update(task, description="writing figures and report.md")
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
