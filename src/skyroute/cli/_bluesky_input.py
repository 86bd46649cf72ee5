"""Shared input of ``skyroute export bluesky`` and ``skyroute crosscheck bluesky``: plans from a
plan file or an experiment folder, with the network and wind they were made with."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from skyroute.cli._options import NETWORK_FILE, WIND_FILE, FileOption, file_options
from skyroute.cli._types import Finite
from skyroute.errors import ValidationError
from skyroute.io.bluesky import (
    CRUISE_CLEARANCE_M,
    MAX_CRUISE_ALTITUDE_M,
    MIN_CRUISE_CLEARANCE_M,
    SEPARATION_M,
    VERTICAL_SEPARATION_M,
    ExportSettings,
)
from skyroute.io.geojson import load_network
from skyroute.io.plans_json import load_plans_json
from skyroute.model.network import Network
from skyroute.model.wind import ConstantWind, Wind, WindSeries

PLAN_FILE = "a plan file written by 'skyroute plan --json'"
"""What the ``PLAN.json`` argument expects, in words."""


def plan_file_options(f: Callable[..., Any]) -> Callable[..., Any]:
    """Network, distance scale and wind a plan file was made with, and the planner to pick."""
    options = [
        click.option(
            "--network",
            "network_path",
            default=None,
            metavar="FILE",
            help="Network the plans were made on (default sydney-cbd; experiments: their own).",
        ),
        click.option(
            "--distance-scale",
            type=float,
            default=None,
            help="Distance scale of the plans [plan files: 1; experiments: their own].",
        ),
        click.option("--wind-speed", type=float, default=None, help="Wind speed [m/s] [0]."),
        click.option(
            "--wind-from", type=float, default=None, help="Direction the wind blows FROM [deg] [0]."
        ),
        click.option(
            "--wind-file", default=None, metavar="FILE.csv", help="Piecewise-constant wind series."
        ),
        click.option(
            "--planner",
            "planner_name",
            default=None,
            help="Fly only this planner's plans (needed for export when several are present).",
        ),
        click.option(
            "--cruise-altitude-m",
            type=Finite(),
            default=None,
            help=f"Altitude flown [m] [highest rooftop + {CRUISE_CLEARANCE_M:g} m]. Every "
            "station is overflown at it, so it must clear the highest rooftop by at least "
            f"{MIN_CRUISE_CLEARANCE_M:g} m (altitude-hold error plus the drone's height); at "
            f"most {MAX_CRUISE_ALTITUDE_M:g} m (the ISA troposphere of the airspeed "
            "conversion).",
        ),
        click.option(
            "--separation-m",
            type=float,
            default=SEPARATION_M,
            show_default=True,
            help="Horizontal separation minimum [m].",
        ),
        click.option(
            "--vertical-separation-m",
            type=float,
            default=VERTICAL_SEPARATION_M,
            show_default=True,
            help="Vertical separation minimum [m].",
        ),
        click.option(
            "--bank-deg",
            type=float,
            default=None,
            help="Fly BlueSky's banked turns at this bank limit instead of pivoting [deg].",
        ),
    ]
    for option in reversed(options):
        f = option(f)
    return f


def load_input(
    source: Path,
    experiment: bool,
    network_path: str | None,
    distance_scale: float | None,
    wind_speed: float | None,
    wind_from: float | None,
    wind_file: str | None,
    planner_name: str | None,
) -> tuple[list[dict[str, Any]], Network, Wind]:
    """Plans (filtered to ``planner_name``), the network at their scale and their wind.

    An error about a file names the option (or argument) that gave it.
    """
    network_option: FileOption = ("--network", network_path, NETWORK_FILE)
    if experiment:
        from skyroute.simulation.plans_file import read_plans

        if wind_speed is not None or wind_from is not None or wind_file is not None:
            raise click.UsageError("an experiment folder carries its own wind; drop --wind-*")
        if distance_scale is not None:
            raise click.UsageError("an experiment folder carries its own --distance-scale")
        data = read_plans(source)
        cfg = data.config
        if cfg.get("wind_sweep"):
            raise ValidationError(
                "wind_sweep: the experiment gives each request its own wind; BlueSky flies one "
                "wind field for all, so sweep experiments cannot be exported"
            )
        with file_options(network_option):
            net = load_network(network_path if network_path is not None else cfg.get("network"))
        net = net.scaled(data.distance_scale)
        wind: Wind = ConstantWind(float(cfg["wind_speed_mps"]), float(cfg["wind_from_deg"]))
        by_planner = data.plans
        plans = [p for group in by_planner.values() for p in group]
    else:
        if wind_file is not None and (wind_speed is not None or wind_from is not None):
            raise click.UsageError("--wind-file and --wind-speed/--wind-from exclude each other")
        with file_options(
            ("PLAN.json", source, PLAN_FILE), network_option, ("--wind-file", wind_file, WIND_FILE)
        ):
            plans = load_plans_json(source)
            net = load_network(network_path)
            wind = (
                WindSeries.from_csv(wind_file)
                if wind_file
                else ConstantWind(wind_speed or 0.0, wind_from or 0.0)
            )
        scale = 1.0 if distance_scale is None else distance_scale
        net = net.scaled(scale) if scale != 1.0 else net
    names = sorted({str(p.get("planner")) for p in plans})
    if planner_name is not None:
        if planner_name not in names:
            raise ValidationError(
                f"planner: got {planner_name!r}, expected one of the planners in "
                f"{source}: {', '.join(names)}"
            )
        plans = [p for p in plans if p.get("planner") == planner_name]
    return plans, net, wind


def settings_from(
    cruise_altitude_m: float | None,
    separation_m: float,
    vertical_separation_m: float,
    bank_deg: float | None,
) -> ExportSettings:
    """Export settings from the command-line options."""
    return ExportSettings(
        cruise_altitude_m=cruise_altitude_m,
        separation_m=separation_m,
        vertical_separation_m=vertical_separation_m,
        bank_deg=bank_deg,
    )
